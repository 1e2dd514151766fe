"""Learning quality over seeds: MDDPG against the P controller alone.

For each seed, trains the default configuration (or the given overrides) and reports

- the final 100 training episodes' success rate and mean steps (with exploration noise), and the
  P controller alone from the same 100 start poses (same episode seeds);
- the deterministic evaluation (50 episodes, random starts) of the trained policy and the P
  controller, and the same on the robustness start condition.

    python bench/seeds.py                       # 5 seeds of the default configuration
    python bench/seeds.py --seeds 3 -- reward=time exploration=ou

Runs are kept in outputs/bench_seeds/<time>/seed_<k>/ (each a normal run folder: mddpg-eval and
mddpg-plot-episode work on it); the table is also written there as seeds.csv.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

from mddpg.config import REPO_ROOT, compose_plain
from mddpg.runs.compose import build
from mddpg.runs.evaluation import compare_with_p_controller, run_test_episode, zero_policy
from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore
from mddpg.runs.loop import episode_seed
from mddpg.train import train


def compose_config(overrides: list[str]) -> dict:
    return compose_plain("train", overrides)


def one_seed(seed: int, overrides: list[str], out: Path) -> dict:
    cfg = compose_config(
        [*overrides, f"seed={seed}", "train.progress=false", "train.tensorboard=false"]
    )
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for conf/train.yaml")
    args = parser.parse_args()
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


if __name__ == "__main__":
    main()
