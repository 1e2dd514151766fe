"""``mddpg-train -m`` through the default launcher: joblib, one job per core."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from .conftest import Sweep, job_pid, run_sweep


@pytest.mark.slow
def test_default_sweep_runs_each_job_in_a_worker(joblib_sweep: tuple[Sweep, dict]) -> None:
    sweep, runs = joblib_sweep  # check_runs: both run folders complete, jobs not in mddpg-train
    assert re.fullmatch(r"\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d-\d{6}", sweep.folder().name)
    assert "Joblib.Parallel(n_jobs=-1," in sweep.stdout + sweep.stderr
    import joblib

    if joblib.cpu_count() >= 2:  # one worker per core: the two jobs ran side by side
        assert job_pid(runs[0]) != job_pid(runs[1])


@pytest.mark.slow
def test_a_config_error_in_a_job_is_one_line(tmp_path: Path) -> None:
    sweep = run_sweep(tmp_path, "agent.gamma=2", timeout=240)
    assert sweep.returncode == 1, sweep.tail()
    assert "Traceback" not in sweep.stderr
    last = sweep.stderr.strip().splitlines()[-1]
    assert last.startswith("error: conf/train.yaml with overrides seed="), last
    assert last.endswith("agent.gamma: found the number 2; allowed: a number < 1.0"), last
