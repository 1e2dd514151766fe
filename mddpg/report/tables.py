"""The report's tables, each as shown (:class:`~mddpg.report.document.Table`) and as the CSV
rows of its raw numbers (point, interval bounds and run counts unrounded)."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mddpg.report.discovery import Run, Skipped
from mddpg.report.document import Table, fmt, fmt_ci, fmt_ci_lines
from mddpg.report.performance import Cell, EvalRow
from mddpg.report.stats import Estimate
from mddpg.report.variants import Variant, short_key
from mddpg.report.verdicts import NOT_RUN, ClaimResult, Row

Record = dict[str, Any]


def write_csv(path: Path, records: Sequence[Mapping[str, Any]]) -> Path:
    """``records`` (dicts with the same keys) as a CSV file; floats unrounded, NaN empty."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        if not records:
            fh.write("\n")
            return path
        w = csv.DictWriter(fh, fieldnames=list(records[0]))
        w.writeheader()
        for r in records:
            w.writerow({k: _csv_value(v) for k, v in r.items()})
    return path


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


def _est(prefix: str, e: Estimate) -> Record:
    return {f"{prefix}": e.point, f"{prefix}_lo": e.lo, f"{prefix}_hi": e.hi, f"{prefix}_n": e.n}


def ci_name(confidence: float) -> str:
    """``"95% CI"`` for ``confidence`` 0.95 (the tables' interval, as the settings give it)."""
    return f"{100 * confidence:g}% CI"


def verdict_class(verdict: str) -> str:
    """The CSS class of a verdict cell."""
    return "v-" + verdict.replace(" ", "-")


# ------------------------------------------------------------------ claims
SYMBOLS = {"supported": "✔", "contradicted": "✘", "inconclusive": "?", NOT_RUN: "–"}


def claims_table(
    results: Sequence[ClaimResult], confidence: float = 0.95
) -> tuple[Table, list[Record]]:
    """One row per claim: id, figure, statement, verdict, and one line of evidence per
    comparison (its difference d with the interval, or why it was not run)."""
    rows, records, classes = [], [], {}
    for i, res in enumerate(results):
        c = res.claim
        lines = _evidence(res)
        rows.append([c.id, c.figure, c.statement, res.verdict, "\n".join(lines)])
        classes[(i, 3)] = verdict_class(res.verdict)
        records.append(
            {
                "claim": c.id,
                "figure": c.figure,
                "statement": c.statement,
                "verdict": res.verdict,
                "comparisons": len(res.rows),
                "supported": sum(r.verdict == "supported" for r in res.rows),
                "contradicted": sum(r.verdict == "contradicted" for r in res.rows),
                "inconclusive": sum(r.verdict == "inconclusive" for r in res.rows),
                "not_run": sum(r.verdict == NOT_RUN for r in res.rows),
                "variants": " ".join(v.id for v in res.variants),
                "evidence": " | ".join(lines),
            }
        )
    table = Table(
        "claims-table",
        "Claims",
        [
            "claim",
            "figure",
            "statement",
            "verdict",
            f"evidence: d (> 0: a better) [{ci_name(confidence)}]",
        ],
        rows,
        classes=classes,
        note="✔ supported, ✘ contradicted, ? inconclusive, – not run; the comparisons below "
        "give both sides' numbers.",
    )
    return table, records


def _evidence(res: ClaimResult) -> list[str]:
    """One line per row; rows not run for the same reason share one line."""
    lines: list[str] = []
    for r in res.rows:
        if r.verdict == NOT_RUN:
            line = f"– not run: {r.note}"
        else:
            line = (
                f"{SYMBOLS[r.verdict]} {r.label}: {_short(r, 'a')} vs {_short(r, 'b')}, "
                f"d = {fmt_ci(r.diff)}"
            )
        if line not in lines:
            lines.append(line)
    return lines


def _short(row: Row, side: str) -> str:
    """``V1``, ``V1 trained``, ``V1 P controller``, ``1.0``."""
    if side == "b" and row.constant is not None:
        return fmt(row.constant)
    v = row.a_variant if side == "a" else row.b_variant
    policy = _policy(row, side)
    return " ".join(x for x in (v.id if v else "?", policy) if x)


def _policy(row: Row, side: str) -> str:
    text = row.a_text if side == "a" else row.b_text
    for part in text.split():
        if part.startswith("policy="):
            return "trained" if part == "policy=mddpg" else "P controller"
    return ""


def _side_cell(row: Row, side: str) -> str:
    if side == "b" and row.constant is not None:
        return f"the value {fmt(row.constant)}"
    v = row.a_variant if side == "a" else row.b_variant
    if v is None:
        return row.a_text if side == "a" else row.b_text
    return f"{_short(row, side)}\n{v.label}"


