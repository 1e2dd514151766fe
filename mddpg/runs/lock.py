"""One process at a time per run folder: an exclusive lock on ``<folder>/.lock``.

Two trainings into one folder (two fresh runs started at once, or ``resume=`` of a run that is
still training elsewhere) would each write the folder's metrics, checkpoint and evaluation, the
later one replacing the earlier's without a word. A command takes the lock of the folder it
writes before it writes anything there (``hydra.output_subdir``'s resolver, before Hydra saves
``.hydra/``; a run of parallel seeds also locks every seed's folder) and holds it until its job
ends; a second process is refused, naming the holder's process id. The lock is ``flock(2)``:
the kernel drops it when the holder exits, also on ``kill -9`` or a power cut, so a stale
``.lock`` file never blocks anything.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from mddpg.schema import ConfigError

LOCK_FILE = ".lock"
_HELD: dict[Path, int] = {}  # folder (resolved) -> the open file descriptor holding its lock


class RunInUseError(ConfigError):
    """The folder's lock is held by another process."""


def lock_run(folder: Path, key: str, source: str = "command line") -> None:
    """Take ``folder``'s lock for this process (made if missing; a no-op if held already).

    Raises :class:`RunInUseError` on ``key`` (what the user set to that folder) when another
    process holds it."""
    folder = Path(folder).resolve()
    if folder in _HELD:
        return
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:  # EWOULDBLOCK: another process holds it
        holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise RunInUseError(
            source,
            key,
            f"found {folder}, in use by another mddpg process (pid {holder}) that writes "
            "there; allowed: a folder no running command writes (wait until it ends; nothing "
            "of that run is changed)",
        ) from None
    except OSError:  # ENOLCK, EOPNOTSUPP: a file system without locks (some network mounts)
        os.close(fd)
        return  # nothing can be guarded there; the run goes on as before locks existed
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _HELD[folder] = fd


def holds(folder: Path) -> bool:
    """Whether this process holds ``folder``'s lock."""
    return Path(folder).resolve() in _HELD


def release_runs() -> None:
    """Drop every lock this process holds (the end of a job; also done by the kernel at exit).
    The ``.lock`` files stay: removing one while another process opens it could let two
    processes hold a lock each."""
    for fd in _HELD.values():
        os.close(fd)
    _HELD.clear()
