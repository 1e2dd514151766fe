"""A ``-m`` sweep that would overwrite a sweep's record or launch no job: refused up front."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.schema import ConfigError
from mddpg.sweep_guard import check_sweep_folder, empty_sweeps


def test_empty_sweeps_are_found_on_the_command_line_and_in_the_sweepers_params() -> None:
    overrides = ["seed=range(0,0)", "train.episodes=3", "agent.tau=0.01,0.02", "+x=range(5,2)"]
    params = {"variant": "a,b", "agent.gamma": "interval(0.9,0.99)", "seed": "range(0,10,-1)"}
    assert empty_sweeps(overrides, params) == [
        ("command line", "seed", "range(0,0)"),
        ("command line", "+x", "range(5,2)"),
        ("hydra.sweeper.params", "seed", "range(0,10,-1)"),
    ]
    assert empty_sweeps(["seed=range(0,3)", "seed=7"], {"lr": "interval(0,1)"}) == []


def test_a_folder_with_a_sweep_record_is_refused(tmp_path: Path) -> None:
    check_sweep_folder(tmp_path)  # empty: fine
    check_sweep_folder(tmp_path / "new")
    (tmp_path / "multirun.yaml").write_text("hydra: {}\n")
    with pytest.raises(ConfigError, match=r"hydra.sweep.dir: found .*, which holds a sweep "
                       r"already \(multirun.yaml\); allowed: a new folder"):  # fmt: skip
        check_sweep_folder(tmp_path)


def mddpg_train(args: list[str], cwd: Path, module: str = "mddpg.train"):
    return subprocess.run(
        [sys.executable, "-m", module, "-m", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


@pytest.mark.parametrize("module", ["mddpg.train", "mddpg.baselines.sb3"])
def test_a_sweep_into_a_sweeps_folder_changes_nothing(tmp_path: Path, module: str) -> None:
    """Hydra's sweeper would rewrite ``multirun.yaml`` before the first job (whose folder is
    then refused); the guard refuses first: every byte stays, no job folder is made."""
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    record = b"# an earlier sweep's record\nhydra: {mode: MULTIRUN}\n"
    (sweep / "multirun.yaml").write_bytes(record)
    result = mddpg_train([f"hydra.sweep.dir={sweep}", "seed=0,1"], tmp_path, module)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        f"error: command line: hydra.sweep.dir: found {sweep}, which holds a sweep already "
        "(multirun.yaml); allowed: a new folder (nothing of that sweep is changed)"
    )
    assert (sweep / "multirun.yaml").read_bytes() == record
    assert sorted(p.name for p in sweep.iterdir()) == ["multirun.yaml"]


def test_a_sweep_of_no_values_is_refused_before_any_folder(tmp_path: Path) -> None:
    result = mddpg_train(["seed=range(0,0)"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: command line: seed: found range(0,0), a sweep of no values (no job would run); "
        "allowed: a sweep of one value or more, e.g. range(0,5) for 0..4 or 0,1,2"
    )
    assert not (tmp_path / "multirun").exists()
