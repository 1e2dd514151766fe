"""Point estimates and bootstrap confidence intervals over runs, with ``rliable``.

The unit is the run: each run gives one score per metric (e.g. its mean steps over its last 100
training episodes, or its success rate over its 50 test episodes), and the intervals resample
runs. Aggregates over runs: ``iqm`` (the interquartile mean: the mean of the middle 50 % of the
sorted scores, :func:`rliable.metrics.aggregate_iqm`), ``mean`` and ``median``. Intervals are
percentile intervals of rliable's stratified bootstrap (:class:`rliable.library.
StratifiedBootstrap`), which draws the runs anew for every stratum: here every metric (and
every point of a learning curve) is one, so each interval is that of its own metric. The
difference of two sets of runs resamples them independently
(:class:`~rliable.library.StratifiedIndependentBootstrap`), or with the same indices when both
sides are the same runs (paired: the trained policy and the P controller evaluated in the same
runs). The probability of improvement is rliable's
(:func:`rliable.metrics.probability_of_improvement`, the Mann-Whitney U statistic / (n_x n_y)).

rliable draws its indices from numpy's global random state: it is seeded with ``seed`` for
each interval and restored afterwards, so the same runs give the same report.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

Aggregate = Literal["iqm", "mean", "median"]


@dataclass(frozen=True)
class Bootstrap:
    """How intervals are computed: ``reps`` resamples, ``confidence`` (e.g. 0.95), ``seed``."""

    reps: int = 2000
    confidence: float = 0.95
    seed: int = 0


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its interval ``[lo, hi]`` over ``n`` runs (NaN when ``n`` is 0)."""

    point: float
    lo: float
    hi: float
    n: int

    @classmethod
    def none(cls, n: int = 0) -> Estimate:
        return cls(math.nan, math.nan, math.nan, n)

    def excludes_zero(self) -> int:
        """+1 when the interval lies above zero, -1 below zero, 0 when it holds zero (or NaN)."""
        if self.lo > 0:
            return 1
        if self.hi < 0:
            return -1
        return 0


def iqm(scores: np.ndarray) -> np.ndarray:
    """Interquartile mean of each column of ``scores`` (runs, k): the mean of the sorted rows
    ``int(n/4) .. n - int(n/4) - 1`` (the definition of :func:`rliable.metrics.aggregate_iqm`,
    ``scipy.stats.trim_mean(x, 0.25)``, here for every column at once)."""
    s = np.sort(scores, axis=0)
    cut = int(0.25 * s.shape[0])
    return s[cut : s.shape[0] - cut].mean(axis=0)


AGGREGATES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "iqm": iqm,
    "mean": lambda s: np.mean(s, axis=0),
    "median": lambda s: np.median(s, axis=0),
}
"""Aggregates over runs (axis 0 of a (runs, k) array)."""


def _conf_int(bs: Any, func: Callable[..., np.ndarray], boot: Bootstrap) -> np.ndarray:
    """``bs.conf_int`` with the percentile method: (2, k) lower and upper bounds. numpy's
    global random state (which rliable draws its indices from) is seeded with ``boot.seed``
    and restored afterwards."""
    # legacy global state on purpose: rliable draws from np.random.choice
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(boot.seed)  # noqa: NPY002
    try:
        return np.asarray(
            bs.conf_int(func, reps=boot.reps, size=boot.confidence, method="percentile")
        )
    finally:
        np.random.set_state(state)  # noqa: NPY002


def estimates(scores: np.ndarray, aggregate: Aggregate, boot: Bootstrap) -> list[Estimate]:
    """``aggregate`` of each column of ``scores`` (runs, k) with its interval.

    Runs with a NaN score are left out of that column (its ``n`` says how many remain).
    """
    from rliable.library import StratifiedBootstrap

    scores = np.asarray(scores, dtype=float)
    if scores.ndim != 2:
        raise ValueError(f"scores must be (runs, k), got shape {scores.shape}")
    agg = AGGREGATES[aggregate]
    out: list[Estimate | None] = [None] * scores.shape[1]
    full = [j for j in range(scores.shape[1]) if np.isfinite(scores[:, j]).all()]
    groups = [full] if full else []
    groups += [[j] for j in range(scores.shape[1]) if j not in full]
    for cols in groups:
        block = scores[:, cols]
        block = block[np.isfinite(block).all(axis=1)]
        n = block.shape[0]
        if n == 0:
            for j in cols:
                out[j] = Estimate.none()
            continue
        point = agg(block)
        bs = StratifiedBootstrap(block[:, None, :])
        ci = _conf_int(bs, lambda s: agg(s[:, 0, :]), boot)
        for i, j in enumerate(cols):
            out[j] = Estimate(float(point[i]), float(ci[0][i]), float(ci[1][i]), n)
    return [e if e is not None else Estimate.none() for e in out]


