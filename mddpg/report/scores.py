"""One score per run: what a metric of the claims file (or of the report's tables) reads.

A training metric is the mean of a ``metrics.csv`` column over the run's last (or first) ``n``
episodes, or over all of them; an evaluation metric is the mean of an ``eval_*episodes.csv``
column over the test episodes of one policy from one start (a success rate for ``success``).
"""

from __future__ import annotations

import numpy as np

from mddpg.report.claims import MetricSpec
from mddpg.report.discovery import Run
from mddpg.report.variants import Variant


def run_score(run: Run, metric: MetricSpec, policy: str | None, last_n: int) -> float:
    """One run's score: the mean of ``metric.column`` over its chosen training episodes
    (``metric.n`` or ``last_n`` of them), or over the test episodes of ``policy`` (default
    ``mddpg``) at ``metric.start`` (default the run's ``eval.start``); NaN where the run has no
    such data."""
    if metric.source == "train":
        col = run.metrics.get(metric.column)
        if col is None or len(col) == 0:
            return float("nan")
        if metric.episodes == "to_threshold":
            return episodes_to_threshold(col, metric)
        n = metric.n or last_n
        part = {"last": col[-n:], "first": col[:n], "all": col}[metric.episodes]
    else:
        start = metric.start or run.eval_start
        ev = run.evaluations.get(start) if start else None
        cols = ev.policies.get(policy or "mddpg") if ev is not None else None
        if cols is None or metric.column not in cols:
            return float("nan")
        part = cols[metric.column]
    part = part[np.isfinite(part)]
    return float(part.mean()) if part.size else float("nan")


def episodes_to_threshold(col: np.ndarray, metric: MetricSpec) -> float:
    """Episodes until the moving average of ``metric.window`` episodes first reaches
    ``metric.threshold`` (<= with ``reach: below``, >= with ``above``): the episode count at the
    end of that window; a run that never reaches it scores its episode count (censored)."""
    col = np.asarray(col, dtype=float)
    w = metric.window
    if col.size < w:
        return float(col.size)
    avg = np.convolve(col, np.ones(w) / w, mode="valid")  # avg[i]: episodes i .. i + w - 1
    hit = avg <= metric.threshold if metric.reach == "below" else avg >= metric.threshold
    idx = np.flatnonzero(hit)
    return float(idx[0] + w) if idx.size else float(col.size)


def scores(variant: Variant, metric: MetricSpec, policy: str | None, last_n: int) -> np.ndarray:
    """(runs,) scores of a variant's runs (see :func:`run_score`)."""
    return np.array([run_score(r, metric, policy, last_n) for r in variant.runs], dtype=float)


def score_matrix(
    variant: Variant, metrics: list[MetricSpec], policy: str | None, last_n: int
) -> np.ndarray:
    """(runs, len(metrics)) scores of a variant's runs."""
    return np.array(
        [[run_score(r, m, policy, last_n) for m in metrics] for r in variant.runs], dtype=float
    ).reshape(len(variant.runs), len(metrics))
