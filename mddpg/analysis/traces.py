"""Force, moment and depth over the steps of episodes (the paper's Figs. 11 and 12).

:func:`plot_traces` draws one column per policy with the same y-scale in every row, so the
policies compare at a glance, and marks the task's goal depth and force/moment limits.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

LIMIT_STYLE = {"color": "tab:red", "ls": "--", "lw": 1.0}
GOAL_STYLE = {"color": "tab:green", "ls": "--", "lw": 1.0}


def _pyplot() -> Any:
    """``matplotlib.pyplot`` on the file-only Agg backend (imported on first use: it is slow)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def limits_in_view(lo: float, hi: float, limit: float) -> list[float]:
    """Which of ``+limit`` and ``-limit`` to draw over data spanning ``[lo, hi]``: a side whose
    data comes at least half way to the limit (a limit far away would flatten the traces)."""
    return [level for level, near in ((limit, hi >= limit / 2), (-limit, lo <= -limit / 2)) if near]


def plot_traces(
    traces: Mapping[str, Any],
    path: Path,
    title: str = "",
    *,
    goal_depth: float | None = None,
    max_force: float | None = None,
    max_moment: float | None = None,
) -> Path:
    """:func:`traces_figure` written to ``path`` (PNG); returns ``path``."""
    plt = _pyplot()
    fig = traces_figure(
        traces, title, goal_depth=goal_depth, max_force=max_force, max_moment=max_moment
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def traces_figure(
    traces: Mapping[str, Any],
    title: str = "",
    *,
    goal_depth: float | None = None,
    max_force: float | None = None,
    max_moment: float | None = None,
) -> Figure:
    """One column per episode (e.g. "P controller" and "MDDPG"): F, M and depth over steps.

    Each trace needs ``force`` (T + 1, 3) N, ``moment`` (T + 1, 3) Nm, ``depth`` (T + 1,) mm
    (row 0 the start state), ``success``, ``reason`` and ``steps``. Rows share their y-scale
    across the columns. ``goal_depth`` (mm), ``max_force`` (N) and ``max_moment`` (Nm), where
    given, are drawn as dashed lines where the data comes half way to them (see
    :func:`limits_in_view`; a limit far from the data is named in the legend instead).
    ``title`` (e.g. the run and the start) heads the figure.
    """
    plt = _pyplot()
    names = list(traces)
    cols = max(len(names), 1)
    width = max(4.6 * cols, 6.4)
    fig, axes = plt.subplots(
        3, cols, figsize=(width, 7.8), sharex=True, sharey="row", squeeze=False
    )
    for col, name in enumerate(names):
        t = traces[name]
        steps = np.arange(len(t.depth))  # 0 = the start state
        for k, axis in enumerate("xyz"):
            axes[0, col].plot(steps, t.force[:, k], label=f"F{axis}")
            axes[1, col].plot(steps, t.moment[:, k], label=f"M{axis}")
        axes[2, col].plot(steps, t.depth, color="k", label="depth")
        outcome = "success" if t.success else f"failure ({t.reason})"
        axes[0, col].set_title(f"{name}: {outcome} in {t.steps} steps", fontsize=10)
        axes[2, col].set_xlabel("step")
    for row, (key, limit, unit, label) in enumerate(
        (("force", max_force, "N", "force"), ("moment", max_moment, "Nm", "moment"))
    ):
        axes[row, 0].set_ylabel(f"{label} [{unit}]")
        if limit is None or not names:
            continue
        data = np.concatenate([np.ravel(getattr(traces[n], key)) for n in names])
        data = data[np.isfinite(data)]
        if data.size == 0:
            continue
        shown = limits_in_view(float(data.min()), float(data.max()), float(limit))
        for col in range(cols):
            for k, level in enumerate(shown):
                axes[row, col].axhline(
                    level, **LIMIT_STYLE, label=f"limit ±{limit:g} {unit}" if k == 0 else None
                )
        if not shown:  # named in the legend, which finds a free corner
            peak = float(np.abs(data).max())
            axes[row, 0].plot(
                [], [], **LIMIT_STYLE, label=f"limit ±{limit:g} {unit} off scale (peak {peak:.3g})"
            )
    axes[2, 0].set_ylabel("depth [mm]")
    if goal_depth is not None:
        for col in range(cols):
            axes[2, col].axhline(goal_depth, **GOAL_STYLE, label=f"goal {goal_depth:g} mm")
    from matplotlib.ticker import MaxNLocator

    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for row in range(3):
        if axes[row, 0].lines:
            axes[row, 0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(textwrap.fill(title, int(width * 11)), fontsize=11)
    fig.tight_layout()
    return fig