def estimate(scores: np.ndarray, aggregate: Aggregate, boot: Bootstrap) -> Estimate:
    """:func:`estimates` of one metric: ``scores`` (runs,)."""
    return estimates(np.asarray(scores, dtype=float).reshape(-1, 1), aggregate, boot)[0]


def _finite(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float).ravel()
    return x[np.isfinite(x)]


def difference(
    a: np.ndarray, b: np.ndarray, aggregate: Aggregate, boot: Bootstrap, paired: bool = False
) -> Estimate:
    """``aggregate(a) - aggregate(b)`` with its interval (``n`` the smaller side).

    ``paired``: ``a[i]`` and ``b[i]`` come from the same run, so both are drawn with the same
    indices (runs with a NaN on either side are left out); else the sides are resampled
    independently. A side of one value (a constant, e.g. "all 50 tests": 1.0) stays fixed.
    """
    from rliable.library import StratifiedBootstrap, StratifiedIndependentBootstrap

    agg = AGGREGATES[aggregate]
    if paired:
        a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
        keep = np.isfinite(a) & np.isfinite(b)
        a, b = a[keep], b[keep]
    else:
        a, b = _finite(a), _finite(b)
    n = min(len(a), len(b))
    if n == 0:
        return Estimate.none()
    point = float(agg(a[:, None])[0] - agg(b[:, None])[0])

    def diff(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.array([agg(x)[0] - agg(y)[0]])

    cls = StratifiedBootstrap if paired else StratifiedIndependentBootstrap
    bs = cls(a[:, None], b[:, None])
    ci = _conf_int(bs, diff, boot)
    return Estimate(point, float(ci[0][0]), float(ci[1][0]), n)


def pairwise_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """rliable's :func:`~rliable.metrics.probability_of_improvement` of ``x`` (n, tasks) over
    ``y`` (m, tasks) without its Mann-Whitney call per task: the share of pairs ``(i, k)``
    with ``x[i] > y[k]``, ties counting half, averaged over the tasks; a (1,) array. The same
    number (its U statistic over n m), in one comparison of all pairs: rliable's scipy call
    per bootstrap resample took half of a 20-seed report's time."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    u = (x[:, None, :] > y[None, :, :]).sum(axis=(0, 1)) + 0.5 * (
        x[:, None, :] == y[None, :, :]
    ).sum(axis=(0, 1))  # the U statistic per task, as scipy's mannwhitneyu gives it
    return np.array([float(np.mean(u / (len(x) * len(y))))])


def improvement(a: np.ndarray, b: np.ndarray, boot: Bootstrap) -> Estimate:
    """The probability that a run of ``a`` scores higher than a run of ``b`` (ties count half),
    with its interval (rliable's probability of improvement, computed by
    :func:`pairwise_improvement`, with rliable's bootstrap, the sides resampled
    independently). For a metric where lower is better pass the negated scores."""
    from rliable.library import StratifiedIndependentBootstrap

    a, b = _finite(a), _finite(b)
    n = min(len(a), len(b))
    if n == 0:
        return Estimate.none()
    poi = pairwise_improvement

    point = float(poi(a[:, None], b[:, None])[0])
    bs = StratifiedIndependentBootstrap(a[:, None], b[:, None])
    ci = _conf_int(bs, poi, boot)
    return Estimate(point, float(ci[0][0]), float(ci[1][0]), n)


def band(curves: np.ndarray, boot: Bootstrap) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs of ``curves`` (runs, T) with a pointwise bootstrap band: (mean, lo, hi),
    each (T,): at every point the runs are resampled (rliable's stratified bootstrap, every
    point a stratum); NaN points are left out of their mean."""
    from rliable.library import StratifiedBootstrap

    curves = np.asarray(curves, dtype=float)

    def mean(s: np.ndarray) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column
            return np.nanmean(s[:, 0, :], axis=0)

    m = mean(curves[:, None, :])
    if curves.shape[0] < 2:
        return m, m.copy(), m.copy()
    bs = StratifiedBootstrap(curves[:, None, :])
    ci = _conf_int(bs, mean, boot)
    return m, ci[0], ci[1]
