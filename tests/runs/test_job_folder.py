"""A refused command leaves nothing: mddpg/job_folder.py (the CLI cases: tests/train)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from mddpg import job_folder
from mddpg.job_folder import HYDRA_FILES, discard_refused_job, note_job_folder


@pytest.fixture(autouse=True)
def _no_job():
    job_folder._job = None
    yield
    job_folder._job = None


def hydra_writes(folder: Path, subdir: str = ".hydra", log: str = "train.log") -> None:
    """What Hydra writes for a job before the command's checks, in its order: the folder and
    the empty log, then (after the resolver) the lock and the saved configs."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / log).touch()
    note_job_folder(folder, subdir)
    (folder / ".lock").write_text(f"{os.getpid()}\n")
    (folder / subdir).mkdir(parents=True, exist_ok=True)
    for name in HYDRA_FILES:
        (folder / subdir / name).write_text("x: 1\n")


def test_a_new_folder_goes_entirely(tmp_path: Path) -> None:
    run = tmp_path / "outputs" / "train" / "2026-12-20_06-00-00"
    hydra_writes(run)
    assert discard_refused_job("train") is True
    assert not run.exists() and (tmp_path / "outputs" / "train").is_dir()  # only the job's


def test_the_record_before_hydra_makes_the_folder_also_counts_its_parents(tmp_path: Path) -> None:
    run = tmp_path / "a" / "b"
    note_job_folder(run, ".hydra")  # (when the resolver runs before the folder exists)
    hydra_writes(run)  # a second record keeps the first one's new folders
    assert discard_refused_job("train") is True
    assert not (tmp_path / "a").exists()


def test_parents_found_missing_before_hydra_made_them_go_too(tmp_path: Path) -> None:
    """mddpg-eval's ``<run>/eval/`` (noted by the run-dir resolver, before Hydra makes it with
    the job's folder); an existing parent stays, and so does a new one holding another job."""
    run = tmp_path / "run"
    run.mkdir()
    job_folder.note_missing(run / "eval")
    hydra_writes(run / "eval" / "random_1", log="eval.log")
    assert discard_refused_job("eval") is True
    assert not (run / "eval").exists() and run.is_dir()
    job_folder.note_missing(run / "eval")
    (run / "eval" / "robustness_0").mkdir(parents=True)  # another job's, meanwhile
    hydra_writes(run / "eval" / "random_2", log="eval.log")
    assert discard_refused_job("eval") is True
    assert sorted(p.name for p in (run / "eval").iterdir()) == ["robustness_0"]


@pytest.mark.parametrize(
    "extra",
    [
        "metrics.csv",  # a run that began
        "train.log",  # a log with a line in it
        ".hydra/notes.txt",  # anything else, also in .hydra/
    ],
)
def test_a_folder_holding_anything_else_is_kept_whole(tmp_path: Path, extra: str) -> None:
    run = tmp_path / "run"
    hydra_writes(run)
    (run / extra).write_text("episode,steps\n")
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    assert discard_refused_job("train") is False
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


def test_an_existing_runs_folder_loses_only_the_jobs_resume_subdir(tmp_path: Path) -> None:
    """``resume=<run>`` refused: its ``.hydra/resume_<time>/`` goes; the run's own files,
    ``.hydra/``, log and lock stay as they were."""
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    for name in (*(f".hydra/{n}" for n in HYDRA_FILES), "metrics.csv", "train.log", ".lock"):
        (run / name).write_text("the run's\n")
    old = time.time() - 60
    for p in run.rglob("*"):
        os.utime(p, (old, old))
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    note_job_folder(run, ".hydra/resume_2026-12-20_06-00-00")
    saved = run / ".hydra" / "resume_2026-12-20_06-00-00"
    saved.mkdir()
    for name in HYDRA_FILES:
        (saved / name).write_text("resume\n")
    assert discard_refused_job("train") is True
    assert not saved.exists()
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


def test_an_existing_runs_folder_changed_by_the_job_is_kept(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text("old\n")
    os.utime(run / "metrics.csv", (time.time() - 60,) * 2)
    note_job_folder(run, ".hydra/resume_x")
    (run / ".hydra" / "resume_x").mkdir(parents=True)
    (run / ".hydra" / "resume_x" / "config.yaml").write_text("resume\n")
    (run / "metrics.csv").write_text("old\nnew row\n")  # the job trained, then refused
    assert discard_refused_job("train") is False
    assert (run / ".hydra" / "resume_x" / "config.yaml").is_file()


def test_nothing_recorded_or_another_job_removes_nothing(tmp_path: Path) -> None:
    assert discard_refused_job("train") is False
    run = tmp_path / "run"
    hydra_writes(run)
    assert discard_refused_job("train") is True
    hydra_writes(run)
    job_folder._job = None  # (a job whose folder was never recorded)
    assert discard_refused_job("train") is False and (run / ".hydra").is_dir()


def test_the_record_of_another_folder_removes_nothing(tmp_path: Path) -> None:
    hydra_writes(tmp_path / "recorded")
    assert discard_refused_job("train", str(tmp_path / "other")) is False
    assert (tmp_path / "recorded" / ".hydra" / "config.yaml").is_file()
    hydra_writes(tmp_path / "recorded")
    assert discard_refused_job("train", str(tmp_path / "recorded")) is True
