"""Learning curves from ``metrics.csv``: one run's panels, and several runs compared.

``plot_run`` draws steps, return, success rate, final depth, peak force and peak moment (each on
its own axes, with its unit), the exploration scales and the losses over the episodes of one run
(raw values faint, a rolling mean on top), titled by the run folder's name, task and overrides.
``plot_compare`` draws the rolling means of several runs, grouped (e.g. seeds of one variant) into
a mean line with a band of +- one standard deviation across the group (like the paper's Figs. 7,
8 and 10): one colour and line style per group, the legend outside the panels.
"""

from __future__ import annotations

import csv
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mddpg.schema import ConfigError

if TYPE_CHECKING:
    from matplotlib.figure import Figure


class RunNotFoundError(ConfigError, FileNotFoundError):
    """A folder given as a run that holds no usable ``metrics.csv``."""


REQUIRED_COLUMNS = ("episode", "steps", "success", "return")


def load_metrics(path: Path) -> dict[str, np.ndarray]:
    """Columns of a ``metrics.csv`` as float arrays (``reason`` is dropped); NaN where empty.

    An unreadable or empty file, one without the columns :data:`REQUIRED_COLUMNS`, or a cell
    that is not a number is a :class:`RunNotFoundError` naming the file (and line and column).
    A last line cut short (a run being written) is left out; a short line before it is not.
    """
    try:
        with Path(path).open(newline="", encoding="utf-8-sig") as fh:  # (a spreadsheet's BOM)
            reader = csv.DictReader(fh)
            rows = list(reader)
            columns = list(reader.fieldnames or [])
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise RunNotFoundError(str(path), "", f"cannot be read as a CSV file ({exc})") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise RunNotFoundError(
            str(path),
            "",
            f"missing column(s) {', '.join(missing)}; allowed: a metrics.csv written by "
            f"mddpg-train (columns {', '.join(REQUIRED_COLUMNS)}, ...)",
        )
    if rows and None in rows[-1].values():
        rows = rows[:-1]  # a last line cut short: a run still being written (or killed there)
    if not rows:
        raise RunNotFoundError(str(path), "", "no episodes yet (the file has only its header)")
    out = {}
    for key in rows[0]:
        if key == "reason":
            continue
        out[key] = np.array([_num(r[key], path, line, key) for line, r in enumerate(rows, 2)])
    return out


def _num(text: str | None, path: Path, line: int, column: str) -> float:
    """A cell as a float: NaN where empty (e.g. ``q_mean`` before the first update)."""
    if text is None or not text.strip():
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise RunNotFoundError(
            str(path),
            "",
            f"line {line}, column {column}: found {text[:40]!r}; allowed: a number, or empty "
            "(a metrics.csv as mddpg-train writes it)",
        ) from None


def rolling_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Mean over the last ``window`` values (fewer at the start), ignoring NaN; same length."""
    x = np.asarray(x, dtype=float)
    valid = ~np.isnan(x)
    csum = np.concatenate([[0.0], np.cumsum(np.where(valid, x, 0.0))])
    ccount = np.concatenate([[0], np.cumsum(valid)])
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(idx - window, 0)
    count = ccount[idx] - ccount[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, (csum[idx] - csum[lo]) / np.maximum(count, 1), np.nan)


PANELS = (
    ("steps", "steps per episode", ("steps",)),
    ("return", "return (sum of rewards)", ("return",)),
    ("success", "success rate", ("success",)),
    ("depth", "final depth [mm]", ("final_depth",)),
    ("force", "peak force [N]", ("peak_force",)),
    ("moment", "peak moment [Nm]", ("peak_moment",)),
    ("exploration", "exploration scale", ("ou_sigma", "param_sigma", "ou_mu_z")),
    ("loss", "loss (update rounds)", ("critic_loss", "actor_loss")),
)
"""(name, y label with unit, metrics columns) of each panel of :func:`plot_run`."""

LABELS = {
    "steps": "steps per episode",
    "return": "return (sum of rewards)",
    "success": "success rate",
    "final_depth": "final depth [mm]",
    "peak_force": "peak force [N]",
    "peak_moment": "peak moment [Nm]",
    "ou_sigma": "OU sigma",
    "param_sigma": "parameter-noise sigma",
    "critic_loss": "critic loss",
    "actor_loss": "actor loss",
}
"""y-axis label (with unit) of a metrics column."""


def _pyplot() -> Any:
    """``matplotlib.pyplot`` on the file-only Agg backend (imported on first use: it is slow)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_title(run: Path, width: int = 100) -> str:
    """A short title for a run folder: its name (with the sweep folder's for a numbered sweep
    job, e.g. ``2024-05-01_12-00-00/3``), its task and its command-line overrides."""
    run = Path(run)
    name = f"{run.parent.name}/{run.name}" if run.name.isdigit() else run.name
    parts = [name]
    task = _task_name(run)
    if task:
        parts.append(f"task {task}")
    overrides = run_overrides(run, ignore=())
    if overrides:
        parts.append(" ".join(overrides))
    title = " · ".join(parts)
    return title if len(title) <= width else title[: width - 3] + "..."


