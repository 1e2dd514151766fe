"""Claims tested against the runs: which variants each comparison pairs, the numbers, verdicts.

A comparison is evaluated once for every pair of variants it matches: a variant of side ``a``
(its config has ``where`` and ``a``'s values) with the variant of side ``b`` whose config is the
same except under the groups the sides name (``reward.kind`` frees every ``reward.*`` key), so
``a: {reward.kind: fuzzy}, b: {reward.kind: time_force}`` compares the rewards under each
exploration present. Sides that differ only in the policy compare the trained policy and the P
controller in the same runs (paired); ``b: {value: x}`` compares with a constant.

The verdict rule (:data:`RULE`) works on the interval of the difference ``d`` of the aggregates,
oriented so that ``d > 0`` means ``a`` is better.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mddpg.report.claims import Claim, ClaimsFile, Comparison, MetricSpec, Side, shown
from mddpg.report.discovery import EVAL_NUMERIC
from mddpg.report.scores import scores
from mddpg.report.stats import Bootstrap, Estimate, difference, estimate, improvement
from mddpg.report.variants import DEFAULT_POOL, Variant, pooled, select, values_of
from mddpg.schema import ConfigError, allowed_list, did_you_mean

SUPPORTED, CONTRADICTED, INCONCLUSIVE, NOT_RUN = (
    "supported",
    "contradicted",
    "inconclusive",
    "not run",
)

RULE = (
    "For each comparison, d = aggregate(a) - aggregate(b), oriented so that d > 0 means a is "
    "better (for a lower-is-better metric, d = aggregate(b) - aggregate(a)), with its "
    "{confidence:.0%} bootstrap interval [lo, hi] over runs. expect: better -> supported if "
    "lo > 0, contradicted if hi < 0, else inconclusive. expect: not_worse with a margin m -> "
    "supported if lo > -m, contradicted if hi < -m, else inconclusive. A side with fewer than "
    "{min_runs} runs makes the comparison inconclusive whatever its interval. A claim is "
    "supported when every comparison of it is, contradicted when any is, not run when none "
    "could be evaluated, else inconclusive (also when some of its comparisons were not run, "
    "e.g. a value of a listed where that no run has)."
)
"""The verdict rule, as the report states it (format with confidence and min_runs)."""


@dataclass(frozen=True)
class Settings:
    """What the verdicts depend on."""

    last_n: int = 100  # training episodes of a "last" (or "first") metric by default
    min_runs: int = 5  # fewer runs on a side: inconclusive
    bootstrap: Bootstrap = field(default_factory=Bootstrap)


@dataclass
class Row:
    """One comparison on one pair of variants (or one variant, paired or against a constant)."""

    claim: str
    index: int  # the comparison's index in its claim
    label: str
    metric: MetricSpec
    expect: str
    margin: float
    a_text: str
    b_text: str
    a_variant: Variant | None = None
    b_variant: Variant | None = None
    a: Estimate = field(default_factory=Estimate.none)
    b: Estimate = field(default_factory=Estimate.none)
    diff: Estimate = field(default_factory=Estimate.none)
    poi: Estimate = field(default_factory=Estimate.none)
    paired: bool = False
    constant: float | None = None
    verdict: str = NOT_RUN
    note: str = ""


@dataclass
class ClaimResult:
    """A claim's rows and its verdict."""

    claim: Claim
    rows: list[Row]
    verdict: str

    @property
    def variants(self) -> list[Variant]:
        """The variants its rows compare, in order, each once."""
        out: list[Variant] = []
        for r in self.rows:
            for v in (r.a_variant, r.b_variant):
                if v is not None and v not in out:
                    out.append(v)
        return out

    def counts(self) -> str:
        """``2 supported, 1 inconclusive`` over its rows."""
        order = (SUPPORTED, CONTRADICTED, INCONCLUSIVE, NOT_RUN)
        found = [r.verdict for r in self.rows]
        return ", ".join(f"{found.count(v)} {v}" for v in order if v in found)


def combine(verdicts: Sequence[str]) -> str:
    """A claim's verdict from its rows' (see :data:`RULE`)."""
    if not verdicts or all(v == NOT_RUN for v in verdicts):
        return NOT_RUN
    if CONTRADICTED in verdicts:
        return CONTRADICTED
    if all(v == SUPPORTED for v in verdicts):
        return SUPPORTED
    return INCONCLUSIVE


def verdict(diff: Estimate, expect: str, margin: float) -> str:
    """The verdict of one oriented difference interval (see :data:`RULE`)."""
    if not (np.isfinite(diff.lo) and np.isfinite(diff.hi)):
        return INCONCLUSIVE
    threshold = 0.0 if expect == "better" else -float(margin)
    if diff.lo > threshold:
        return SUPPORTED
    if diff.hi < threshold:
        return CONTRADICTED
    return INCONCLUSIVE


