"""The numbers of the report's tables: final performance per variant, and the 50-test tables.

Final performance: the IQM over runs (with its interval) of each run's mean over its last
``last_n`` training episodes (success rate, steps, peak force, return) and of its evaluation
from its own ``eval.start`` (the trained policy: success rate, steps, peak force). The 50-test
tables: for every start a variant was evaluated from and both policies (trained, P controller),
the mean over runs (pooled over seeds: every run has the same number of tests) with its
interval, and how many runs succeeded in every test.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mddpg.report.claims import POLICIES, MetricSpec
from mddpg.report.scores import score_matrix
from mddpg.report.stats import Aggregate, Bootstrap, Estimate, estimates
from mddpg.report.variants import Variant

FINAL_TRAIN = (
    ("success", "higher"),
    ("steps", "lower"),
    ("peak_force", "lower"),
    ("return", "higher"),
)
"""Training columns of the final-performance table (last ``last_n`` episodes)."""

FINAL_EVAL = (("success", "higher"), ("steps", "lower"), ("peak_force", "lower"))
"""Evaluation columns of the final-performance table (trained policy, the run's own start)."""

EVAL_COLUMNS = (
    ("success", "higher"),
    ("steps", "lower"),
    ("peak_force", "lower"),
    ("peak_moment", "lower"),
    ("return", "higher"),
)
"""Columns of the 50-test tables."""


@dataclass
class Cell:
    """One aggregate of one metric of one variant (a table cell and a CSV row)."""

    variant: Variant
    metric: MetricSpec
    policy: str
    start: str  # "" for training metrics; the start of an evaluation
    aggregate: str
    estimate: Estimate
    mean: float  # plain mean over runs (no interval), for reference


def _cells(
    variant: Variant,
    metrics: list[MetricSpec],
    policy: str,
    start: str,
    aggregate: Aggregate,
    last_n: int,
    boot: Bootstrap,
) -> list[Cell]:
    matrix = score_matrix(variant, metrics, policy, last_n)
    ests = estimates(matrix, aggregate, boot)
    means = [float(np.nanmean(col)) if np.isfinite(col).any() else math.nan for col in matrix.T]
    return [
        Cell(variant, m, policy, start, aggregate, e, mean)
        for m, e, mean in zip(metrics, ests, means, strict=True)
    ]


def own_start(variant: Variant) -> str:
    """The variant's ``eval.start`` (the start of its ``eval_episodes.csv``)."""
    starts = [r.eval_start for r in variant.runs if r.eval_start]
    return starts[0] if starts else "random"


def final_performance(
    variants: Sequence[Variant], last_n: int, boot: Bootstrap
) -> list[list[Cell]]:
    """Per variant: the cells of :data:`FINAL_TRAIN` then :data:`FINAL_EVAL` (IQM)."""
    out = []
    for v in variants:
        train = [MetricSpec(source="train", column=c, better=b) for c, b in FINAL_TRAIN]
        evals = [MetricSpec(source="eval", column=c, better=b) for c, b in FINAL_EVAL]
        cells = _cells(v, train, "mddpg", "", "iqm", last_n, boot)
        cells += _cells(v, evals, "mddpg", own_start(v), "iqm", last_n, boot)
        out.append(cells)
    return out


def starts_of(variant: Variant) -> list[str]:
    """The starts any run of the variant was evaluated from, its own ``eval.start`` first."""
    own = own_start(variant)
    found = sorted({s for r in variant.runs for s in r.evaluations})
    return [own] * (own in found) + [s for s in found if s != own]


@dataclass
class EvalRow:
    """One (variant, start, policy) row of the 50-test tables."""

    variant: Variant
    start: str
    policy: str
    tests: int  # test episodes per run (the most common count)
    runs: int  # runs evaluated from this start
    all_success: int  # runs that succeeded in every test
    cells: list[Cell]


def eval_rows(variants: Sequence[Variant], boot: Bootstrap) -> list[EvalRow]:
    """Rows for every variant, start and policy (mean over runs with intervals)."""
    rows = []
    for v in variants:
        for start in starts_of(v):
            for policy in POLICIES:
                evals = [r.evaluations[start] for r in v.runs if start in r.evaluations]
                counts = [e.tests(policy) for e in evals if e.tests(policy)]
                if not counts:
                    continue
                metrics = [
                    MetricSpec(source="eval", column=c, better=b, start=start)
                    for c, b in EVAL_COLUMNS
                ]
                cells = _cells(v, metrics, policy, start, "mean", 0, boot)
                success = [e.policies[policy]["success"] for e in evals if e.tests(policy)]
                rows.append(
                    EvalRow(
                        v,
                        start,
                        policy,
                        max(set(counts), key=counts.count),
                        len(counts),
                        sum(bool(np.all(s == 1)) for s in success),
                        cells,
                    )
                )
    return rows
