"""The paper's robustness experiment (Fig. 12) as a table: P controller vs trained MDDPG agents.

    python bench/robustness.py                                  # dual_peg_robot, 5 seeds
    python bench/robustness.py --task dual_peg --seeds 3 --modes multiplicative
    python bench/robustness.py --episodes 300 train.updates=50   # extra overrides for training

For each action mode, ``--seeds`` agents are trained with ``mddpg-train task=<task>
rules/controller@controller=<--controller> controller.mode=<mode> seed=<k>`` (on the task's
default starts, unless an override says otherwise), then each is tested with the P controller
from the same start poses (``--tests`` episodes, the paper's 50) from the literal
robustness start and from search-phase starts. Rows: the P controller (pooled over the seeds'
test runs, which share their start poses) and MDDPG per mode, pooled over seeds: success rate,
mean steps, peak |F| and peak |M| over the states after each step, plus the range of the
per-seed success rates. Runs go to ``outputs/bench_robustness/<time>/``; ``table.csv`` there.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import time
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.config import REPO_ROOT, compose_plain
from mddpg.runs.compose import build
from mddpg.runs.evaluation import compare_with_p_controller
from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore
from mddpg.train import train

STARTS = ("robustness", "search")


def one_run(
    task: str, controller: str, mode: str, seed: int, episodes: int, extra: list[str], out: Path
) -> Any:
    """Train one agent into ``out``; return its parts with the trained weights restored."""
    cfg = compose_plain(
        "train",
        [
            f"task={task}",
            f"rules/controller@controller={controller}",
            f"controller.mode={mode}",
            f"seed={seed}",
            f"train.episodes={episodes}",
            "train.progress=false",
            "train.tensorboard=false",
            "eval.episodes=1",
            *extra,
        ],
    )
    train(cfg, out)
    parts = build(cfg)
    restore(parts, load_checkpoint(out / CHECKPOINT))
    return parts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--task", default="dual_peg_robot")
    ap.add_argument("--controller", default="paper_robot", help="controller table")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--modes", default="multiplicative,residual")
    ap.add_argument("--episodes", type=int, default=1000, help="training episodes per agent")
    ap.add_argument("--tests", type=int, default=50, help="test episodes per start")
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides for training")
    args = ap.parse_args()
    stamp = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")  # two runs never share one
    root = REPO_ROOT / "outputs" / "bench_robustness" / stamp
    rows: list[dict] = []
    pooled: dict[tuple[str, str], list[dict]] = {}
    for mode in args.modes.split(","):
        for seed in range(args.seeds):
            out = root / f"{mode}_seed{seed}"
            t0 = time.perf_counter()
            parts = one_run(
                args.task, args.controller, mode, seed, args.episodes, args.overrides, out
            )
            print(f"{mode} seed {seed}: trained in {time.perf_counter() - t0:.0f} s", flush=True)
            for start in STARTS:
                res = compare_with_p_controller(
                    parts, args.tests, 12345, start, out / f"test_{start}", f"eval_{start}"
                )
                pooled.setdefault(("p_controller", start), []).append(res["p_controller"])
                pooled.setdefault((f"mddpg_{mode}", start), []).append(res["mddpg"])
    for (policy, start), results in pooled.items():
        rates = [r["success_rate"] for r in results]
        rows.append(
            {
                "policy": policy,
                "start": start,
                "success": float(np.mean(rates)),
                "success_min": float(np.min(rates)),
                "success_max": float(np.max(rates)),
                "steps": float(np.mean([r["mean_steps"] for r in results])),
                "peak_force": float(np.max([r["peak_force"] for r in results])),
                "peak_moment": float(np.max([r["peak_moment"] for r in results])),
                "runs": len(results),
            }
        )
    with (root / "table.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"task {args.task}, {args.seeds} seeds x {args.tests} tests per start; runs in {root}")
    print("policy               start       success (per-seed range)   steps   peak F   peak M")
    for r in rows:
        print(
            f"{r['policy']:20} {r['start']:11} {r['success']:6.0%} "
            f"({r['success_min']:.0%}-{r['success_max']:.0%}){'':10} {r['steps']:6.1f} "
            f"{r['peak_force']:7.1f}  {r['peak_moment']:6.2f}"
        )


if __name__ == "__main__":
    main()