def comparisons_tables(results: Sequence[ClaimResult]) -> tuple[list[Table], list[Record]]:
    """Per claim, one row per comparison and pair of variants: both sides' aggregates, the
    difference and the probability of improvement with intervals, the verdict."""
    tables, records = [], []
    for res in results:
        rows, classes = [], {}
        for row in res.rows:
            m = row.metric
            expect = (
                "a better than b"
                if row.expect == "better"
                else f"a no more than {fmt(row.margin)} worse than b"
            )
            rows.append(
                [
                    f"{row.label}\n{m.aggregate} over runs, {m.better} is better; claim: {expect}",
                    row.verdict,
                    _side_cell(row, "a"),
                    _side_cell(row, "b"),
                    fmt_ci_lines(row.a),
                    fmt_ci_lines(row.b) if row.constant is None else fmt(row.constant),
                    fmt_ci_lines(row.diff),
                    fmt_ci_lines(row.poi),
                    f"{row.a.n} / {row.b.n if row.constant is None else '–'}",
                    row.note,
                ]
            )
            classes[(len(rows) - 1, 1)] = verdict_class(row.verdict)
            records.append(_row_record(row))
        tables.append(
            Table(
                f"comparisons-{res.claim.id}",
                f"{res.claim.id}: {res.verdict}",
                [
                    "comparison",
                    "verdict",
                    "a",
                    "b",
                    "a [CI]",
                    "b [CI]",
                    "d (> 0: a better) [CI]",
                    "P(a better than b) [CI]",
                    "runs a / b",
                    "note",
                ],
                rows,
                classes=classes,
                sub=frozenset({0, 2, 3, 4, 5, 6, 7}),
            )
        )
    return tables, records


def _row_record(row: Row) -> Record:
    m = row.metric
    return {
        "claim": row.claim,
        "comparison": row.index,
        "label": row.label,
        "source": m.source,
        "column": m.column,
        "episodes": m.episodes if m.source == "train" else "",
        "start": m.start or "",
        "aggregate": m.aggregate,
        "better": m.better,
        "a_side": row.a_text,
        "b_side": row.b_text,
        "a_variant": row.a_variant.id if row.a_variant else "",
        "a_label": row.a_variant.label if row.a_variant else "",
        "b_variant": row.b_variant.id if row.b_variant else "",
        "b_label": row.b_variant.label if row.b_variant else "",
        **_est("a", row.a),
        **_est("b", row.b),
        **_est("diff", row.diff),
        **_est("poi", row.poi),
        "paired": row.paired,
        "expect": row.expect,
        "margin": row.margin,
        "verdict": row.verdict,
        "note": row.note,
    }


# ------------------------------------------------------------------ variants and runs
def variants_table(variants: Sequence[Variant]) -> tuple[Table, list[Record]]:
    """One row per variant: label, runs, seeds, episodes, hash, its differing config values."""
    rows, records = [], []
    for v in variants:
        seeds = [s for s in v.seeds]
        episodes = sorted({r.episodes for r in v.runs})
        differs = " ".join(f"{short_key(k)}={_text(val)}" for k, val in v.differs.items())
        rows.append(
            [
                v.id,
                v.label,
                str(len(v.runs)),
                seed_text(seeds),
                "/".join(str(e) for e in episodes),
                v.hash,
                _differs_summary(v.differs) or "–",
            ]
        )
        records.append(
            {
                "variant": v.id,
                "label": v.label,
                "runs": len(v.runs),
                "seeds": " ".join(str(s) for s in seeds),
                "episodes": " ".join(str(e) for e in episodes),
                "config_hash": v.hash,
                "differs": differs,
            }
        )
    table = Table(
        "variants-table",
        "Variants",
        [
            "variant",
            "label",
            "runs",
            "seeds",
            "episodes",
            "config hash",
            "config values that differ",
        ],
        rows,
        note="A variant is the set of runs whose composed configs (.hydra/config.yaml) are equal "
        "apart from the pooled keys; its hash is the SHA-256 (first 12 hex digits) of that "
        "config as canonical JSON.",
    )
    return table, records


def _differs_summary(differs: Mapping[str, Any], shown: int = 2) -> str:
    """The differing values by top-level group, at most ``shown`` per group and the count of
    the others (``task=dual_peg task.episode.k_max=50 (+25 task.*)``); variants.csv has all."""
    groups: dict[str, list[str]] = {}
    for key, value in differs.items():
        groups.setdefault(key.split(".")[0], []).append(f"{short_key(key)}={_text(value)}")
    parts = []
    for top, items in groups.items():
        text = " ".join(items[:shown])
        if len(items) > shown:
            text += f" (+{len(items) - shown} {top}.*)"
        parts.append(text)
    return "; ".join(parts)


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return "[" + ",".join(_text(v) for v in value) + "]"
    return "null" if value is None else str(value)


def seed_text(seeds: Sequence[int | None]) -> str:
    """``0-19`` for a contiguous range, else the list; duplicates marked."""
    known = [s for s in seeds if s is not None]
    dup = sorted({s for s in known if known.count(s) > 1})
    if known and sorted(set(known)) == list(range(min(known), max(known) + 1)) and len(known) > 2:
        text = f"{min(known)}-{max(known)}"
    else:
        text = ", ".join(str(s) for s in known) or "–"
    if dup:
        text += f" (seed {', '.join(map(str, dup))} more than once)"
    return text


