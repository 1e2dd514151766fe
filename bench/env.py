"""Steps per second of the simulator: one environment, batches of 64 and 4096, and the slow
sampled reference (contact circles sampled at 20000 points, as the authors' code does), all in
this run.

    python bench/env.py                                      # the speed figures
    python bench/env.py --p-controller                       # P controller, the default tasks
    python bench/env.py --p-controller --task triple_peg --task my.yaml --controller authors_code
    python bench/env.py --p-controller --task single_peg,quad_peg --start robustness -n 50

``--p-controller`` prints the P controller's success rate and mean steps over ``-n`` episodes
(200) for every task, controller and start. ``--task`` (repeatable, or a comma list) takes any
task name (``conf/task/``, the user's folders first) or YAML path; ``--controller`` likewise a
table of ``rules/controller/`` (default ``paper_sim``). Without ``--task`` the default rows
(:data:`DEFAULT_ROWS`) are printed. An unknown name stops before any episode, naming the known
ones.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mddpg.control import PForceController  # noqa: E402
from mddpg.envs import BatchedPegInHole, load_task  # noqa: E402
from mddpg.envs.gym_env import PegInHoleEnv  # noqa: E402

COMPLIANT = {
    "contact.mount": {
        "stiffness": {"x": 50.0, "y": 50.0, "z": 20.0, "rx": 20.0, "ry": 20.0, "rz": 20.0}
    },
    "contact.axial_stiffness": 100.0,
}
"""Overrides of the compliant variant of dual_peg in the side-by-side rows (N/mm, Nm/deg)."""


def _task(compliant: bool):
    return load_task("dual_peg", **(COMPLIANT if compliant else {}))


def bench_single(seconds: float = 2.0, compliant: bool = False) -> float:
    env = PegInHoleEnv(_task(compliant), PForceController())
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


def bench_batch(n_envs: int, steps: int = 200, compliant: bool = False) -> float:
    sim = BatchedPegInHole(_task(compliant), PForceController(), n_envs, seed=0)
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


DEFAULT_ROWS = (
    ("dual_peg", "paper_sim"),
    ("dual_peg_authors", "authors_code"),
    ("single_peg", "paper_sim"),
    ("triple_peg", "paper_sim"),
    ("quad_peg", "paper_sim"),
    ("quad_peg", "authors_code"),
)
"""(task, controller) rows of ``--p-controller`` without ``--task``: the paper_sim gains, the
authors' gains on the authors' task, and both on quad_peg."""


def p_controller_rows(
    tasks: list[str] | None, controllers: list[str] | None
) -> list[tuple[str, str]]:
    """The (task, controller) rows: every given task with every given controller (default
    ``paper_sim``), or :data:`DEFAULT_ROWS` without tasks. Every name is loaded here, so an
    unknown one is a :class:`mddpg.schema.ConfigError` (with the known names) before any
    episode runs."""
    if tasks:
        rows = [(t, c) for t in tasks for c in (controllers or ["paper_sim"])]
    elif controllers:
        rows = [(t, c) for t in dict.fromkeys(t for t, _ in DEFAULT_ROWS) for c in controllers]
    else:
        rows = list(DEFAULT_ROWS)
    for task in dict.fromkeys(t for t, _ in rows):
        load_task(task)
    for controller in dict.fromkeys(c for _, c in rows):
        PForceController(controller)
    return rows


def p_controller_table(
    rows: list[tuple[str, str]], n: int = 200, starts: tuple[str, ...] = ("random", "robustness")
) -> None:
    """P controller alone (zero revision), ``n`` episodes per row and start."""
    from mddpg.envs import REASONS

    for name, controller in rows:
        for start in starts:
            t = load_task(name)
            sim = BatchedPegInHole(t, PForceController(controller), n, seed=0)
            sim.reset(mode=start)
            done = np.zeros(n, bool)
            reason, steps = np.zeros(n, int), np.zeros(n, int)
            for _ in range(t.k_max):
                _, _, term, trunc, info = sim.step(np.zeros((n, 6)))
                new = (term | trunc) & ~done
                code = info["reason_code"] if "reason_code" in info else info["reason"]
                reason[new], steps[new] = code[new], info["steps"][new]
                done |= term | trunc
            ok = reason == 1
            counts = {REASONS[i]: int((reason == i).sum()) for i in range(1, len(REASONS))}
            mean = f"{steps[ok].mean():.1f}" if ok.any() else "-"
            print(
                f"{t.name:17s} {controller:13s} {start:10s} success {ok.mean():6.1%}  "
                f"mean steps {mean:>5s}  {counts}"
            )


def _names(values: list[str] | None) -> list[str] | None:
    """Repeated and comma-separated values as one list (``None`` when none were given)."""
    if not values:
        return None
    return [v.strip() for value in values for v in value.split(",") if v.strip()]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--p-controller", action="store_true", help="P controller table")
    parser.add_argument("--task", action="append", help="task name or YAML path (repeatable)")
    parser.add_argument("--controller", action="append", help="controller table (repeatable)")
    parser.add_argument("--start", action="append", help="random, robustness (repeatable)")
    parser.add_argument("-n", type=int, default=200, help="episodes per row and start")
    args = parser.parse_args(argv)
    if not args.p_controller and (args.task or args.controller or args.start):
        parser.error("--task, --controller and --start need --p-controller")
    if args.n < 1:
        parser.error(f"-n: expected a whole number >= 1, found {args.n}")
    starts = _names(args.start) or ["random", "robustness"]
    bad = [s for s in starts if s not in ("random", "robustness")]
    if bad:
        parser.error(f"--start: found '{bad[0]}'; allowed: random, robustness")
    args.start = tuple(starts)
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.p_controller:
        from mddpg.schema import ConfigError

        try:
            rows = p_controller_rows(_names(args.task), _names(args.controller))
        except ConfigError as exc:
            raise SystemExit(f"error: {exc}") from None
        p_controller_table(rows, args.n, args.start)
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
    print("compliant mount (dual_peg with COMPLIANT) side by side with the rigid model:")
    one_c = bench_single(compliant=True)
    print(
        f"one environment:   rigid {one * 1e6:8.2f} us/step, compliant {one_c * 1e6:8.2f} us/step"
        f" ({one_c / one:.2f}x)"
    )
    rigid, comp = bench_batch(4096), bench_batch(4096, compliant=True)
    print(
        f"batch of  4096:    rigid {rigid * 1e3:8.3f} ms/step, compliant {comp * 1e3:8.3f} ms/step"
        f" ({comp / rigid:.2f}x; compliant {4096 / comp:,.0f} env-steps/s)"
    )


if __name__ == "__main__":
    main()
