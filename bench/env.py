"""Steps per second of the simulator: one environment, batches of 64 and 4096, and the slow
sampled reference (contact circles sampled at 20000 points, as the authors' code does), all in
this run.  Run: ``/work/venv/bin/python bench/env.py``; ``--p-controller`` instead prints the P
controller's success rate and mean steps over 200 episodes for every task and start."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mddpg.control import PForceController  # noqa: E402
from mddpg.envs import BatchedPegInHole, load_task  # noqa: E402
from mddpg.envs.gym_env import PegInHoleEnv  # noqa: E402


def bench_single(seconds: float = 2.0) -> float:
    env = PegInHoleEnv(load_task("dual_peg"), PForceController())
    env.reset(seed=0)
    z = np.zeros(6)
    n, spent = 0, 0.0
    while spent < seconds:
        t0 = time.perf_counter()
        k = 0
        while True:
            k += 1
            _, _, term, trunc, _ = env.step(z)
            if term or trunc:
                break
        spent += time.perf_counter() - t0
        n += k
        env.reset()  # not timed: starts are drawn once per episode
    return spent / n


def bench_batch(n_envs: int, steps: int = 200) -> float:
    sim = BatchedPegInHole(load_task("dual_peg"), PForceController(), n_envs, seed=0)
    sim.reset()
    z = np.zeros((n_envs, 6))
    sim.step(z)
    spent = 0.0
    for k in range(steps):
        if k % 20 == 0:
            sim.reset()  # keep the pegs in contact range (not timed)
        t0 = time.perf_counter()
        sim.step(z)
        spent += time.perf_counter() - t0
    return spent / steps


def bench_reference(n: int = 20) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "envs"))
    from test_contact import sampled_reference

    t = load_task("dual_peg")
    p = t.nominal_pose(5.0)
    p[0] = 0.1
    t0 = time.perf_counter()
    for _ in range(n):
        sampled_reference(t, p, n=20000)
    return (time.perf_counter() - t0) / n


def p_controller_table(n: int = 200) -> None:
    """P controller alone (zero revision), n episodes per task and start: the paper_sim gains,
    the authors' gains on the authors' task, and both on quad_peg."""
    from mddpg.envs import REASONS

    rows = [
        ("dual_peg", "paper_sim"),
        ("dual_peg_authors", "authors_code"),
        ("single_peg", "paper_sim"),
        ("triple_peg", "paper_sim"),
        ("quad_peg", "paper_sim"),
        ("quad_peg", "authors_code"),
    ]
    for name, controller in rows:
        for start in ("random", "robustness"):
            t = load_task(name)
            sim = BatchedPegInHole(t, PForceController(controller), n, seed=0)
            sim.reset(mode=start)
            done = np.zeros(n, bool)
            reason, steps = np.zeros(n, int), np.zeros(n, int)
            for _ in range(t.k_max):
                _, _, term, trunc, info = sim.step(np.zeros((n, 6)))
                new = (term | trunc) & ~done
                reason[new], steps[new] = info["reason"][new], info["steps"][new]
                done |= term | trunc
            ok = reason == 1
            counts = {REASONS[i]: int((reason == i).sum()) for i in range(1, 5)}
            mean = f"{steps[ok].mean():.1f}" if ok.any() else "-"
            print(
                f"{name:17s} {controller:13s} {start:10s} success {ok.mean():6.1%}  "
                f"mean steps {mean:>5s}  {counts}"
            )


def main() -> None:
    if "--p-controller" in sys.argv:
        p_controller_table()
        return
    ref = bench_reference()
    one = bench_single()
    print(f"sampled reference (20000 points per circle): {ref * 1e3:8.3f} ms/step")
    print(
        f"one environment (gymnasium step):            {one * 1e6:8.2f} us/step "
        f"({1 / one:,.0f} steps/s, {ref / one:,.0f}x the reference)"
    )
    for n in (64, 4096):
        dt = bench_batch(n)
        print(
            f"batch of {n:5d}:                               {dt * 1e3:8.3f} ms/step "
            f"({n / dt:,.0f} env-steps/s, {ref * n / dt:,.0f}x the reference)"
        )


if __name__ == "__main__":
    main()
