"""eval_forces.png / episode.png: shared y-scales, goal and limit lines, the title."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

from mddpg.analysis.traces import plot_traces, traces_figure


def trace(scale: float, steps: int = 10, success: bool = True) -> SimpleNamespace:
    k = np.arange(steps + 1, dtype=float)
    force = np.column_stack([scale * np.sin(k), -scale * np.cos(k), 10 * scale * k / steps])
    moment = np.column_stack([0.1 * scale * np.sin(k), 0.2 * scale * np.cos(k), 0 * k])
    return SimpleNamespace(
        depth=4.0 * k,
        force=force,
        moment=moment,
        success=success,
        reason="success" if success else "force_limit",
        steps=steps,
    )


def hlines(ax: plt.Axes) -> list[float]:
    """y of the horizontal lines drawn with axhline (two points, same y, axes-relative x)."""
    return sorted(
        float(line.get_ydata()[0])
        for line in ax.lines
        if len(line.get_ydata()) == 2 and line.get_ydata()[0] == line.get_ydata()[1]
    )


def test_rows_share_y_scale_across_policies() -> None:
    fig = traces_figure({"mddpg": trace(1.0), "p_controller": trace(5.0, success=False)})
    axes = np.array(fig.axes).reshape(3, 2)
    for row in range(3):
        assert axes[row, 0].get_ylim() == axes[row, 1].get_ylim()
    # the larger trace sets the common scale: Fz of p_controller reaches 50 N
    assert axes[0, 0].get_ylim()[1] >= 50.0
    assert "failure (force_limit)" in axes[0, 1].get_title()
    plt.close(fig)


def test_goal_and_limit_lines_and_title() -> None:
    fig = traces_figure(
        {"mddpg": trace(3.0), "p_controller": trace(4.0)},
        "run_a: dual_peg, start=robustness",
        goal_depth=40.0,
        max_force=60.0,
        max_moment=1.0,
    )
    axes = np.array(fig.axes).reshape(3, 2)
    assert fig.get_suptitle() == "run_a: dual_peg, start=robustness"
    for col in range(2):
        assert hlines(axes[0, col]) == [60.0]  # Fz reaches 40 N; no force reaches -30 N
        assert hlines(axes[1, col]) == [-1.0, 1.0]  # moments reach +-0.8 Nm
        assert hlines(axes[2, col]) == [40.0]
    labels = [t.get_text() for t in axes[0, 0].get_legend().get_texts()]
    assert "limit ±60 N" in labels
    assert "goal 40 mm" in [t.get_text() for t in axes[2, 0].get_legend().get_texts()]
    plt.close(fig)


def test_far_limit_is_named_not_drawn() -> None:
    # moments reach 0.8 Nm; a 15 Nm limit would flatten them: it is named in a note
    fig = traces_figure({"a": trace(4.0)}, max_moment=15.0, max_force=1000.0)
    ax_f, ax_m = fig.axes[0], fig.axes[1]
    assert hlines(ax_m) == []
    assert ax_m.get_ylim()[1] < 2.0
    notes = [t.get_text() for t in ax_m.get_legend().get_texts()]
    assert notes == ["Mx", "My", "Mz", "limit ±15 Nm off scale (peak 0.8)"]
    assert "limit ±1000 N off scale (peak 40)" in [t.get_text() for t in ax_f.get_legend().texts]
    plt.close(fig)


def test_plot_traces_keeps_the_old_call(tmp_path: Path) -> None:
    path = plot_traces({"p": trace(1.0)}, tmp_path / "f.png", "title")
    assert path == tmp_path / "f.png" and path.stat().st_size > 0
    path = plot_traces({"p": trace(1.0)}, tmp_path / "g.png", goal_depth=40.0, title="t")
    assert path.stat().st_size > 0


@pytest.mark.parametrize("limit", [None, 5.0])
def test_no_lines_without_limits(limit: float | None) -> None:
    fig = traces_figure({"a": trace(1.0)}, max_force=limit)
    assert (hlines(fig.axes[0]) != []) == (limit is not None)
    assert hlines(fig.axes[2]) == []
    plt.close(fig)
