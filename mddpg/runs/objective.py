"""The number a sweeper minimises (``objective=steps``, e.g. with ``hydra-optuna-sweeper``).

``steps``: the interquartile mean (IQM: the mean of the middle 50 %, Agarwal et al. 2021) of the
steps of the last ``last`` training episodes of every seed of the run, pooled, where a failed
episode (a safety stop or K_max reached) counts as ``penalty * K_max`` steps. Lower is better;
a run that never succeeds scores ``penalty * K_max``. The training episodes carry exploration
noise: the objective measures the policy as it learns, which is what the exploration bounds
being tuned change.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.stats import trim_mean

__all__ = ["OBJECTIVES", "episode_costs", "steps_objective"]

OBJECTIVES = ("steps",)


def episode_costs(metrics: Path, k_max: int, last: int = 100, penalty: float = 2.0) -> np.ndarray:
    """The last ``last`` episodes of one ``metrics.csv``: steps, or ``penalty * k_max`` where the
    episode failed; shape (min(last, episodes),)."""
    with metrics.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.DictReader(fh))[-last:]
    if not rows:
        raise ValueError(f"{metrics}: no episodes")
    steps = np.array([float(r["steps"]) for r in rows])
    success = np.array([r["success"] in ("1", "True", "true") for r in rows])
    return np.where(success, steps, penalty * k_max)


def steps_objective(
    metrics: Sequence[Path], k_max: int, last: int = 100, penalty: float = 2.0
) -> float:
    """IQM of :func:`episode_costs` pooled over the runs' ``metrics`` files (one per seed)."""
    costs = np.concatenate([episode_costs(m, k_max, last, penalty) for m in metrics])
    return float(trim_mean(costs, 0.25))