# ------------------------------------------------------------------ checks against the runs
def check_keys(
    claims: ClaimsFile, source: str, variants: Sequence[Variant], pool: Sequence[str]
) -> None:
    """Every config key of the claims exists in the runs' configs and is not pooled, every
    column in the runs' files; else one :class:`ConfigError` naming the claims file and key."""
    known: list[str] = []
    for v in variants:
        known.extend(k for k in v.config if k not in known)
    train_cols = sorted(
        {c for v in variants for r in v.runs for c in r.metrics} - {"episode", "reason"}
    )
    examples = ("task.name", "reward.kind", "exploration.kind", "controller.mode")
    for i, claim in enumerate(claims.claims):
        for j, comparison in enumerate(claim.comparisons):
            where = f"claims[{i}].comparisons[{j}]"
            for part in ("where", "a", "b"):
                for key in getattr(comparison, part):
                    if key in ("policy", "value") and part != "where":
                        continue
                    if pooled(key, pool):
                        raise ConfigError(
                            source,
                            f"{where}.{part}.{key}",
                            f"found '{key}', a pooled key (runs differing in it are one "
                            f"variant: pool = {allowed_list(pool)}); allowed: a key that "
                            "splits variants, e.g. " + allowed_list(examples),
                        )
                    if key not in known:
                        raise ConfigError(
                            source,
                            f"{where}.{part}.{key}",
                            "not a key of the runs' composed configs (.hydra/config.yaml); "
                            f"allowed: a dotted key such as {allowed_list(examples)}"
                            + did_you_mean(key, known),
                        )
            metric = claims.metric_of(comparison)
            cols = train_cols if metric.source == "train" else list(EVAL_NUMERIC)
            if metric.column not in cols:
                name = comparison.metric if isinstance(comparison.metric, str) else None
                key = f"metrics.{name}.column" if name else f"{where}.metric.column"
                raise ConfigError(
                    source,
                    key,
                    f"found '{metric.column}', not a column of the runs' "
                    f"{'metrics.csv' if metric.source == 'train' else 'eval_*episodes.csv'}; "
                    f"allowed: {allowed_list(cols)}{did_you_mean(metric.column, cols)}",
                )


# ------------------------------------------------------------------ evaluation
def evaluate(
    claims: ClaimsFile,
    source: str,
    variants: Sequence[Variant],
    settings: Settings,
    pool: Sequence[str] = DEFAULT_POOL,
) -> list[ClaimResult]:
    """Every claim's rows and verdict (config keys checked first: :func:`check_keys`)."""
    check_keys(claims, source, variants, pool)
    out = []
    for claim in claims.claims:
        rows: list[Row] = []
        for j, comparison in enumerate(claim.comparisons):
            rows.extend(
                _rows(claim, j, comparison, claims.metric_of(comparison), variants, settings)
            )
        out.append(ClaimResult(claim, rows, combine([r.verdict for r in rows])))
    return out


def _free(side_a: Side, side_b: Side) -> list[str]:
    """Keys the paired variants may differ in: the groups of the keys the sides name."""
    keys = [*side_a.where, *side_b.where]
    return sorted({k.rsplit(".", 1)[0] if "." in k else k for k in keys})


def partners(a: Variant, candidates: Sequence[Variant], free: Sequence[str]) -> list[Variant]:
    """The candidates (other than ``a``) equal to ``a`` outside the ``free`` groups."""
    missing = object()
    return [
        b
        for b in candidates
        if b is not a
        and all(
            a.config.get(k, missing) == b.config.get(k, missing)
            for k in set(a.config) | set(b.config)
            if not pooled(k, free)
        )
    ]


def _missing_note(variants: Sequence[Variant], where: dict, what: str) -> str:
    """Why no variant matches ``where``: the first key whose value no run has."""
    for key, value in where.items():
        if not select(variants, {key: value}):
            values = ", ".join(values_of(variants, key))
            return f"no run has {key}={shown(value)} ({what}; values in the runs: {values})"
    pairs = " ".join(f"{k}={shown(v)}" for k, v in where.items())
    return f"no run has {pairs} together ({what})"


def _missing_items(variants: Sequence[Variant], where: Mapping[str, Any], what: str) -> list[str]:
    """A note for each item of a list value in ``where`` that no variant has (with the other
    keys): a claim over ``exploration.kind: [ou, param]`` with no param runs has not been
    measured for param, which a supported verdict of the ou rows alone would hide."""
    notes = []
    for key, value in where.items():
        if not (isinstance(value, list) and len(value) > 1):
            continue
        others = {k: v for k, v in where.items() if k != key}
        for item in value:
            if not select(variants, {**others, key: item}):
                covered = ", ".join(shown(v) for v in value)
                found = ", ".join(values_of(variants, key)) or "none"
                notes.append(
                    f"no run has {key}={shown(item)} ({what} covers {key} = {covered}; values "
                    f"in the runs: {found})"
                )
    return notes


