"""Steps per second of the simulator: one environment, batches of 64 and 4096, and the slow
sampled reference (contact circles sampled at 20000 points, as the authors' code does), all in
this run; then the compliant mount side by side with the rigid model, with each implementation
of its solve (``numpy`` the reference, ``compiled`` the numba default, ``parallel`` on numba's
threads) and the cost of the first compiled step (numba compiles, or loads its cache).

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
from mddpg.envs.compliance import SOLVERS  # noqa: E402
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


def first_compiled_step() -> float:
    """Seconds of the first step of a compliant environment with the compiled solve: numba is
    imported and compiles the solve (or loads it from its cache) there; about 0 if this process
    already did."""
    env = PegInHoleEnv(_task(True), PForceController(), mount_solver="compiled")
    env.reset(seed=0)
    t0 = time.perf_counter()
    env.step(np.zeros(6))
    return time.perf_counter() - t0


def _episodes(env: PegInHoleEnv, seconds: float) -> float:
    """Seconds per step of whole P-controller episodes, ``seconds`` of them (resets not
    timed: starts are drawn once per episode)."""
    z = np.zeros(6)
    n, spent = 0, 0.0
    while spent < seconds:
        env.reset()
        t0 = time.perf_counter()
        k = 0
        while True:
            k += 1
            _, _, term, trunc, _ = env.step(z)
            if term or trunc:
                break
        spent += time.perf_counter() - t0
        n += k
    return spent / n


def bench_single(seconds: float = 2.0, compliant: bool = False, solver: str | None = None) -> float:
    env = PegInHoleEnv(_task(compliant), PForceController(), mount_solver=solver)
    env.reset(seed=0)
    env.step(np.zeros(6))  # not timed: a compiled solve compiles (or loads its cache) here
    return _episodes(env, seconds)


def bench_batch(
    n_envs: int, steps: int = 200, compliant: bool = False, solver: str | None = None
) -> float:
    sim = BatchedPegInHole(
        _task(compliant), PForceController(), n_envs, seed=0, mount_solver=solver
    )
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


VARIANTS = {"rigid": None, **{kind: kind for kind in SOLVERS}}
"""The side-by-side rows: the rigid dual_peg, then COMPLIANT with each implementation of the
mount's solve (mddpg.envs.compliance.SOLVERS)."""


def side_by_side_single(rounds: int = 6, seconds: float = 0.4) -> dict[str, float]:
    """Seconds per step of one environment, rigid and compliant (numpy, compiled), measured in
    alternating rounds (the machine's load is the same for all); the median round."""
    envs = {
        name: PegInHoleEnv(_task(kind is not None), PForceController(), mount_solver=kind)
        for name, kind in VARIANTS.items()
        if name != "parallel"  # one environment: the serial loop
    }
    for env in envs.values():
        env.reset(seed=0)
        env.step(np.zeros(6))  # not timed: compiles (or loads the cache)
    times = {name: [] for name in envs}
    for _ in range(rounds):
        for name, env in envs.items():
            times[name].append(_episodes(env, seconds))
    return {name: float(np.median(t)) for name, t in times.items()}


def side_by_side_batch(
    n_envs: int = 4096, rounds: int = 10, steps: int = 20
) -> dict[str, tuple[float, float]]:
    """Seconds per step of a batch, rigid and compliant (every solve), in alternating rounds of
    ``steps`` steps from the same starts (reset with the round's seed, not timed): the median
    round's wall time and this process's CPU time (the CPU time counts every thread, so it
    shows what ``parallel`` costs rather than what it saves, and it is less sensitive to other
    processes on a shared machine)."""
    sims = {
        name: BatchedPegInHole(
            _task(kind is not None), PForceController(), n_envs, seed=0, mount_solver=kind
        )
        for name, kind in VARIANTS.items()
    }
    z = np.zeros((n_envs, 6))
    for sim in sims.values():
        sim.reset()
        sim.step(z)  # not timed: compiles (or loads the cache)
    wall = {name: [] for name in sims}
    cpu = {name: [] for name in sims}
    for r in range(rounds):
        for name, sim in sims.items():
            sim.reset(seed=r)
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(steps):
                sim.step(z)
            wall[name].append((time.perf_counter() - t0) / steps)
            cpu[name].append((time.process_time() - c0) / steps)
    return {name: (float(np.median(wall[name])), float(np.median(cpu[name]))) for name in sims}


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
    first = first_compiled_step()
    print(
        "compliant mount (dual_peg with COMPLIANT) side by side with the rigid model, in "
        f"alternating rounds (median); first compiled step {first:.2f} s (numba import, compile "
        "or cache load):"
    )
    single = side_by_side_single()
    rigid = single.pop("rigid")
    print(
        f"one environment:  rigid {rigid * 1e6:7.2f} us/step; compliant "
        + ", ".join(f"{k} {t * 1e6:7.2f} us/step ({t / rigid:.2f}x)" for k, t in single.items())
    )
    batch = side_by_side_batch()
    rigid, rigid_cpu = batch.pop("rigid")
    print(
        f"batch of  4096:   rigid {rigid * 1e3:7.3f} ms/step ({4096 / rigid:,.0f} env-steps/s; "
        f"cpu {rigid_cpu * 1e3:.3f} ms)"
    )
    for k, (t, c) in batch.items():
        print(
            f"  compliant {k:9s}    {t * 1e3:7.3f} ms/step ({4096 / t:,.0f} env-steps/s, "
            f"{t / rigid:.2f}x rigid; cpu {c * 1e3:.3f} ms, {c / rigid_cpu:.2f}x)"
        )


if __name__ == "__main__":
    main()
