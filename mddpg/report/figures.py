"""The report's figures: learning curves with bootstrap bands, and force traces.

Learning curves (as the paper's Figs. 7, 8 and 10 plot them): for every variant the moving
average of ``window`` episodes of each run (:func:`mddpg.analysis.curves.rolling_mean`), then
the mean over its runs with a pointwise bootstrap band (:func:`mddpg.report.stats.band`), for
the success rate, the steps and the peak force; one colour and line style per variant.

Force traces (Figs. 11 and 12): the P controller alone (the agent before training) and the
trained policy from the same start, drawn by :func:`mddpg.analysis.traces.plot_traces` with the
policies that ``mddpg-plot-episode run=...`` uses.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.analysis.curves import LABELS, group_styles, rolling_mean
from mddpg.report.discovery import Run
from mddpg.report.stats import Bootstrap, band
from mddpg.report.variants import Variant
from mddpg.schema import ConfigError

CURVE_METRICS = ("success", "steps", "peak_force")
"""The metrics.csv columns of the learning-curve panels."""

MAX_POINTS = 250
"""Points per curve at most (longer runs are sampled evenly; the moving average is taken over
every episode first)."""


@dataclass
class Curve:
    """One variant's curve of one metric: mean over runs and its band, at ``episode``."""

    variant: Variant
    metric: str
    episode: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    runs: int


def curves(variant: Variant, window: int, boot: Bootstrap) -> list[Curve]:
    """The :data:`CURVE_METRICS` curves of a variant (runs cut to the shortest one; a
    pointwise band: rliable resamples the runs of each episode and metric on their own)."""
    runs = [r for r in variant.runs if r.episodes > 0]
    if not runs:
        return []
    length = min(r.episodes for r in runs)
    idx = np.unique(np.linspace(0, length - 1, min(length, MAX_POINTS)).round().astype(int))
    blocks = []
    for key in CURVE_METRICS:
        blocks.append(
            np.array([_smoothed(r, key, window)[:length][idx] for r in runs], dtype=float)
        )
    mean, lo, hi = band(np.concatenate(blocks, axis=1), boot)
    episode = runs[0].metrics["episode"][:length][idx]
    out, k = [], len(idx)
    for i, key in enumerate(CURVE_METRICS):
        part = slice(i * k, (i + 1) * k)
        out.append(Curve(variant, key, episode, mean[part], lo[part], hi[part], len(runs)))
    return out


def _smoothed(run: Run, key: str, window: int) -> np.ndarray:
    col = run.metrics.get(key)
    if col is None:
        return np.full(run.episodes, math.nan)
    return rolling_mean(col, window)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_curves(
    groups: Sequence[list[Curve]], path: Path, title: str, window: int, confidence: float
) -> Path:
    """One panel per metric, one line (mean) and band per variant; legend under the panels."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(CURVE_METRICS), figsize=(13.5, 3.9), squeeze=False)
    handles = []
    styles = group_styles(len(groups))
    for group, style in zip(groups, styles, strict=True):
        for ax, c in zip(axes[0], group, strict=True):
            (line,) = ax.plot(c.episode, c.mean, lw=1.5, **style)
            if c.runs > 1:
                ax.fill_between(c.episode, c.lo, c.hi, color=style["color"], alpha=0.15, lw=0)
            if ax is axes[0][0]:
                line.set_label(f"{c.variant.id}: {c.variant.label} (n={c.runs})")
                handles.append(line)
    for ax, key in zip(axes[0], CURVE_METRICS, strict=True):
        ax.set_ylabel(LABELS.get(key, key))
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
        if key == "success":
            ax.set_ylim(-0.03, 1.03)
    fig.suptitle(
        f"{title}: mean over runs of the {window}-episode moving average, "
        f"{confidence:.0%} bootstrap band",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    if handles:
        fig.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, 0.0),
            ncol=min(3, len(handles)),
            fontsize=8,
            frameon=False,
        )
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


TRACE_NAMES = {"p_controller": "P controller (before training)", "mddpg": "MDDPG (after training)"}


def draw_traces(variant: Variant, start: str, path: Path) -> tuple[Path | None, str]:
    """The P controller's and the trained policy's first test episode from ``start`` (reset
    seed ``eval.seed``, as in the evaluation) of the variant's first run with a checkpoint,
    drawn into ``path`` with a CSV beside it; returns (path or None, what was drawn or why
    not)."""
    from mddpg.analysis.plot_episode import _run_policies, write_trace_csv
    from mddpg.analysis.traces import plot_traces
    from mddpg.runs.evaluation import run_test_episode

    run = next((r for r in variant.runs if (r.path / "checkpoint.pt").is_file()), None)
    if run is None:
        return None, f"{variant.id}: no run with checkpoint.pt, no traces"
    seed = run.eval_seed if run.eval_seed is not None else 0
    try:
        env, policies, _, _ = _run_policies(run.path)
        traces = {
            TRACE_NAMES.get(name, name): run_test_episode(e, pol, seed, start)
            for name, (e, pol) in sorted(policies.items(), key=lambda kv: kv[0] != "p_controller")
        }
    except (ConfigError, OSError) as exc:
        return None, f"{variant.id}: traces not drawn ({exc})"
    task = getattr(env, "unwrapped", env).task
    title = textwrap.shorten(
        f"{variant.id} {variant.label}: run {run.path.name} (seed {run.seed}), start={start}, "
        f"first test (reset seed {seed})",
        150,
    )
    plot_traces(
        traces,
        path,
        title,
        goal_depth=task.goal_depth,
        max_force=task.max_force,
        max_moment=task.max_moment,
    )
    write_trace_csv(traces, path.with_suffix(".csv"))
    outcome = ", ".join(
        f"{name}: {'success' if t.success else t.reason} in {t.steps} steps"
        for name, t in traces.items()
    )
    return Path(path), f"{variant.id} ({variant.label}), run {run.path}, start={start}: {outcome}"