def _rows(
    claim: Claim,
    index: int,
    comparison: Comparison,
    metric: MetricSpec,
    variants: Sequence[Variant],
    settings: Settings,
) -> list[Row]:
    """The comparison's rows: one per pair of variants compared, and a not-run row for each
    item of a ``where`` list that no run has (:func:`_missing_items`)."""
    side_a, side_b = comparison.sides()
    label = comparison.label or metric.title(settings.last_n)

    def row(**kw: object) -> Row:
        return Row(
            claim.id,
            index,
            label,
            metric,
            comparison.expect,
            float(comparison.margin),
            side_a.text(),
            side_b.text(),
            **kw,  # type: ignore[arg-type]
        )

    base = select(variants, comparison.where)
    notes = _missing_items(variants, dict(comparison.where), "where") if base else []
    for side, name in ((side_a, "side a"), (side_b, "side b")):
        if base and side.value is None and side.where:
            notes += _missing_items(base, dict(side.where), name)
    matched = _matched_rows(comparison, variants, settings, row)
    return matched + [row(note=note) for note in notes]


def _matched_rows(
    comparison: Comparison,
    variants: Sequence[Variant],
    settings: Settings,
    row: Callable[..., Row],
) -> list[Row]:
    """One row per pair of variants the comparison compares (``row`` makes a row of it)."""
    side_a, side_b = comparison.sides()
    base = select(variants, comparison.where)
    if not base:
        return [row(note=_missing_note(variants, dict(comparison.where), "where"))]
    a_variants = select(base, side_a.where)
    if not a_variants:
        return [row(note=_missing_note(base, side_a.where, "side a"))]
    if side_b.value is not None:
        return [_compute(row(a_variant=v), v, None, side_a, side_b, settings) for v in a_variants]
    if side_a.where == side_b.where:
        return [
            _compute(row(a_variant=v, b_variant=v), v, v, side_a, side_b, settings)
            for v in a_variants
        ]
    b_variants = select(base, side_b.where)
    if not b_variants:
        return [row(note=_missing_note(base, side_b.where, "side b"))]
    free = _free(side_a, side_b)
    rows = []
    for va in a_variants:
        found = partners(va, b_variants, free)
        if not found:
            rows.append(
                row(
                    a_variant=va,
                    note=f"no variant of side b that equals {va.id} ({va.label}) outside "
                    f"{', '.join(free)}",
                )
            )
        for vb in found:
            rows.append(_compute(row(a_variant=va, b_variant=vb), va, vb, side_a, side_b, settings))
    return rows


def _compute(
    row: Row, va: Variant, vb: Variant | None, side_a: Side, side_b: Side, settings: Settings
) -> Row:
    """Fill ``row``'s numbers and verdict."""
    metric, boot = row.metric, settings.bootstrap
    sign = 1.0 if metric.better == "higher" else -1.0
    sa = scores(va, metric, side_a.policy, settings.last_n)
    row.a = estimate(sa, metric.aggregate, boot)
    notes = []
    if metric.source == "train" and metric.episodes not in ("all", "to_threshold"):
        n = metric.n or settings.last_n
        runs = {id(r): r for v in (va, vb) if v is not None for r in v.runs}.values()
        short = [r for r in runs if r.episodes < n]
        if short:
            notes.append(f"{len(short)} run(s) shorter than {n} episodes: all their episodes")
    lacking = int(np.sum(~np.isfinite(sa)))
    if lacking:
        notes.append(f"{lacking} run(s) of {va.id} without this metric")
    if vb is None:  # a constant
        value = float(side_b.value)  # type: ignore[arg-type]
        row.constant = value
        row.b = Estimate(value, value, value, 0)
        e = row.a
        lo, hi = sorted((sign * (e.lo - value), sign * (e.hi - value)))
        row.diff = Estimate(sign * (e.point - value), lo, hi, e.n)
        poi = improvement(sign * sa, np.array([sign * value]), boot)
        row.poi = Estimate(poi.point, poi.lo, poi.hi, e.n)
        n_min = e.n
    else:
        sb = scores(vb, metric, side_b.policy, settings.last_n)
        lacking = int(np.sum(~np.isfinite(sb)))
        if lacking:
            notes.append(f"{lacking} run(s) of {vb.id} without this metric")
        row.paired = vb is va
        row.b = estimate(sb, metric.aggregate, boot)
        row.diff = difference(sign * sa, sign * sb, metric.aggregate, boot, paired=row.paired)
        row.poi = improvement(sign * sa, sign * sb, boot)
        n_min = min(row.a.n, row.b.n)
        if row.paired:  # the difference uses the runs that have both sides' metric
            n_min = int(np.sum(np.isfinite(sa) & np.isfinite(sb)))
            notes.append("paired: the same runs")
    if n_min == 0:
        row.verdict = NOT_RUN
        notes.append("no run has this metric")
    elif n_min < settings.min_runs:
        row.verdict = INCONCLUSIVE
        notes.append(f"fewer than {settings.min_runs} runs (min_runs)")
    else:
        row.verdict = verdict(row.diff, row.expect, row.margin)
    row.note = "; ".join(notes)
    return row
