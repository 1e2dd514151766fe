"""``mddpg-train -m ... hydra/launcher=submitit_local``: the Slurm route without a cluster."""

from __future__ import annotations

from pathlib import Path

import pytest

from .conftest import Sweep, check_runs, job_pid, need, numbers, run_sweep


@pytest.mark.slow
def test_submitit_runs_the_sweep(tmp_path: Path, joblib_sweep: tuple[Sweep, dict]) -> None:
    need("hydra_plugins.hydra_submitit_launcher", "hydra-submitit-launcher")
    sweep = run_sweep(tmp_path, "hydra/launcher=submitit_local", timeout=300)
    runs = check_runs(sweep)
    assert "Submitit 'local' sweep output dir" in sweep.stdout + sweep.stderr
    assert "is validated against ConfigStore schema" not in sweep.stderr  # mddpg.cli filters it
    # each job ran in a process of its submitit job, whose log has the job's lines
    jobs = sorted(p for p in (sweep.folder() / ".submitit").iterdir() if p.name != "%j")
    assert len(jobs) == 2
    logs = []
    for job in jobs:
        assert (job / f"{job.name}_0_result.pkl").is_file()
        out = (job / f"{job.name}_0_log.out").read_text()
        assert "Job completed successfully" in out
        err = (job / f"{job.name}_0_log.err").read_text()
        assert "is validated against ConfigStore schema" not in err
        logs.append(out)
    for seed, run in runs.items():
        mine = [out for out in logs if f"pid={job_pid(run)} trained 3 episodes" in out]
        assert len(mine) == 1, f"{run}: its process logged in {len(mine)} submitit jobs"
        assert f"exploration=feedback seed={seed}\n" in mine[0]
    # the launcher does not change the numbers: the same seeds give the same runs as joblib's
    _, joblib_runs = joblib_sweep
    for seed in runs:
        assert numbers(runs[seed]) == numbers(joblib_runs[seed])
