"""mddpg-plot-episode and the episode traces it draws."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.evaluate import run_episode, summarise, zero_policy
from mddpg.registration import make_env


def test_trace_starts_at_the_reset_state() -> None:
    env = make_env()
    obs, info = env.reset(seed=3)
    trace = run_episode(env, zero_policy, seed=3)
    assert len(trace.depth) == trace.steps + 1
    np.testing.assert_array_equal(trace.force[0], obs[6:9])
    assert trace.depth[0] == pytest.approx(info["depth"])
    assert trace.success and trace.depth[-1] >= 40.0
    s = summarise([trace])
    assert s["success_rate"] == 1.0 and s["mean_steps"] == trace.steps
    assert s["peak_force"] == pytest.approx(np.abs(trace.force[1:]).max())  # after the start


def test_plot_episode_command(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_episode",
            f"hydra.run.dir={out}",
            "start=robustness",
            "seed=1",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert (out / "episode.png").stat().st_size > 0
    with (out / "episode.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    env = make_env()
    trace = run_episode(env, zero_policy, seed=1, start="robustness")
    assert len(rows) == trace.steps + 1
    assert float(rows[0]["fz"]) == pytest.approx(trace.force[0, 2], rel=1e-5)
    assert "p_controller:" in result.stdout
