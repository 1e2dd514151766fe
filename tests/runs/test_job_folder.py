"""A refused command leaves nothing: mddpg/job_folder.py (the CLI cases: tests/train)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from mddpg import job_folder
from mddpg.job_folder import (
    HYDRA_FILES,
    discard_refused_job,
    note_command_line,
    note_job_folder,
    note_missing,
)


@pytest.fixture(autouse=True)
def _no_job():
    job_folder._job = None
    job_folder._missing.clear()
    yield
    job_folder._job = None
    job_folder._missing.clear()


def hydra_writes(folder: Path, subdir: str = ".hydra", log: str = "train.log") -> None:
    """What Hydra 1.3's run_job does for a job before the command's checks, in its order:
    make the folder, open the log, resolve hydra.output_subdir (our resolver records the job
    and takes the lock), save the three configs."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / log).touch()
    note_job_folder(folder, subdir, folder / log)
    (folder / ".lock").write_text(f"{os.getpid()}\n")
    (folder / subdir).mkdir(parents=True, exist_ok=True)
    for name in HYDRA_FILES:
        (folder / subdir / name).write_text("x: 1\n")


def files_of(folder: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_folder_found_missing_goes_with_its_new_parents(tmp_path: Path) -> None:
    (tmp_path / "outputs").mkdir()
    run = tmp_path / "outputs" / "train" / "2026-12-20_06-00-00"
    note_missing(run)  # the hydra.run.dir resolver, before Hydra makes anything
    hydra_writes(run)
    assert discard_refused_job(run) is True
    assert not (tmp_path / "outputs" / "train").exists() and (tmp_path / "outputs").is_dir()


def test_a_folder_given_on_the_command_line_counts_when_it_was_missing(tmp_path: Path) -> None:
    given = tmp_path / "rel" / "x"
    note_command_line(["+unknown=1", f"hydra.run.dir={given}"])
    hydra_writes(given)
    assert discard_refused_job(given) is True and not (tmp_path / "rel").exists()


@pytest.mark.parametrize("content", [[], ["notes.txt"]])
def test_a_folder_that_existed_is_left_as_hydra_made_it(tmp_path: Path, content) -> None:
    """Empty (a user's mkdir, the working directory) or not: not the job's to remove."""
    mine = tmp_path / "mine"
    mine.mkdir(mode=0o750)
    for name in content:
        (mine / name).write_text("mine\n")
    note_command_line([f"hydra.run.dir={mine}"])
    hydra_writes(mine)
    before = files_of(mine)
    assert discard_refused_job(mine) is False
    assert files_of(mine) == before and (mine.stat().st_mode & 0o777) == 0o750


@pytest.mark.parametrize(
    "extra",
    [
        "metrics.csv",  # a run that began
        "train.log",  # a log with a line in it
        ".hydra/notes.txt",  # anything else, also in .hydra/
        "empty_dir/",  # an empty folder
        "link",  # a symbolic link (not followed)
    ],
)
def test_a_new_folder_holding_anything_else_is_kept_whole(tmp_path: Path, extra: str) -> None:
    run = tmp_path / "run"
    note_missing(run)
    hydra_writes(run)
    if extra.endswith("/"):
        (run / extra).mkdir()
    elif extra == "link":
        (run / "link").symlink_to(tmp_path / "nowhere")
    else:
        (run / extra).write_text("episode,steps\n")
    before = files_of(run)
    assert discard_refused_job(run) is False
    assert files_of(run) == before and (run / ".lock").exists()


def test_a_resumed_runs_folder_loses_only_the_jobs_resume_subdir(tmp_path: Path) -> None:
    """``resume=<run>`` refused: its ``.hydra/resume_<time>/`` goes; the run's own files,
    ``.hydra/``, log and lock stay as they were."""
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    (run / "seed_1").mkdir()
    names = (*(f".hydra/{n}" for n in HYDRA_FILES), "metrics.csv", "train.log", ".lock")
    for name in (*names, "seed_1/metrics.csv"):
        (run / name).write_text("the run's\n")
    before = files_of(run)
    subdir = ".hydra/resume_2026-12-20_06-00-00"
    hydra_writes(run, subdir)
    assert discard_refused_job(run) is True
    assert not (run / subdir).exists()
    assert {p: b for p, b in files_of(run).items() if p.name != ".lock"} == {
        p: b for p, b in before.items() if p.name != ".lock"
    }


@pytest.mark.parametrize("changed", ["metrics.csv", "seed_1/metrics.csv", "eval_new.csv"])
def test_a_resumed_run_changed_by_the_job_keeps_the_record(tmp_path: Path, changed) -> None:
    """A refusal after the resumed run wrote something (a rule table's gap mid-training): the
    resume subdir says what changed the run; compared by size and mtime, not clocks."""
    run = tmp_path / "run"
    (run / "seed_1").mkdir(parents=True)
    (run / "metrics.csv").write_text("old\n")
    (run / "seed_1" / "metrics.csv").write_text("old\n")
    hydra_writes(run, ".hydra/resume_x")
    (run / changed).write_text("old\nnew row\n")
    assert discard_refused_job(run) is False
    assert (run / ".hydra" / "resume_x" / "config.yaml").is_file()


def test_an_existing_folders_own_hydra_folder_is_not_touched(tmp_path: Path) -> None:
    folder = tmp_path / "notes"
    (folder / ".hydra").mkdir(parents=True)
    (folder / "notes.txt").write_text("mine\n")
    hydra_writes(folder)  # (Hydra writes over .hydra/*.yaml: Hydra's doing, left as it is)
    assert discard_refused_job(folder) is False
    assert (folder / ".hydra" / "config.yaml").is_file() and (folder / "notes.txt").is_file()


def test_no_record_or_another_jobs_record_removes_nothing(tmp_path: Path) -> None:
    assert discard_refused_job(tmp_path) is False
    run = tmp_path / "run"
    note_missing(run)
    hydra_writes(run)
    assert discard_refused_job(tmp_path / "other") is False
    assert (run / ".hydra" / "config.yaml").is_file()


def test_an_error_while_cleaning_is_not_raised(tmp_path: Path, monkeypatch) -> None:
    run = tmp_path / "run"
    note_missing(run)
    hydra_writes(run)

    def broken(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(job_folder.os, "scandir", broken)
    assert discard_refused_job(run) is False
