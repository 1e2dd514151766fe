"""Synthetic run folders with known numbers, written as ``mddpg-train`` writes them."""

from __future__ import annotations

import copy
import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

BASE_CONFIG: dict[str, Any] = {
    "controller": {"kp": {"x": 0.003, "z": 0.02}, "b": 0.2, "mode": "multiplicative"},
    "task": {"name": "dual_peg", "episode": {"goal_depth": 40.0, "k_max": 50}},
    "reward": {"kind": "fuzzy", "success_bonus": True, "failure_penalty": "auto"},
    "exploration": {"kind": "feedback"},
    "seed": 0,
    "seeds": 1,
    "resume": None,
    "agent": {"actor_hidden": [64, 64], "gamma": 0.95},
    "train": {"episodes": 10, "updates_every": 10, "progress": False, "tensorboard": True},
    "eval": {"episodes": 3, "start": "random", "pose": None, "seed": 12345},
}


def config(**dotted: Any) -> dict[str, Any]:
    """:data:`BASE_CONFIG` with ``dotted`` values set: ``config(**{"reward.kind": "time"})``."""
    out = copy.deepcopy(BASE_CONFIG)
    for key, value in dotted.items():
        node = out
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = value
    return out


def write_metrics(path: Path, steps: Sequence[float], **columns: Sequence[float]) -> None:
    """``metrics.csv`` with one row per episode: ``steps`` and any other columns given (success
    1, return -steps/10, peak_force 10 by default; wall_time 0.1 s per episode)."""
    n = len(steps)
    cols = {
        "episode": list(range(n)),
        "steps": list(steps),
        "success": [1] * n,
        "reason": ["success"] * n,
        "return": [-s / 10 for s in steps],
        "peak_force": [10.0] * n,
        "peak_moment": [0.5] * n,
        "final_depth": [40.5] * n,
        "wall_time": [0.1 * (i + 1) for i in range(n)],
    }
    cols.update({k: list(v) for k, v in columns.items()})
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(cols))
        for i in range(n):
            w.writerow([cols[k][i] for k in cols])


def write_eval(
    path: Path, policies: Mapping[str, Mapping[str, Sequence[float]]], seed: int = 12345
) -> None:
    """An ``eval_*episodes.csv``: per policy, the columns given (``success``, ``steps``, ...;
    missing ones filled: return -steps/10, peak_force 10, peak_moment 0.5, depth 40.5)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "policy",
                "episode",
                "seed",
                "success",
                "reason",
                "steps",
                "return",
                "peak_force",
                "peak_moment",
                "final_depth",
            ]
        )
        for policy, cols in policies.items():
            n = len(cols["steps"])
            success = cols.get("success", [1] * n)
            for i in range(n):
                w.writerow(
                    [
                        policy,
                        i,
                        seed + i,
                        int(success[i]),
                        "success" if success[i] else "max_steps",
                        cols["steps"][i],
                        cols.get("return", [-s / 10 for s in cols["steps"]])[i],
                        cols.get("peak_force", [10.0] * n)[i],
                        cols.get("peak_moment", [0.5] * n)[i],
                        40.5,
                    ]
                )


def make_run(
    folder: Path,
    cfg: Mapping[str, Any] | None = None,
    steps: Sequence[float] = (20, 18, 16, 15, 15),
    evals: Mapping[str, Mapping[str, Mapping[str, Sequence[float]]]] | None = None,
    metrics: Mapping[str, Sequence[float]] | None = None,
) -> Path:
    """A run folder: ``.hydra/config.yaml`` (``cfg``, default :data:`BASE_CONFIG`),
    ``metrics.csv`` and one evaluation file per start in ``evals`` (``{start: {policy:
    {column: values}}}``; the config's ``eval.start`` goes to ``eval_episodes.csv``, others to
    ``eval_<start>_episodes.csv``). ``evals={}`` writes none (an interrupted run)."""
    cfg = dict(cfg or BASE_CONFIG)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ".hydra").mkdir(exist_ok=True)
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    write_metrics(folder / "metrics.csv", steps, **dict(metrics or {}))
    if evals is None:
        evals = {
            cfg["eval"]["start"]: {
                "mddpg": {"steps": [17, 17, 17]},
                "p_controller": {"steps": [20, 20, 20]},
            }
        }
    for start, policies in evals.items():
        name = (
            "eval_episodes.csv" if start == cfg["eval"]["start"] else f"eval_{start}_episodes.csv"
        )
        write_eval(folder / name, policies)
    return folder
