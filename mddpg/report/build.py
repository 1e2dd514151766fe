"""From run folders to a report folder: the numbers, figures, CSVs and the document.

:func:`build_report` reads the runs (:mod:`~mddpg.report.discovery`), groups them into variants
(:mod:`~mddpg.report.variants`), tests the claims (:mod:`~mddpg.report.verdicts`), computes the
tables (:mod:`~mddpg.report.performance`) and figures (:mod:`~mddpg.report.figures`), writes
the CSVs and PNGs into the report folder and returns the :class:`~mddpg.report.document.Document`
that :mod:`~mddpg.report.html` and :mod:`~mddpg.report.markdown` render.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from mddpg.report import provenance
from mddpg.report.beside import Beside, beside
from mddpg.report.claims import ClaimsFile, load_claims
from mddpg.report.discovery import Skipped, discover
from mddpg.report.document import Document, Figure, Section, Table, Text
from mddpg.report.figures import Curve, curves, draw_traces, plot_curves
from mddpg.report.performance import eval_rows, final_performance, own_start
from mddpg.report.stats import Bootstrap
from mddpg.report.tables import (
    claims_table,
    comparisons_tables,
    eval_table,
    final_table,
    runs_records,
    seed_text,
    skipped_table,
    variants_table,
    write_csv,
)
from mddpg.report.variants import DEFAULT_POOL, Variant, check_distinct, check_pool, group
from mddpg.report.verdicts import RULE, ClaimResult, Settings, check_keys, evaluate
from mddpg.schema import ConfigError

CSV_FILES = {
    "claims.csv": "one row per claim: statement, verdict, how many comparisons gave which verdict",
    "comparisons.csv": "one row per comparison and pair of variants: both sides' aggregates, "
    "the difference d and the probability of improvement with their intervals, the verdict",
    "variants.csv": "variants: label, runs, seeds, episodes, config hash, differing values",
    "runs.csv": "every run folder found: variant, seed, episodes, wall time, or why it was skipped",
    "final_performance.csv": "IQM over runs with intervals of the last-N training episodes and "
    "of the evaluation (trained policy, own start), per variant",
    "eval_tests.csv": "test episodes per variant, start and policy: mean over runs with "
    "intervals, runs with every test a success",
    "curves.csv": "the learning curves as drawn: mean over runs and band per variant, metric "
    "and episode",
}


STALE = ("curves_*.png", "traces_*.png", "traces_*.csv")
"""Files of a report that a later one into the same folder may not write again."""


@dataclass(frozen=True)
class ReportSettings:
    """What :func:`build_report` needs (``conf/report.yaml``, checked by the app)."""

    runs: Sequence[Path]
    claims: str | None = "paper"
    last_n: int = 100
    window: int = 50
    min_runs: int = 5
    bootstrap: Bootstrap = field(default_factory=Bootstrap)
    traces: bool = True
    pool: Sequence[str] = DEFAULT_POOL
    source: str = "conf/report.yaml"  # names the config in messages
    jobs: int = 2  # processes: 2 computes the claims' verdicts beside the tables and curves


def build_report(settings: ReportSettings, out: Path) -> Document:
    """Write the figures and CSVs into ``out`` and return the document (see module doc).

    A mistake in the claims file or in ``runs`` is a :class:`ConfigError`; so is a list of
    folders none of which holds a complete run.
    """
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for pattern in STALE:  # figures of an earlier report into the same folder
        for old in out.glob(pattern):
            old.unlink()
    claims, claims_source = load_claims(settings.claims) if settings.claims else (None, "")
    runs, skipped = discover(settings.runs, settings.source, "runs")
    if not runs:
        first = skipped[0]
        raise ConfigError(
            settings.source,
            "runs",
            f"found {len(skipped)} run folder(s), none complete (first: {first.path}: "
            f"{first.reason}); allowed: folders holding training runs with metrics.csv, "
            ".hydra/config.yaml and their evaluation (eval_episodes.csv)",
        )
    check_pool(settings.pool, runs, settings.source)
    check_distinct(runs, settings.source, settings.pool)
    variants = group(runs, settings.pool)
    verdict_settings = Settings(settings.last_n, settings.min_runs, settings.bootstrap)
    pending: Beside[list[ClaimResult]] | None = None
    if claims is not None:  # the verdicts (half the time) in a second process, with jobs: 2
        check_keys(claims, claims_source, variants, settings.pool)  # its mistakes first
        args = (claims, claims_source, variants, verdict_settings, settings.pool)
        pending = beside(evaluate, *args) if settings.jobs > 1 else None
        results = evaluate(*args) if pending is None else []
    else:
        results = []
    boot = settings.bootstrap
    try:
        final = final_performance(variants, settings.last_n, boot)
        tests = eval_rows(variants, boot)
        curve_map = {v.id: curves(v, settings.window, boot) for v in variants}
        if pending is not None:
            results = pending.result()
    finally:
        if pending is not None:
            pending.cancel()
    figures = _curve_figures(variants, results, curve_map, settings, out)
    traces = _traces(results, out) if settings.traces else []

    claims_t, claims_rec = claims_table(results, settings.bootstrap.confidence)
    comp_t, comp_rec = comparisons_tables(results)
    var_t, var_rec = variants_table(variants)
    final_t, final_rec = final_table(final, settings.last_n, settings.bootstrap.confidence)
    eval_t, eval_rec = eval_table(tests, settings.bootstrap.confidence)
    write_csv(out / "claims.csv", claims_rec)
    write_csv(out / "comparisons.csv", comp_rec)
    write_csv(out / "variants.csv", var_rec)
    write_csv(out / "runs.csv", runs_records(variants, skipped))
    write_csv(out / "final_performance.csv", final_rec)
    write_csv(out / "eval_tests.csv", eval_rec)
    write_csv(out / "curves.csv", _curve_records(curve_map))

    training, jobs = training_time(runs)
    seconds = time.perf_counter() - t0
    facts = [
        ("generated", provenance.now()),
        ("version", provenance.version()),
        ("machine", provenance.machine()),
        ("runs", _runs_text(runs, skipped)),
        ("variants", _variants_text(variants)),
        (
            "training wall time",
            f"{provenance.duration(training)} in all (sum over {jobs} training jobs of the last "
            "wall_time of metrics.csv; the seeds of a parallel run share one clock and count "
            "once, with their longest)",
        ),
        ("report time", f"{provenance.duration(seconds)} (statistics, figures, traces)"),
        ("claims", claims_source or "none (claims=null)"),
        (
            "statistics",
            f"last {settings.last_n} episodes, moving average {settings.window}, "
            f"{boot.confidence:.0%} intervals from {boot.reps} bootstrap resamples "
            f"(seed {boot.seed}), min_runs {settings.min_runs}",
        ),
    ]
    sections = _sections(
        settings,
        claims,
        results,
        (claims_t, comp_t, var_t, final_t, eval_t),
        figures,
        traces,
        skipped,
    )
    return Document("MDDPG report", facts, sections)


PARALLEL_MARKER = "parallel.yaml"  # mddpg.runs.parallel.MARKER (not imported: it needs torch)


def training_time(runs: Sequence) -> tuple[float, int]:
    """(seconds, jobs): the training wall time of ``runs`` summed over the jobs that trained
    them. The seeds of a parallel run (folders ``seed_<k>`` beside a ``parallel.yaml``) ran
    together, each ``wall_time`` the whole run's clock: they count once, with their longest.
    Runs without a finite wall time are left out."""
    jobs: dict[Path, float] = {}
    for r in runs:
        w = r.wall_time
        if not math.isfinite(w):
            continue
        parent = Path(r.path).parent
        key = parent if (parent / PARALLEL_MARKER).is_file() else Path(r.path)
        jobs[key] = max(jobs.get(key, 0.0), w)
    return float(sum(jobs.values())), len(jobs)


def _runs_text(runs: Sequence, skipped: Sequence[Skipped]) -> str:
    text = f"{len(runs)} used"
    if skipped:
        text += f", {len(skipped)} skipped (see Runs)"
    return text


def _variants_text(variants: Sequence[Variant]) -> str:
    """``2: V1 (config 120ec03d29f7) seeds 0-4; V2 (...) seeds 0, 1``."""
    parts = [f"{v.id} (config {v.hash}) seeds {seed_text(v.seeds)}" for v in variants]
    return f"{len(variants)}: " + "; ".join(parts)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_") or "x"


def _curve_figures(
    variants: Sequence[Variant],
    results: Sequence[ClaimResult],
    curve_map: dict[str, list[Curve]],
    settings: ReportSettings,
    out: Path,
) -> list[tuple[str, Figure]]:
    """(claim id or "", figure): all variants, then the variants of each claim."""
    conf = settings.bootstrap.confidence
    figs = []
    groups = [curve_map[v.id] for v in variants if curve_map[v.id]]
    if groups:
        path = plot_curves(groups, out / "curves_all.png", "all variants", settings.window, conf)
        figs.append(("", Figure(path, "Learning curves of every variant.")))
    for res in results:
        vs = [v for v in res.variants if curve_map.get(v.id)]
        if not vs:
            continue
        name = f"curves_{_slug(res.claim.id)}.png"
        title = f"{res.claim.id} ({res.claim.figure})" if res.claim.figure else res.claim.id
        path = plot_curves([curve_map[v.id] for v in vs], out / name, title, settings.window, conf)
        figs.append((res.claim.id, Figure(path, f"{title}: the variants its comparisons use.")))
    return figs


def _curve_records(curve_map: dict[str, list[Curve]]) -> list[dict]:
    out = []
    for drawn in curve_map.values():
        for c in drawn:
            for k in range(len(c.episode)):
                out.append(
                    {
                        "variant": c.variant.id,
                        "label": c.variant.label,
                        "metric": c.metric,
                        "episode": int(c.episode[k]),
                        "mean": float(c.mean[k]),
                        "lo": float(c.lo[k]),
                        "hi": float(c.hi[k]),
                        "runs": c.runs,
                    }
                )
    return out


def _traces(results: Sequence[ClaimResult], out: Path) -> list[tuple[str, Figure | Text]]:
    """(claim id, figure or a note) for the evaluated variants of claims with ``traces``."""
    done: dict[tuple[str, str], Figure | Text] = {}
    found = []
    for res in results:
        if not res.claim.traces:
            continue
        for row in res.rows:
            v = row.a_variant
            if v is None or row.metric.source != "eval":
                continue
            start = row.metric.start or own_start(v)
            key = (v.id, start)
            if key not in done:
                path, text = draw_traces(v, start, out / f"traces_{v.id}_{_slug(start)}.png")
                done[key] = Figure(path, text) if path is not None else Text(text, "note")
                found.append((res.claim.id, done[key]))
    return found


def _sections(
    settings: ReportSettings,
    claims: ClaimsFile | None,
    results: Sequence[ClaimResult],
    tables: tuple[Table, list[Table], Table, Table, Table],
    figures: list[tuple[str, Figure]],
    traces: list[tuple[str, Figure | Text]],
    skipped: Sequence[Skipped],
) -> list[Section]:
    claims_t, comp_t, var_t, final_t, eval_t = tables
    boot = settings.bootstrap
    rule = RULE.format(confidence=boot.confidence, min_runs=settings.min_runs)
    claims_blocks: list = []
    if claims is None:
        claims_blocks.append(Text("No claims file (claims=null): no verdicts.", "note"))
    else:
        if claims.description:
            claims_blocks.append(Text(claims.description, "note"))
        claims_blocks += [claims_t, Text("Verdict rule. " + rule, "rule")]
    sections = [Section("claims", "Claims", claims_blocks)]
    if comp_t:
        sections.append(
            Section(
                "comparisons",
                "Comparisons behind the verdicts",
                [
                    Text(
                        "a and b: the variants (V1, V2, ... as in Variants) and, for the "
                        "evaluation, the policy (trained: mddpg; P controller: the controller "
                        "alone in the same runs). a [CI], b [CI]: the aggregate over runs of "
                        "each run's score; d: the difference, oriented so that d > 0 means a "
                        "is better; P(a better than b): the probability that a run of a "
                        "scores better than a run of b.",
                        "note",
                    ),
                    *comp_t,
                ],
            )
        )
    sections += [
        Section(
            "variants",
            "Variants",
            [
                var_t,
                Text(
                    "Pooled keys (runs differing only in these are one variant): "
                    + ", ".join(f"`{k}`" for k in settings.pool),
                    "note",
                ),
            ],
        ),
        Section("final", "Final performance", [final_t]),
    ]
    sections.append(
        Section("curves", "Learning curves", [f for claim_id, f in figures if not claim_id])
    )
    named = {r.claim.id: r.claim for r in results}
    for claim_id, fig in figures:
        if claim_id:
            fig_name = named[claim_id].figure
            title = f"{claim_id} ({fig_name})" if fig_name else claim_id
            sections.append(Section(f"curves-{_slug(claim_id)}", title, [fig], level=3))
    sections.append(Section("tests", "Test episodes", [eval_t]))
    trace_blocks: list = [
        Text(
            "Forces, moments and depth over the first test episode (Figs. 11 and 12): the P "
            "controller alone, which is the agent before training, and the trained policy from "
            "the same start and noise, for the evaluated variants of the claims that ask for "
            "traces (traces: true).",
            "note",
        )
    ]
    trace_blocks += [b for _, b in traces]
    if not traces:
        trace_blocks.append(Text("No traces: no claim asks for them, or traces=false.", "note"))
    sections.append(Section("traces", "Force traces", trace_blocks))
    run_blocks: list = [
        Text(
            "Every folder at or below the given paths that holds metrics.csv is a run folder "
            "(runs.csv lists them all). A run without .hydra/config.yaml or without its "
            "evaluation files (interrupted) is left out of every table and figure.",
            "note",
        )
    ]
    run_blocks.append(skipped_table(skipped) if skipped else Text("No run folder was left out."))
    sections.append(Section("runs", "Runs", run_blocks))
    sections.append(Section("method", "Method", [Text(t) for t in _method(settings)]))
    files = Table(
        "files-table",
        "Files of this folder",
        ["file", "what"],
        [[name, what] for name, what in CSV_FILES.items()]
        + [["*.png", "the figures of this page"], ["traces_*.csv", "the traces drawn"]],
    )
    sections.append(Section("files", "Files", [files]))
    return sections


def _method(settings: ReportSettings) -> list[str]:
    boot = settings.bootstrap
    return [
        "The unit is the run (one seed of one variant). Each run gives one score per metric: "
        f"for training metrics its mean over its last {settings.last_n} episodes (a claim's "
        "metric may take the first n or all episodes: all episodes is the area under the "
        "learning curve, a measure of convergence speed); for evaluation metrics its mean over "
        "its test episodes (the success rate for success).",
        "Aggregates over runs: the interquartile mean (IQM, the mean of the middle 50 % of the "
        "sorted run scores, robust to a few outlying seeds), or the mean where a table says "
        f"so. Intervals: {boot.confidence:.0%} percentile intervals of rliable's stratified "
        f"bootstrap ({boot.reps} resamples, random state {boot.seed}); with one score per run "
        "and one task, it resamples whole runs. Differences between two variants resample "
        "them independently; the trained policy against the P controller in the same runs is "
        "resampled with the same runs (paired). The probability of improvement P(a better "
        "than b) is rliable's (Mann-Whitney U / (n_a n_b), ties counted half).",
        "Learning curves: each run's moving average over the last "
        f"{settings.window} episodes, then the mean over the variant's runs with a pointwise "
        "bootstrap band (each episode's runs resampled on their own: a marginal band, not one "
        "of whole curves); runs of different lengths are cut to the shortest. Two tables' "
        "intervals of one statistic come from separate resamplings and may differ in the last "
        "digit.",
    ]
