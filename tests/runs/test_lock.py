"""One process per run folder: the lock, and two real trainings into one folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from mddpg.runs.lock import LOCK_FILE, RunInUseError, holds, lock_run, release_runs

HOLD = (
    "import sys, time; from pathlib import Path; from mddpg.runs.lock import lock_run; "
    "lock_run(Path(sys.argv[1]), 'hydra.run.dir'); time.sleep(60)"
)


@contextmanager
def held_elsewhere(folder: Path) -> Iterator[subprocess.Popen]:
    """Another process holding ``folder``'s lock (waited for at most 60 s), killed after."""
    other = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)])
    try:
        deadline = time.monotonic() + 60
        lock = folder / LOCK_FILE
        while not (lock.is_file() and lock.read_text().strip() == str(other.pid)):
            assert other.poll() is None and time.monotonic() < deadline, "no lock taken"
            time.sleep(0.05)
        yield other
    finally:
        other.kill()  # as kill -9: the kernel drops the lock
        other.wait(timeout=30)


def test_a_lock_held_by_another_process_is_refused_until_it_exits(tmp_path: Path) -> None:
    folder = tmp_path / "run"
    with held_elsewhere(folder) as other:
        with pytest.raises(RunInUseError) as refused:
            lock_run(folder, "hydra.run.dir")
        assert refused.value.key == "hydra.run.dir"
        assert refused.value.detail == (
            f"found {folder.resolve()}, in use by another mddpg process (pid {other.pid}) that "
            "writes there; allowed: a folder no running command writes (wait until it ends; "
            "nothing of that run is changed)"
        )
        assert not holds(folder)
    lock_run(folder, "hydra.run.dir")  # its holder was killed: free again
    try:
        assert holds(folder) and (folder / LOCK_FILE).read_text() == f"{os.getpid()}\n"
        lock_run(folder, "resume")  # held by this process already: fine
    finally:
        release_runs()
    assert not holds(folder)


def _train(args: list[str], cwd: Path, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "mddpg.train", "train.progress=false", *args],
        cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw,
    )  # fmt: skip


def refusal(args: list[str], cwd: Path) -> str:
    """The one error line of an ``mddpg-train`` that must be refused (exit code 1)."""
    proc = _train(args, cwd)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err[-2000:]
    return err.strip()


def test_a_run_being_trained_is_neither_resumed_nor_started_again(tmp_path: Path) -> None:
    """While ``mddpg-train`` trains into a folder, ``resume=`` of it and a new run into it
    are refused naming its pid, and every file it wrote stays as it was."""
    run = tmp_path / "live"
    live = _train([f"hydra.run.dir={run}", "train.episodes=100000"], tmp_path)
    try:
        deadline = time.monotonic() + 120
        while (
            not (run / "metrics.csv").is_file()
            or len((run / "metrics.csv").read_text().splitlines()) < 3
        ):
            assert live.poll() is None and time.monotonic() < deadline, "training did not start"
            time.sleep(0.2)
        before = {p: p.read_bytes() for p in (run / ".hydra").iterdir()}
        assert refusal([f"resume={run}"], tmp_path) == (
            f"error: command line: resume: found {run.resolve()}, in use by another mddpg "
            f"process (pid {live.pid}) that writes there; allowed: a folder no running "
            "command writes (wait until it ends; nothing of that run is changed)"
        )
        assert "which holds a run already" in refusal([f"hydra.run.dir={run}", "seed=7"], tmp_path)
        assert {p: p.read_bytes() for p in (run / ".hydra").iterdir()} == before
        assert live.poll() is None
    finally:
        live.send_signal(signal.SIGINT)
        live.communicate(timeout=120)
    assert live.returncode == 1  # "interrupted; ... resume=<run> continues ..."


def test_a_new_run_into_a_folder_another_run_has_just_taken_is_refused(tmp_path: Path) -> None:
    """Two runs started into one folder at once: the second finds no run files yet, but the
    lock the first took before writing anything; no .hydra/ of the second is written."""
    folder = tmp_path / "same"
    with held_elsewhere(folder) as first:
        assert refusal([f"hydra.run.dir={folder}"], tmp_path) == (
            f"error: command line: hydra.run.dir: found {folder.resolve()}, in use by another "
            f"mddpg process (pid {first.pid}) that writes there; allowed: a folder no running "
            "command writes (wait until it ends; nothing of that run is changed)"
        )
        assert not (folder / ".hydra").exists()


def test_a_file_system_without_locks_leaves_the_run_unguarded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Some network mounts refuse flock (ENOLCK): the run goes on, holding nothing."""
    import errno
    import fcntl

    def no_locks(fd: int, op: int) -> None:
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    lock_run(tmp_path / "nfs_run", "hydra.run.dir")
    assert not holds(tmp_path / "nfs_run")
