"""A ``-m`` sweep that would overwrite a sweep's record or launch no job: refused up front."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.schema import ConfigError
from mddpg.sweep_guard import check_sweep_folder, empty_sweeps, swept_jobs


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


def test_one_subdir_for_every_job_is_refused_before_any_folder(tmp_path: Path) -> None:
    """``hydra.sweep.subdir=same`` with two jobs: the second job would find the first's run
    (before: "RunInUseError raised while resolving interpolation: ... hydra.sweep.dir ... in
    use by another mddpg process"). One job may have a folder of its own name."""
    result = mddpg_train(["seed=0,1", "hydra.sweep.subdir=same"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: command line: hydra.sweep.subdir: found 'same', the same folder for every job "
        "of the sweep; allowed: a subdir that differs per job, e.g. ${hydra.job.num} (the "
        "default) or ${hydra.job.override_dirname}"
    )
    assert not (tmp_path / "multirun").exists()


def test_swept_jobs_try_each_value_once_with_the_first_of_the_others() -> None:
    jobs = swept_jobs(
        ["seed=0,1,2", "train.episodes=3", "agent.tau=interval(0.001,0.01)"],
        {"variant": "a,b", "agent.gamma": None},
    )
    assert jobs == [  # the sweeper's params first, then the command line, in their order
        ["variant=a", "seed=0", "train.episodes=3"],
        ["variant=b", "seed=0", "train.episodes=3"],
        ["variant=a", "seed=1", "train.episodes=3"],  # (variant=a, seed=0) is tried already
        ["variant=a", "seed=2", "train.episodes=3"],
    ]
    assert swept_jobs(["seed=3", "agent.tau=interval(0,1)"], {}) == []


@pytest.mark.parametrize(
    ("swept", "line"),
    [
        ("seed=0,abc", "error: conf/train.yaml with overrides seed=abc train.episodes=2: seed: "
         "found the text 'abc'; allowed: a whole number"),
        ("task=dual_peg,tripl_peg", "error: task=tripl_peg: no such option; allowed: dual_peg, "
         "dual_peg_authors, dual_peg_robot, quad_peg, single_peg, triple_peg (did you mean "
         "'triple_peg'?)"),
    ],
)  # fmt: skip
def test_a_bad_swept_value_is_refused_before_any_job_runs(
    tmp_path: Path, swept: str, line: str
) -> None:
    """The first job (seed=0) would have trained before the second failed: the guard checks
    every swept value's job as mddpg-train would, before the sweeper writes or launches."""
    result = mddpg_train([swept, "train.episodes=2"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == line
    assert not (tmp_path / "multirun").exists()


def test_mddpg_train_sb3_checks_its_swept_values_with_its_own_schema(tmp_path: Path) -> None:
    result = mddpg_train(["sb3.algo=td3,ppo"], tmp_path, "mddpg.baselines.sb3")
    assert result.returncode == 1, result.stderr[-2000:]
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: conf/train_sb3.yaml with overrides sb3.algo=ppo: sb3.algo: "), (
        line
    )
    assert not (tmp_path / "multirun").exists()


def test_a_sweep_into_a_run_or_of_resumes_is_refused(tmp_path: Path) -> None:
    from mddpg.sweep_guard import check_not_resumed

    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text("episode\n")
    with pytest.raises(ConfigError, match=r"hydra.sweep.dir: found .*run, which holds a run "
                       r"\(metrics.csv\); allowed: a new folder"):  # fmt: skip
        check_sweep_folder(run)
    check_not_resumed(["seed=0,1", "resume=null", "~resume"])
    with pytest.raises(ConfigError, match=r"resume: found a,b with -m; allowed: resume "
                       "without -m, one run at a time"):  # fmt: skip
        check_not_resumed(["resume=a,b"])


def test_a_job_refused_at_run_time_lets_the_sweeps_other_jobs_finish(tmp_path: Path) -> None:
    """A combination the up-front check does not try (it tries each value with the first of
    the other sweeps: b=1.5 with residual, multiplicative with b=0.2) is refused in its job.
    Before, its SystemExit in a joblib worker stopped the pool and killed the job running
    beside it mid-run; now the job fails, the other three run to their end, and the sweep ends
    with one error naming the job."""
    sweep = tmp_path / "sweep"
    result = mddpg_train(
        [
            "controller.b=0.2,1.5",
            "controller.mode=residual,multiplicative",
            "train.episodes=2",
            "train.progress=false",
            "train.tensorboard=false",
            f"hydra.sweep.dir={sweep}",
        ],
        tmp_path,
    )
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: job 3 of the sweep ({sweep / '3'}): ") and last.endswith(
        "the sweep's other jobs ran to their end"
    ), result.stderr[-3000:]
    assert "controller.b=1.5 controller.mode=multiplicative: b: found the number 1.5" in last
    assert "Traceback" not in result.stderr
    for job in ("0", "1", "2"):
        assert (sweep / job / "eval_summary.csv").is_file(), job
    assert not (sweep / "3" / "metrics.csv").exists()
