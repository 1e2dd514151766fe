"""Learning quality over seeds (MDDPG against the P controller alone), and parallel seeds.

Default mode: for each seed, trains the default configuration (or the given overrides) and
reports

- the final 100 training episodes' success rate and mean steps (with exploration noise), and the
  P controller alone from the same 100 start poses (same episode seeds);
- the deterministic evaluation (50 episodes, random starts) of the trained policy and the P
  controller, and the same on the robustness start condition.

    python bench/seeds.py                       # 5 seeds of the default configuration
    python bench/seeds.py --seeds 3 -- reward=time exploration=ou

Runs are kept in outputs/bench_seeds/<time>/seed_<k>/ (each a normal run folder: mddpg-eval and
mddpg-plot-episode work on it); the table is also written there as seeds.csv.

Parallel mode (``train.parallel_seeds``, :mod:`mddpg.runs.parallel`), side by side in one
process: one single-seed run (seed 0) and one S-seed parallel run (seeds 0 .. S-1) of the same
config, their wall times and the ratio (issue 9's target: 16 seeds in at most 3x one seed's
time), for the training loop (the metrics' last ``wall_time``) and for the whole run (with the
final evaluations and figures), with the time of episodes and update rounds in each::

    python bench/seeds.py --parallel 16                   # 1000 episodes (the default config)
    python bench/seeds.py --parallel 16 --repeat 3        # alternate 3 times (noisy machines)
    python bench/seeds.py --parallel 16 --episodes 300 --compare
    python bench/seeds.py --parallel 16 --flush-denormal  # both runs with denormals flushed

``--compare`` also trains every seed alone and compares each seed's metrics with its parallel
run: the largest difference of any metric, per-seed last-100 success and steps, and over the
seeds, for the mean steps (all, first 200 and last 100 episodes), peak force and success, a
paired sign-flip permutation test, a bootstrap 95 % interval of the paired difference and a
two-sample permutation test (with ``train.parallel_exact=false`` a seed's two runs round
differently, so they are two draws of the same process rather than a pair). Runs in
outputs/bench_seeds/<time>/{single,parallel,alone_<k>}/.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.config import REPO_ROOT, compose_plain
from mddpg.runs.compose import build
from mddpg.runs.evaluation import compare_with_p_controller, run_test_episode, zero_policy
from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore
from mddpg.runs.loop import episode_seed
from mddpg.train import train

QUIET = ["train.progress=false", "train.tensorboard=false"]
CURVE_STATISTICS = (  # (name, metrics column, episodes) compared by --compare
    ("steps, all episodes", "steps", slice(None)),
    ("steps, first 200 episodes", "steps", slice(0, 200)),
    ("steps, last 100 episodes", "steps", slice(-100, None)),
    ("peak force, all episodes", "peak_force", slice(None)),
    ("success, all episodes", "success", slice(None)),
)


def compose_config(overrides: list[str]) -> dict:
    return compose_plain("train", overrides)


def one_seed(seed: int, overrides: list[str], out: Path) -> dict:
    cfg = compose_config([*overrides, f"seed={seed}", *QUIET])
    t0 = time.perf_counter()
    random_eval = train(cfg, out)
    seconds = time.perf_counter() - t0
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))[-100:]
    first = int(rows[0]["episode"])
    p_env = build(cfg).env  # same task, controller and reward; the zero revision
    p_traces = [
        run_test_episode(p_env, zero_policy, episode_seed(seed, first + i))
        for i in range(len(rows))
    ]
    parts = build(cfg)
    restore(parts, load_checkpoint(out / CHECKPOINT))
    ev = cfg["eval"]
    robust_eval = compare_with_p_controller(
        parts, ev["episodes"], ev["seed"], "robustness", out, prefix="eval_robustness"
    )
    return {
        "seed": seed,
        "seconds": seconds,
        "train_success": np.mean([int(r["success"]) for r in rows]),
        "train_steps": np.mean([int(r["steps"]) for r in rows]),
        "p_success": np.mean([t.success for t in p_traces]),
        "p_steps": np.mean([t.steps for t in p_traces]),
        **{f"eval_{k}": v for k, v in random_eval["mddpg"].items()},
        **{f"eval_p_{k}": v for k, v in random_eval["p_controller"].items()},
        **{f"robust_{k}": v for k, v in robust_eval["mddpg"].items()},
        **{f"robust_p_{k}": v for k, v in robust_eval["p_controller"].items()},
    }


def learning_quality(args: argparse.Namespace) -> None:
    root = REPO_ROOT / "outputs" / "bench_seeds" / time.strftime("%Y-%m-%d_%H-%M-%S")
    results = [one_seed(s, args.overrides, root / f"seed_{s}") for s in range(args.seeds)]
    keys = list(results[0])
    with (root / "seeds.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(results)
    cols = [
        ("seed", "seed", "d"),
        ("train s", "seconds", ".1f"),
        ("last-100 success", "train_success", ".2f"),
        ("last-100 steps", "train_steps", ".2f"),
        ("P success", "p_success", ".2f"),
        ("P steps", "p_steps", ".2f"),
        ("eval success", "eval_success_rate", ".2f"),
        ("eval steps", "eval_mean_steps", ".2f"),
        ("eval peak F", "eval_peak_force", ".1f"),
        ("P eval peak F", "eval_p_peak_force", ".1f"),
        ("robust success", "robust_success_rate", ".2f"),
        ("robust P success", "robust_p_success_rate", ".2f"),
    ]
    print(f"overrides: {' '.join(args.overrides) or '(default)'}; runs in {root}")
    print(" | ".join(name for name, _, _ in cols))
    for r in results:
        print(" | ".join(f"{r[key]:{fmt}}" for _, key, fmt in cols))
    means = {key: np.mean([r[key] for r in results]) for _, key, _ in cols[1:]}
    print("mean | " + " | ".join(f"{means[key]:{fmt}}" for _, key, fmt in cols[1:]))


# ---------------------------------------------------------------------- parallel seeds
class PhaseClock:
    """Seconds spent in the episodes and in the update rounds of the runs (patched in)."""

    def __init__(self) -> None:
        self.seconds = {"episodes": 0.0, "updates": 0.0}

    def wrap(self, fn: Callable[..., Any], phase: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[phase] += time.perf_counter() - t0

        return timed


def _last_wall(metrics: Path) -> float:
    with metrics.open(newline="") as fh:
        return float(list(csv.DictReader(fh))[-1]["wall_time"])


def timed_single(cfg: dict, out: Path) -> dict[str, float]:
    """One single-seed run (``train``), with its phases."""
    from mddpg.runs import loop

    clock = PhaseClock()
    saved = loop.run_episode, loop.update_round
    loop.run_episode = clock.wrap(loop.run_episode, "episodes")
    loop.update_round = clock.wrap(loop.update_round, "updates")
    try:
        t0 = time.perf_counter()
        train(cfg, out)
        whole = time.perf_counter() - t0
    finally:
        loop.run_episode, loop.update_round = saved
    return {"training": _last_wall(out / "metrics.csv"), "whole": whole, **clock.seconds}


def timed_parallel(cfg: dict, out: Path) -> dict[str, float]:
    """One parallel run (``train_parallel``), with its phases."""
    from mddpg.runs import lockstep
    from mddpg.runs.parallel import seed_folder, train_parallel

    clock = PhaseClock()
    saved = lockstep.Lockstep.episode, lockstep.Lockstep.update_round
    lockstep.Lockstep.episode = clock.wrap(saved[0], "episodes")  # type: ignore[method-assign]
    lockstep.Lockstep.update_round = clock.wrap(saved[1], "updates")  # type: ignore[method-assign]
    try:
        t0 = time.perf_counter()
        train_parallel(cfg, out)
        whole = time.perf_counter() - t0
    finally:
        lockstep.Lockstep.episode, lockstep.Lockstep.update_round = saved  # type: ignore[method-assign]
    first = seed_folder(out, int(cfg["seed"]))
    return {"training": _last_wall(first / "metrics.csv"), "whole": whole, **clock.seconds}


def _read(metrics: Path) -> list[dict[str, str]]:
    with metrics.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _largest_difference(a: list[dict[str, str]], b: list[dict[str, str]]) -> float:
    """The largest |difference| of any metric (wall time aside) of two metrics files."""
    if len(a) != len(b):
        return math.inf
    worst = 0.0
    for ra, rb in zip(a, b, strict=True):
        for key, va in ra.items():
            if key in ("wall_time", "reason"):
                if key == "reason" and va != rb[key]:
                    return math.inf
                continue
            x, y = float(va or "nan"), float(rb[key] or "nan")
            if math.isnan(x) and math.isnan(y):
                continue
            worst = max(worst, abs(x - y)) if not (math.isnan(x) or math.isnan(y)) else math.inf
    return worst


def compare_seeds(cfg: dict, parallel: Path, root: Path, n: int) -> None:
    """Every seed alone against its parallel run (see the module docstring)."""
    from mddpg.runs.parallel import seed_config, seed_folder

    seeds = [int(cfg["seed"]) + k for k in range(n)]
    rows = []
    for s in seeds:
        alone = root / f"alone_{s}"
        train(seed_config(cfg, s), alone)
        a, b = _read(alone / "metrics.csv"), _read(seed_folder(parallel, s) / "metrics.csv")
        last_a, last_b = a[-100:], b[-100:]
        rows.append(
            {
                "seed": s,
                "largest_difference": _largest_difference(a, b),
                "alone_success": np.mean([int(r["success"]) for r in last_a]),
                "parallel_success": np.mean([int(r["success"]) for r in last_b]),
                "alone_steps": np.mean([int(r["steps"]) for r in last_a]),
                "parallel_steps": np.mean([int(r["steps"]) for r in last_b]),
            }
        )
    print("seed | largest metric difference | last-100 success alone / parallel | steps")
    for r in rows:
        print(
            f"{r['seed']} | {r['largest_difference']:.3g} | {r['alone_success']:.2f} / "
            f"{r['parallel_success']:.2f} | {r['alone_steps']:.2f} / {r['parallel_steps']:.2f}"
        )
    alone = [_read(root / f"alone_{s}" / "metrics.csv") for s in seeds]
    together = [_read(seed_folder(parallel, s) / "metrics.csv") for s in seeds]
    rng = np.random.default_rng(0)
    for name, column, part in CURVE_STATISTICS:
        a = np.array([np.mean([float(r[column]) for r in m[part]]) for m in alone])
        b = np.array([np.mean([float(r[column]) for r in m[part]]) for m in together])
        d = b - a
        flips = rng.choice([-1.0, 1.0], size=(10000, len(d)))
        p = float(np.mean(np.abs((flips * d).mean(axis=1)) >= abs(d.mean()) - 1e-12))
        boot = rng.choice(d, size=(10000, len(d))).mean(axis=1)
        lo, hi = np.percentile(boot, [2.5, 97.5])
        pooled = np.concatenate([a, b])
        perm = np.array([rng.permutation(pooled) for _ in range(10000)])
        gaps = perm[:, len(a) :].mean(axis=1) - perm[:, : len(a)].mean(axis=1)
        p2 = float(np.mean(np.abs(gaps) >= abs(b.mean() - a.mean()) - 1e-12))
        print(
            f"{name}: alone {a.mean():.3f} (sd {a.std(ddof=1):.3f}), parallel {b.mean():.3f} "
            f"(sd {b.std(ddof=1):.3f}); parallel - alone over {len(d)} seeds {d.mean():.3g}, "
            f"95 % bootstrap CI [{lo:.3g}, {hi:.3g}], sign-flip p = {p:.2g}, two-sample "
            f"permutation p = {p2:.2g}"
        )
    with (root / "compare.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def parallel_timing(args: argparse.Namespace) -> None:
    root = REPO_ROOT / "outputs" / "bench_seeds" / time.strftime("%Y-%m-%d_%H-%M-%S")
    if args.flush_denormal:  # Adam's first moments decay into the float32 denormal range,
        import torch  # where every operation on them is ~100x slower on x86

        torch.set_flush_denormal(True)
    extra = [f"train.episodes={args.episodes}"] if args.episodes else []
    base = [*args.overrides, *extra, *QUIET, "seed=0"]
    single_cfg = compose_config([*base, "train.parallel_seeds=1"])
    parallel_cfg = compose_config([*base, f"train.parallel_seeds={args.parallel}"])
    n = args.parallel
    print(f"overrides: {' '.join(base)}; runs in {root}")
    pairs = []
    for i in range(args.repeat):
        one = timed_single(single_cfg, root / f"single_{i}")
        many = timed_parallel(parallel_cfg, root / f"parallel_{i}")
        pairs.append((one, many))
        print(
            f"run {i}: one seed {one['training']:.1f} s training ({one['episodes']:.1f} s "
            f"episodes, {one['updates']:.1f} s updates), {one['whole']:.1f} s whole run | "
            f"{n} seeds {many['training']:.1f} s training ({many['episodes']:.1f} s episodes, "
            f"{many['updates']:.1f} s updates), {many['whole']:.1f} s whole run | ratio "
            f"{many['training'] / one['training']:.2f} training "
            f"(episodes {many['episodes'] / one['episodes']:.2f}, updates "
            f"{many['updates'] / one['updates']:.2f}), {many['whole'] / one['whole']:.2f} whole"
        )
    ratios = [m["training"] / o["training"] for o, m in pairs]
    whole = [m["whole"] / o["whole"] for o, m in pairs]
    print(
        f"{n} seeds vs 1: training ratio median {np.median(ratios):.2f} (target <= 3), whole "
        f"run {np.median(whole):.2f}; per seed {np.median(ratios) / n:.3f} of a single run's time"
    )
    if args.compare:
        compare_seeds(parallel_cfg, root / "parallel_0", root, n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--parallel", type=int, default=0, help="S: time S seeds in lockstep")
    parser.add_argument("--episodes", type=int, default=0, help="train.episodes (parallel mode)")
    parser.add_argument("--repeat", type=int, default=1, help="single/parallel pairs to time")
    parser.add_argument("--compare", action="store_true", help="also train each seed alone")
    parser.add_argument(
        "--flush-denormal",
        action="store_true",
        help="torch.set_flush_denormal(True) for both runs (changes the last bits of both)",
    )
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for conf/train.yaml")
    args = parser.parse_args()
    if args.parallel:
        parallel_timing(args)
    else:
        learning_quality(args)


if __name__ == "__main__":
    main()
