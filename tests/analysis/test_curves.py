"""Learning curves: the rolling mean, run discovery and labels, the plot command."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.analysis.curves import find_runs, load_metrics, plot_run, rolling_mean, run_label
from mddpg.train import METRIC_COLUMNS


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
    with pytest.raises(FileNotFoundError, match="no metrics.csv"):
        find_runs([tmp_path / "sweep" / "0" / ".hydra"])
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