def _task_name(run: Path) -> str:
    """``task.name`` of a run's composed config (``.hydra/config.yaml``), or ``""``."""
    import yaml

    file = run / ".hydra" / "config.yaml"
    try:
        config = yaml.safe_load(file.read_text()) if file.is_file() else None
    except (OSError, yaml.YAMLError):
        return ""
    task = config.get("task") if isinstance(config, dict) else None
    return str(task.get("name", "")) if isinstance(task, dict) else ""


def plot_run(
    metrics: Mapping[str, np.ndarray], path: Path, title: str | None = None, window: int = 50
) -> Path:
    """The panels of :data:`PANELS` for one run into ``path`` (PNG): raw values faint, the
    rolling mean of ``window`` episodes on top. Without ``title`` the figure is titled by
    :func:`run_title` of the folder holding ``path`` (the run folder)."""
    plt = _pyplot()
    fig = run_figure(metrics, run_title(Path(path).parent) if title is None else title, window)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def run_figure(metrics: Mapping[str, np.ndarray], title: str = "", window: int = 50) -> Figure:
    """The figure of :func:`plot_run` (one axes per panel of :data:`PANELS`, in order)."""
    plt = _pyplot()
    ep = metrics["episode"]
    fig, axes = plt.subplots(4, 2, figsize=(11, 10.5), sharex=True)
    for ax, (_, label, keys) in zip(axes.ravel(), PANELS, strict=True):
        for key in keys:
            if key not in metrics or np.all(np.isnan(metrics[key])):
                continue
            y = metrics[key]
            (line,) = ax.plot(ep, rolling_mean(y, window), label=f"{key} (mean of {window})")
            if key != "success":
                ok = ~np.isnan(y)
                ax.plot(ep[ok], y[ok], color=line.get_color(), alpha=0.2, lw=0.7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if keys == ("success",):
            ax.set_ylim(-0.05, 1.05)
        if ax.lines:
            ax.legend(fontsize=7)
        else:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", color="0.5")
    for ax in axes[-1]:
        ax.set_xlabel("episode")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


LINE_STYLES = ("-", "--", ":", "-.")


def group_styles(n: int) -> list[dict[str, Any]]:
    """``n`` (colour, line style) pairs, all different up to 40: the ten colours of ``tab10``
    with solid lines, then again dashed, dotted and dash-dotted."""
    plt = _pyplot()
    colours = plt.get_cmap("tab10").colors
    return [
        {"color": colours[k % len(colours)], "ls": LINE_STYLES[(k // len(colours)) % 4]}
        for k in range(n)
    ]


def plot_compare(
    groups: Mapping[str, Sequence[Mapping[str, np.ndarray]]],
    path: Path,
    keys: Sequence[str] = ("steps", "return", "success", "peak_force", "peak_moment"),
    window: int = 50,
    title: str = "",
) -> Path:
    """:func:`compare_figure` written to ``path`` (PNG, trimmed to the legend); returns it."""
    plt = _pyplot()
    fig = compare_figure(groups, keys, window, title)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def compare_figure(
    groups: Mapping[str, Sequence[Mapping[str, np.ndarray]]],
    keys: Sequence[str] = ("steps", "return", "success", "peak_force", "peak_moment"),
    window: int = 50,
    title: str = "",
) -> Figure:
    """Rolling means of ``keys`` for every group: mean over the group's runs +- one std.

    One panel per key (three per row), y labels with units, one (colour, line style) per group
    (:func:`group_styles`) and one legend to the right of all panels, outside them.
    """
    plt = _pyplot()
    ncols = min(3, len(keys))
    nrows = math.ceil(len(keys) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.4 * ncols, 3.4 * nrows), squeeze=False, sharex=True
    )
    flat = axes.ravel()
    handles = []
    for (label, runs), style in zip(groups.items(), group_styles(len(groups)), strict=True):
        n = min(len(r["episode"]) for r in runs)
        ep = runs[0]["episode"][:n]
        for ax, key in zip(flat, keys, strict=False):
            curves = np.array(  # a column a run's file lacks (an older version): no data
                [rolling_mean(r[key][:n] if key in r else np.full(n, np.nan), window) for r in runs]
            )
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns
                mean = np.nanmean(curves, axis=0)
                std = np.nanstd(curves, axis=0)
            (line,) = ax.plot(ep, mean, lw=1.4, label=f"{label} (n={len(runs)})", **style)
            if len(runs) > 1:
                ax.fill_between(ep, mean - std, mean + std, color=style["color"], alpha=0.12)
            if ax is flat[0]:
                handles.append(line)
    for ax, key in zip(flat, keys, strict=False):
        ax.set_ylabel(LABELS.get(key, key))
        if not any(np.isfinite(line.get_ydata()).any() for line in ax.lines):
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", color="0.5")
        if key == "success":
            ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    for ax in flat[len(keys) :]:
        ax.set_visible(False)
    for ax in flat[len(keys) - ncols : len(keys)]:  # the lowest visible axes of each column
        ax.set_xlabel("episode")
        ax.xaxis.set_tick_params(labelbottom=True)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if handles:
        fig.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.0, 0.95),
            fontsize=7,
            frameon=False,
            title=f"{len(groups)} groups (n = runs pooled)",
            title_fontsize=8,
        )
    return fig


def _natural(path: Path) -> list[tuple[int, int | str]]:
    """Sort key putting sweep job ``2`` before ``10``."""
    parts = re.split(r"(\d+)", path.as_posix())
    return [(0, int(t)) if t.isdigit() else (1, t) for t in parts if t]


def find_runs(paths: Sequence[Path], source: str = "<runs>", key: str = "runs") -> list[Path]:
    """Run folders (holding ``metrics.csv``) given directly or anywhere below the paths.

    A path with no ``metrics.csv`` there or below is a :class:`RunNotFoundError` naming it as
    ``<key>[i]`` of ``source`` (the config that gave the paths).
    """
    found: list[Path] = []
    for i, p in enumerate(map(Path, paths)):
        if (p / "metrics.csv").is_file():
            found.append(p)
            continue
        below = (
            sorted((m.parent for m in p.rglob("metrics.csv")), key=_natural) if p.is_dir() else []
        )
        if not below:
            what = "a folder with no metrics.csv there or below" if p.is_dir() else "no folder"
            raise RunNotFoundError(
                source,
                f"{key}[{i}]",
                f"found '{p}', {what}; allowed: a training run folder (with metrics.csv) "
                "or a folder holding runs (a sweep)",
            )
        found.extend(below)
    if not found:
        raise RunNotFoundError(
            source, key, "found no folders; allowed: a list of run or sweep folders"
        )
    return found


SKIPPED_OVERRIDES = ("hydra.", "train.progress", "train.tensorboard", "resume")
"""Overrides that do not change what a run learns (left out of labels)."""


def run_overrides(run: Path, ignore: Sequence[str] = ("seed",)) -> list[str] | None:
    """The command-line overrides of a run (``.hydra/overrides.yaml``) minus the keys in
    ``ignore`` and :data:`SKIPPED_OVERRIDES`; ``None`` when the run has no readable list."""
    import yaml

    file = Path(run) / ".hydra" / "overrides.yaml"
    if not file.is_file():
        return None
    try:
        overrides = yaml.safe_load(file.read_text()) or []
    except (OSError, yaml.YAMLError):
        return None
    if not isinstance(overrides, list):
        return None
    return [
        str(o)
        for o in overrides
        if str(o).split("=")[0].lstrip("+~") not in ignore
        and not str(o).startswith(SKIPPED_OVERRIDES)
    ]


def run_label(run: Path, ignore: Sequence[str] = ("seed",)) -> str:
    """The overrides of :func:`run_overrides` joined, e.g. ``reward=time exploration=ou``
    (``default`` when there are none); the folder name when the run has no override list."""
    overrides = run_overrides(run, ignore)
    if overrides is None:
        return Path(run).name
    return " ".join(overrides) or "default"


def short_labels(groups: Sequence[Sequence[str]]) -> tuple[list[str], list[str]]:
    """Legend labels of groups given as override lists, without the overrides every group
    shares; returns (labels, the shared overrides). One group keeps its overrides."""
    if len(groups) < 2:
        return [" ".join(g) or "default" for g in groups], []
    shared = [o for o in groups[0] if all(o in g for g in groups[1:])]
    labels = [" ".join(o for o in g if o not in shared) or "default" for g in groups]
    return labels, shared
