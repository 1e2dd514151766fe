"""Two real tiny ``mddpg-train`` runs (seeds 0 and 1) into one report: one variant, the C3
comparison (trained policy against the P controller in the same runs) with the runs' own test
numbers, and the before/after force traces drawn from a run's checkpoint."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest


def run(cwd: Path, module: str, *args: str) -> subprocess.CompletedProcess[str]:
    result = subprocess.run(
        [sys.executable, "-m", module, *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def rows(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_two_real_runs_make_a_report_with_traces(tmp_path: Path) -> None:
    for seed in (0, 1):
        run(
            tmp_path,
            "mddpg.train",
            "train.episodes=12",
            "eval.episodes=3",
            "train.progress=false",
            "train.tensorboard=false",
            f"seed={seed}",
            f"hydra.run.dir=sweep/{seed}",
        )
    run(
        tmp_path,
        "mddpg.report.app",
        "runs=[sweep]",
        "out=rep",
        "bootstrap.reps=100",
        "min_runs=2",
        "last_n=5",
        "window=3",
    )
    out = tmp_path / "rep"
    (variant,) = rows(out / "variants.csv")
    assert (variant["runs"], variant["seeds"], variant["episodes"]) == ("2", "0 1", "12")
    c3 = [r for r in rows(out / "comparisons.csv") if r["claim"] == "C3"]
    steps = next(r for r in c3 if r["column"] == "steps")
    assert steps["paired"] == "True" and steps["a_n"] == "2" and steps["b_n"] == "2"
    # the IQM of two runs is their mean: each run's mean steps over its 3 tests
    per_run = {"mddpg": [], "p_controller": []}
    for seed in (0, 1):
        tests = rows(tmp_path / "sweep" / str(seed) / "eval_episodes.csv")
        for policy, got in per_run.items():
            got.append(np.mean([float(t["steps"]) for t in tests if t["policy"] == policy]))
    assert float(steps["a"]) == pytest.approx(np.mean(per_run["mddpg"]))
    assert float(steps["b"]) == pytest.approx(np.mean(per_run["p_controller"]))
    assert steps["verdict"] in ("supported", "contradicted", "inconclusive")
    assert (out / "traces_V1_random.png").is_file()
    trace = rows(out / "traces_V1_random.csv")
    assert {t["policy"] for t in trace} == {
        "P controller (before training)",
        "MDDPG (after training)",
    }
    page = (out / "index.html").read_text()
    assert page.count('src="data:image/png;base64,') == 3  # all curves, C3's curves, traces
    assert "training wall time" in page and "mddpg 0.1.0" in page
    # jobs=2 (the default: the verdicts in a second process) and jobs=1 give the same numbers
    args = ("runs=[sweep]", "bootstrap.reps=100", "min_runs=2", "last_n=5", "window=3")
    run(tmp_path, "mddpg.report.app", *args, "out=rep1", "jobs=1", "traces=false")
    for name in ("claims.csv", "comparisons.csv", "final_performance.csv", "curves.csv"):
        assert (tmp_path / "rep1" / name).read_text() == (out / name).read_text(), name
