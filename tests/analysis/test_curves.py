"""Learning curves: the rolling mean, run discovery and labels, the plot command."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from mddpg.analysis.curves import (
    PANELS,
    RunNotFoundError,
    compare_figure,
    find_runs,
    group_styles,
    load_metrics,
    plot_run,
    rolling_mean,
    run_figure,
    run_label,
    run_title,
    short_labels,
)
from mddpg.runs.loop import METRIC_COLUMNS
from mddpg.schema import ConfigError


def test_rolling_mean_hand_values() -> None:
    x = np.array([1.0, 3.0, np.nan, 5.0, 7.0])
    np.testing.assert_allclose(rolling_mean(x, 2), [1.0, 2.0, 3.0, 5.0, 6.0])
    np.testing.assert_allclose(rolling_mean(x, 10), [1.0, 2.0, 2.0, 3.0, 4.0])
    assert np.isnan(rolling_mean(np.array([np.nan, np.nan]), 3)).all()


def fake_run(folder: Path, steps: list[int], overrides: list[str]) -> Path:
    folder.mkdir(parents=True)
    with (folder / "metrics.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=METRIC_COLUMNS)
        w.writeheader()
        for i, s in enumerate(steps):
            row = dict.fromkeys(METRIC_COLUMNS, "nan")
            row.update(
                episode=i, steps=s, success=1, reason="success", updates=0, **{"return": -s / 10}
            )
            w.writerow(row)
    (folder / ".hydra").mkdir()
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    return folder


def test_find_runs_and_labels(tmp_path: Path) -> None:
    a = fake_run(tmp_path / "sweep" / "0", [20, 18], ["seed=0", "reward=time"])
    b = fake_run(tmp_path / "sweep" / "1", [20, 16], ["seed=1", "reward=time"])
    assert find_runs([tmp_path / "sweep"]) == [a, b]
    assert run_label(a) == run_label(b) == "reward=time"
    assert run_label(a, ignore=()) == "seed=0 reward=time"
    with pytest.raises(ConfigError) as err:
        find_runs([tmp_path / "sweep", tmp_path / "sweep" / "0" / ".hydra"], source="conf/x.yaml")
    assert isinstance(err.value, FileNotFoundError)
    assert str(err.value) == (
        f"conf/x.yaml: runs[1]: found '{tmp_path / 'sweep' / '0' / '.hydra'}', a folder with no "
        "metrics.csv there or below; allowed: a training run folder (with metrics.csv) or a "
        "folder holding runs (a sweep)"
    )
    with pytest.raises(RunNotFoundError, match=r"runs\[0\]: found '.*nowhere', no folder"):
        find_runs([tmp_path / "nowhere"])
    metrics = load_metrics(a / "metrics.csv")
    np.testing.assert_array_equal(metrics["steps"], [20, 18])
    assert "reason" not in metrics
    assert plot_run(metrics, tmp_path / "c.png").stat().st_size > 0


def test_plot_curves_command_pools_seeds(tmp_path: Path) -> None:
    fake_run(tmp_path / "sweep" / "0", [20, 18, 16], ["seed=0"])
    fake_run(tmp_path / "sweep" / "1", [20, 20, 18], ["seed=1"])
    fake_run(tmp_path / "sweep" / "2", [20, 19, 19], ["seed=0", "exploration=ou"])
    out = tmp_path / "out"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_curves",
            f"hydra.run.dir={out}",
            f"runs=[{tmp_path / 'sweep'}]",
            "window=2",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    with (out / "compare.csv").open() as fh:
        rows = {r["group"]: r for r in csv.DictReader(fh)}
    assert rows["default"]["runs"] == "2" and rows["exploration=ou"]["runs"] == "1"
    # last rolling mean (window 2): seed 0 (18+16)/2 = 17, seed 1 (20+18)/2 = 19 -> 18
    assert float(rows["default"]["final_steps"]) == pytest.approx(18.0)
    assert (out / "compare.png").is_file() and (out / "curves_2.png").is_file()


def metrics_of(n: int, seed: int = 0, offset: float = 0.0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    ep = np.arange(n, dtype=float)
    steps = 30 - 10 * (1 - np.exp(-ep / 30)) + rng.normal(0, 1, n) + offset
    return {
        "episode": ep,
        "steps": steps,
        "return": -steps / 10,
        "success": (rng.random(n) < 0.7).astype(float),
        "final_depth": 40 + rng.random(n),
        "peak_force": 20 + rng.normal(0, 2, n),
        "peak_moment": 0.5 + rng.normal(0, 0.05, n),
    }


def test_run_figure_has_force_and_moment_on_their_own_axes() -> None:
    m = metrics_of(40)
    fig = run_figure(m, "t", window=5)
    by_label = {ax.get_ylabel(): ax for ax in fig.axes}
    assert [p[1] for p in PANELS] == [ax.get_ylabel() for ax in fig.axes]
    force, moment = by_label["peak force [N]"], by_label["peak moment [Nm]"]
    assert force is not moment
    # the moment's rolling mean is drawn on its own axes, on its own scale (~0.5 Nm)
    np.testing.assert_allclose(moment.lines[0].get_ydata(), rolling_mean(m["peak_moment"], 5))
    assert moment.get_ylim()[1] < 1.0 < force.get_ylim()[0]
    assert all("peak_moment" not in line.get_label() for line in force.lines)
    plt.close(fig)


def test_plot_run_titles_itself_from_the_run_folder(tmp_path: Path) -> None:
    run = fake_run(tmp_path / "2024-05-01_12-00-00" / "3", [20, 18], ["seed=3", "reward=time"])
    (run / ".hydra" / "config.yaml").write_text("task:\n  name: triple_peg\nseed: 3\n")
    assert run_title(run) == "2024-05-01_12-00-00/3 · task triple_peg · seed=3 reward=time"
    plain = tmp_path / "plain"
    plain.mkdir()
    assert run_title(plain) == "plain"
    # a long override list is cut to the width
    assert len(run_title(run, width=20)) == 20 and run_title(run, width=20).endswith("...")
    captured = {}
    original = plt.Figure.savefig

    def spy(fig: plt.Figure, *args: object, **kwargs: object) -> None:
        captured["title"] = fig.get_suptitle()
        original(fig, *args, **kwargs)

    plt.Figure.savefig = spy  # type: ignore[method-assign]
    try:
        plot_run(load_metrics(run / "metrics.csv"), run / "curves.png")
    finally:
        plt.Figure.savefig = original  # type: ignore[method-assign]
    assert captured["title"] == run_title(run)
    assert str(tmp_path) not in captured["title"]


def test_group_styles_are_all_different() -> None:
    styles = group_styles(40)
    assert len({(str(s["color"]), s["ls"]) for s in styles}) == 40
    assert len({str(s["color"]) for s in styles[:10]}) == 10


def _bbox_overlap(a: object, b: object) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1  # type: ignore[attr-defined]


def test_compare_with_16_groups_is_readable() -> None:
    groups = {
        f"exploration=ou train.lr={k}e-3": [metrics_of(60, s, offset=k) for s in range(2)]
        for k in range(16)
    }
    keys = ("steps", "return", "success", "peak_force", "peak_moment")
    fig = compare_figure(groups, keys, window=10, title="32 runs")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert fig.legends, "one figure legend"
    legend = fig.legends[0]
    assert len(legend.get_texts()) == 16
    assert [t.get_text() for t in legend.get_texts()][3] == "exploration=ou train.lr=3e-3 (n=2)"
    box = legend.get_window_extent(renderer)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == len(keys)
    for ax in visible:
        assert not _bbox_overlap(box, ax.get_window_extent(renderer)), "legend outside the axes"
    for ax in visible:
        pairs = [(str(line.get_color()), line.get_linestyle()) for line in ax.lines]
        assert len(pairs) == 16 and len(set(pairs)) == 16, "no two lines alike"
    labels = {ax.get_ylabel() for ax in visible}
    assert {"peak force [N]", "peak moment [Nm]", "steps per episode"} <= labels
    plt.close(fig)


def test_short_labels_drop_what_every_group_shares() -> None:
    labels, shared = short_labels(
        [["reward=time", "exploration=ou"], ["reward=time", "exploration=param"]]
    )
    assert labels == ["exploration=ou", "exploration=param"] and shared == ["reward=time"]
    assert short_labels([["reward=time"]]) == (["reward=time"], [])
    assert short_labels([["a=1"], []]) == (["a=1", "default"], [])


def test_load_metrics_refuses_a_file_that_is_not_a_run(tmp_path: Path) -> None:
    empty = tmp_path / "metrics.csv"
    empty.write_text(",".join(METRIC_COLUMNS) + "\n")
    with pytest.raises(RunNotFoundError, match="metrics.csv: no episodes yet"):
        load_metrics(empty)
    empty.write_text("a,b\n1,2\n")
    with pytest.raises(
        RunNotFoundError, match="missing column\\(s\\) episode, steps, success, return"
    ):
        load_metrics(empty)


def test_load_metrics_reads_empty_cells_as_nan_and_refuses_text(tmp_path: Path) -> None:
    """Empty cells (q_mean before the first update) are NaN; a last line cut short (a run
    being written) is left out; a cell that is not a number names its line and column."""
    f = tmp_path / "metrics.csv"
    head = ",".join(METRIC_COLUMNS)
    row = {c: "1" for c in METRIC_COLUMNS}

    def line(**cells: str) -> str:
        return ",".join({**row, **cells}[c] for c in METRIC_COLUMNS)

    f.write_text(f"{head}\n{line(episode='0', steps='')}\n{line(episode='1')}\n2,1\n")
    got = load_metrics(f)
    assert list(got["episode"]) == [0.0, 1.0]
    assert np.isnan(got["steps"][0]) and got["steps"][1] == 1.0
    f.write_text(f"{head}\n{line(episode='0')}\n{line(episode='1', steps='12x')}\n")
    with pytest.raises(RunNotFoundError) as bad:
        load_metrics(f)
    assert str(bad.value) == (
        f"{f}: line 3, column steps: found '12x'; allowed: a number, or empty (a metrics.csv "
        "as mddpg-train writes it)"
    )


def run_app(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_curves",
            f"hydra.run.dir={tmp_path / 'o'}",
            *args,
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )


def test_plot_curves_command_reports_config_mistakes_in_one_line(tmp_path: Path) -> None:
    result = run_app(tmp_path, f"runs=[{tmp_path / 'none'}]")
    assert result.returncode == 1 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: conf/plot_curves.yaml with overrides runs=")
    assert f"runs[0]: found '{tmp_path / 'none'}', no folder" in lines[0]
    result = run_app(tmp_path, "runs=[x]", "window=0")
    assert result.stderr.strip() == (
        "error: conf/plot_curves.yaml with overrides runs=[x] window=0: window: found the "
        "number 0; allowed: a number >= 1"
    )
    result = run_app(tmp_path)
    assert "runs: found None; allowed: a list of run or sweep folders" in result.stderr


def test_compare_draws_no_data_for_a_column_a_run_lacks() -> None:
    """A metrics.csv of an older version (no peak_force column) beside a full one: its panel
    says "no data" for that run instead of a KeyError."""
    full = metrics_of(40, 0)
    old = {k: v for k, v in metrics_of(40, 1).items() if k not in ("peak_force", "peak_moment")}
    keys = ("steps", "peak_force", "peak_moment")
    fig = compare_figure({"old": [old], "both": [old, full]}, keys, window=5)
    panels = {ax.get_ylabel(): ax for ax in fig.axes if ax.get_visible()}
    force = panels["peak force [N]"]
    old_line, both_line = force.lines[:2]
    assert np.isnan(old_line.get_ydata()).all()
    assert np.isfinite(both_line.get_ydata()).all()  # the full run's values (nanmean)
    assert not any(t.get_text() == "no data" for t in panels["peak moment [Nm]"].texts)
    plt.close(fig)


def test_plot_curves_refuses_a_pool_key_no_run_sets(tmp_path: Path) -> None:
    from mddpg.analysis.plot_curves import check_pool

    for i in range(2):
        (tmp_path / str(i) / ".hydra").mkdir(parents=True)
        (tmp_path / str(i) / ".hydra" / "overrides.yaml").write_text(f"- seed={i}\n- reward=time\n")
    runs = [tmp_path / "0", tmp_path / "1"]
    check_pool(["seed", "reward"], runs, "src")
    with pytest.raises(ConfigError) as err:
        check_pool(["rewrd"], runs, "src")
    assert str(err.value) == (
        "src: pool: found 'rewrd', a key no run's overrides set; allowed: keys they set (reward, "
        "seed) (did you mean 'reward'?)"
    )