def runs_records(variants: Sequence[Variant], skipped: Sequence[Skipped]) -> list[Record]:
    """Every run folder found: variant, seed, episodes, wall time, starts; skipped ones too."""
    out: list[Record] = []
    for v in variants:
        for r in v.runs:
            out.append(_run_record(r, v, "used", ""))
    for s in skipped:
        out.append(
            {
                "path": str(s.path),
                "status": "skipped",
                "variant": "",
                "seed": "",
                "episodes": s.episodes if s.episodes is not None else "",
                "wall_time_s": math.nan,
                "eval_starts": "",
                "reason": s.reason,
            }
        )
    return out


def _run_record(r: Run, v: Variant, status: str, reason: str) -> Record:
    return {
        "path": str(r.path),
        "status": status,
        "variant": v.id,
        "seed": r.seed if r.seed is not None else "",
        "episodes": r.episodes,
        "wall_time_s": r.wall_time,
        "eval_starts": " ".join(sorted(r.evaluations)),
        "reason": reason,
    }


def skipped_table(skipped: Sequence[Skipped]) -> Table:
    """The run folders left out, and why."""
    return Table(
        "skipped-table",
        "Run folders left out",
        ["folder", "training episodes", "reason"],
        [
            [str(s.path), str(s.episodes) if s.episodes is not None else "–", s.reason]
            for s in skipped
        ],
    )


# ------------------------------------------------------------------ performance
def final_table(
    cells: Sequence[Sequence[Cell]], last_n: int, confidence: float = 0.95
) -> tuple[Table, list[Record]]:
    """One row per variant: IQM [CI] of the training and evaluation metrics."""
    rows, records = [], []
    columns = ["variant", "runs"]
    if cells:
        for c in cells[0]:
            if c.start:
                columns.append(f"eval {_col(c.metric.column)}")
            else:
                columns.append(f"train {_col(c.metric.column)}")
        columns.insert(2 + sum(1 for c in cells[0] if not c.start), "eval start")
    for vcells in cells:
        v = vcells[0].variant
        train = [fmt_ci_lines(c.estimate) for c in vcells if not c.start]
        evals = [fmt_ci_lines(c.estimate) for c in vcells if c.start]
        start = next((c.start for c in vcells if c.start), "")
        rows.append([f"{v.id}: {v.label}", str(len(v.runs)), *train, start, *evals])
        records.extend(_cell_records(vcells))
    table = Table(
        "final-table",
        f"Final performance (IQM over runs [{ci_name(confidence)}])",
        columns,
        rows,
        sub=frozenset(range(2, len(columns))),
        note=f"train: each run's mean over its last {last_n} training episodes; eval: each run's "
        "mean over its test episodes from its own eval.start (trained policy). Returns of "
        "different rewards are on different scales.",
    )
    return table, records


def _col(column: str) -> str:
    return {"peak_force": "peak force [N]", "peak_moment": "peak moment [Nm]"}.get(column, column)


def _cell_records(cells: Sequence[Cell]) -> list[Record]:
    return [
        {
            "variant": c.variant.id,
            "label": c.variant.label,
            "source": c.metric.source,
            "column": c.metric.column,
            "start": c.start,
            "policy": c.policy if c.metric.source == "eval" else "",
            "aggregate": c.aggregate,
            "point": c.estimate.point,
            "lo": c.estimate.lo,
            "hi": c.estimate.hi,
            "runs": c.estimate.n,
            "mean": c.mean,
        }
        for c in cells
    ]


def eval_table(rows: Sequence[EvalRow], confidence: float = 0.95) -> tuple[Table, list[Record]]:
    """The 50-test tables: one row per variant, start and policy."""
    shown, records = [], []
    for r in rows:
        name = "trained (mddpg)" if r.policy == "mddpg" else "P controller"
        shown.append(
            [
                f"{r.variant.id}: {r.variant.label}",
                r.start,
                name,
                f"{r.runs} x {r.tests}",
                *(fmt_ci_lines(c.estimate) for c in r.cells),
                f"{r.all_success} / {r.runs}",
            ]
        )
        for rec in _cell_records(r.cells):
            records.append({**rec, "tests_per_run": r.tests, "runs_all_success": r.all_success})
    columns = ["variant", "start", "policy", "runs x tests"]
    if rows:
        columns += [_col(c.metric.column) for c in rows[0].cells]
    columns.append("runs with every test a success")
    table = Table(
        "eval-table",
        f"Test episodes: trained policy and P controller (mean over runs [{ci_name(confidence)}])",
        columns,
        shown,
        sub=frozenset(range(4, len(columns))),
        note="Each run's mean over its test episodes (the same start poses for both policies "
        "and for every run of a variant: reset seeds eval.seed, eval.seed + 1, ...), then the "
        "mean over runs; success is the success rate.",
    )
    return table, records
