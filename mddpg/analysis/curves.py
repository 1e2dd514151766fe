"""Learning curves from ``metrics.csv``: one run's panels, and several runs compared.

``plot_run`` draws steps, return, success rate, peak force and moment, the exploration scales and
the losses over the episodes of one run (raw values faint, a rolling mean on top).
``plot_compare`` draws the rolling means of several runs, grouped (e.g. seeds of one variant) into
a mean line with a band of +- one standard deviation across the group (like the paper's Figs. 7,
8 and 10).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load_metrics(path: Path) -> dict[str, np.ndarray]:
    """Columns of a ``metrics.csv`` as float arrays (``reason`` is dropped); NaN where empty."""
    with Path(path).open() as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: no episodes yet")
    out = {}
    for key in rows[0]:
        if key == "reason":
            continue
        out[key] = np.array([_num(r[key]) for r in rows])
    return out


def _num(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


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
    ("return", "return", ("return",)),
    ("success", "success rate", ("success",)),
    ("force", "peak force [N] / moment [Nm]", ("peak_force", "peak_moment")),
    ("exploration", "exploration", ("ou_sigma", "param_sigma", "ou_mu_z")),
    ("loss", "loss (update rounds)", ("critic_loss", "actor_loss")),
)


def plot_run(
    metrics: Mapping[str, np.ndarray], path: Path, title: str = "", window: int = 50
) -> Path:
    """The panels of :data:`PANELS` for one run into ``path`` (PNG)."""
    ep = metrics["episode"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    for ax, (_, label, keys) in zip(axes.ravel(), PANELS, strict=True):
        for key in keys:
            if key not in metrics or np.all(np.isnan(metrics[key])):
                continue
            y = metrics[key]
            (line,) = ax.plot(ep, rolling_mean(y, window), label=f"{key} (mean of {window})")
            if key not in ("success",):
                ok = ~np.isnan(y)
                ax.plot(ep[ok], y[ok], color=line.get_color(), alpha=0.2, lw=0.7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if keys == ("success",):
            ax.set_ylim(-0.05, 1.05)
        if ax.lines:
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("episode")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_compare(
    groups: Mapping[str, Sequence[Mapping[str, np.ndarray]]],
    path: Path,
    keys: Sequence[str] = ("steps", "return", "success", "peak_force"),
    window: int = 50,
    title: str = "",
) -> Path:
    """Rolling means of ``keys`` for every group: mean over the group's runs +- one std."""
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.8), squeeze=False)
    for label, runs in groups.items():
        n = min(len(r["episode"]) for r in runs)
        ep = runs[0]["episode"][:n]
        for ax, key in zip(axes[0], keys, strict=True):
            curves = np.array([rolling_mean(r[key][:n], window) for r in runs])
            mean = np.nanmean(curves, axis=0)
            (line,) = ax.plot(ep, mean, label=f"{label} (n={len(runs)})")
            if len(runs) > 1:
                std = np.nanstd(curves, axis=0)
                ax.fill_between(ep, mean - std, mean + std, color=line.get_color(), alpha=0.2)
            ax.set_title(key, fontsize=10)
            ax.set_xlabel("episode")
            if key == "success":
                ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def find_runs(paths: Sequence[Path]) -> list[Path]:
    """Run folders (holding ``metrics.csv``) given directly or anywhere below the paths."""
    found: list[Path] = []
    for p in map(Path, paths):
        if (p / "metrics.csv").is_file():
            found.append(p)
        elif p.is_dir():
            found.extend(sorted(m.parent for m in p.rglob("metrics.csv")))
        else:
            raise FileNotFoundError(f"{p}: no run folder (no metrics.csv) there or below")
    if not found:
        raise FileNotFoundError(f"no metrics.csv under {', '.join(map(str, paths))}")
    return found


def run_label(run: Path, ignore: Sequence[str] = ("seed",)) -> str:
    """The command-line overrides of a run (from ``.hydra/overrides.yaml``) minus ``ignore``,
    e.g. ``reward=time exploration=ou``; the folder name when there are none."""
    import yaml

    file = run / ".hydra" / "overrides.yaml"
    skip = ("hydra.", "train.progress", "train.tensorboard", "resume")
    if file.is_file():
        overrides = yaml.safe_load(file.read_text()) or []
        kept = [
            o
            for o in overrides
            if o.split("=")[0].lstrip("+~") not in ignore and not o.startswith(skip)
        ]
        return " ".join(kept) or "default"
    return run.name
