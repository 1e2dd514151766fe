"""mddpg-plot-episode and the episode traces it draws."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.analysis.plot_episode import PlotEpisodeAppSchema, refuse_run_overrides
from mddpg.registration import make_env
from mddpg.runs.evaluation import run_test_episode, summarise, zero_policy
from mddpg.schema import ConfigError, validate


def test_trace_starts_at_the_reset_state() -> None:
    env = make_env()
    obs, info = env.reset(seed=3)
    trace = run_test_episode(env, zero_policy, seed=3)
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
    trace = run_test_episode(env, zero_policy, seed=1, start="robustness")
    assert len(rows) == trace.steps + 1
    assert float(rows[0]["fz"]) == pytest.approx(trace.force[0, 2], rel=1e-5)
    assert "p_controller:" in result.stdout


def plot_episode(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mddpg.analysis.plot_episode", f"hydra.run.dir={tmp_path}", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )


def test_controller_with_run_is_refused_in_one_line(tmp_path: Path) -> None:
    result = plot_episode(tmp_path, "run=outputs/train/x", "controller=authors_code")
    assert result.returncode == 1 and "Traceback" not in result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: conf/plot_episode.yaml with overrides ")
    assert ": controller: found controller=authors_code with run=outputs/train/x; " in line
    assert "the task and controller the run was trained with" in line
    assert line.endswith("drop run=: mddpg-plot-episode controller=authors_code")
    assert not (tmp_path / "episode.png").exists()


def test_refuse_run_overrides() -> None:
    src = "conf/plot_episode.yaml"
    refuse_run_overrides(["start=robustness", "seed=3", "run=r"], "r", src)  # allowed
    for given, key in [
        ("task=triple_peg", "task"),
        ("task.episode.k_max=3", "task.episode.k_max"),
        ("+controller=paper_robot", "controller"),
    ]:
        with pytest.raises(ConfigError) as err:
            refuse_run_overrides(["seed=1", given], "r", src)
        assert err.value.key == key and f"found {given} with run=r" in str(err.value)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"out": "a/b.png"}, "out: found the text 'a/b.png'; allowed: a file name ending in .png"),
        ({"out": "b.pdf"}, "out: found the text 'b.pdf'"),
        ({"start": "robust"}, "start: found the text 'robust'; allowed: random | robustness"),
        (
            {"pose": [0, 0, 1]},
            "pose: found a list of 3; allowed: null or 6 numbers [Px, Py, Pz, Ox, Oy, Oz]",
        ),
        (
            {"start": "exact"},
            "pose: found None; allowed: 6 numbers [Px, Py, Pz, Ox, Oy, Oz] "
            "(mm, deg) when start is 'exact'",
        ),
        (
            {"pose": [0, 0, -5, 0, 0, 0]},
            "pose: found [0.0, 0.0, -5.0, 0.0, 0.0, 0.0] with start 'random'; allowed: null, "
            "or start=exact",
        ),
        ({"seed": -1}, "seed: found the number -1; allowed: a number >= 0"),
        ({"controler": "x"}, "controler: unknown key; allowed: task, controller, start"),
    ],
)
def test_config_mistakes(change: dict, message: str) -> None:
    raw = {"task": {}, "controller": "paper_sim", "start": "random", "pose": None, "seed": 0}
    raw.update({"run": None, "out": "episode.png", **change})
    with pytest.raises(ConfigError) as err:
        validate(PlotEpisodeAppSchema, raw, "conf/plot_episode.yaml")
    assert str(err.value).startswith(f"conf/plot_episode.yaml: {message}")
