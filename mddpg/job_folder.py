"""What a refused command leaves behind: nothing.

Hydra makes a job's output folder (with its parents) and an empty ``<job>.log``, and saves
``.hydra/`` (config, hydra and overrides YAML), before the command's own checks run. A command
refused there (``mddpg-train +unknown=x``, ``controller.b=x``, ...) used to leave that folder,
holding nothing of a run, in ``outputs/``: one per mistake. So:

* :func:`note_missing` (the ``hydra.run.dir`` resolvers, before Hydra makes anything) records
  which parents of the job's folder do not exist yet;
* :func:`note_job_folder` (the ``hydra.output_subdir`` resolver, before Hydra saves
  ``.hydra/``) records whether the folder itself is new (holding only empty logs) and when the
  job began;
* :func:`discard_refused_job` (when the command refuses) removes what Hydra wrote for the job
  and the folders it made, and only if the folder holds nothing else: a file that is not
  Hydra's, a log with a line in it, or a file of an existing run changed since the job began
  keeps the folder as it is.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

__all__ = ["discard_refused_job", "note_job_folder", "note_missing"]

HYDRA_FILES = ("config.yaml", "hydra.yaml", "overrides.yaml")  # what Hydra saves per job


@dataclass(frozen=True)
class _Job:
    folder: Path  # the job's output folder (absolute)
    subdir: str  # hydra.output_subdir, relative to the folder
    made: tuple[Path, ...]  # the folders new when recorded, deepest first
    began: float  # time.time() when the folder was recorded


_job: _Job | None = None  # this process's current job (a launcher's worker runs one at a time)
_missing: set[Path] = set()  # folders found missing before Hydra made the job's folder


def note_missing(folder: Path) -> None:
    """Record which of ``folder`` and its parents do not exist yet (called by the
    ``hydra.run.dir`` resolvers, before Hydra makes the job's folder with its parents): those
    that turn out to hold the job's folder count as made by the job."""
    p = Path(os.path.abspath(folder))
    while not p.exists() and p != p.parent:
        _missing.add(p)
        p = p.parent


def note_job_folder(folder: Path, subdir: str) -> None:
    """Record the job writing ``folder`` (its ``hydra.output_subdir`` ``subdir``) before
    anything is made there; a second record of the folder (the resolver may run again) keeps
    the first one's new folders and time."""
    global _job
    folder = Path(os.path.abspath(folder))
    if _job is not None and _job.folder == folder:  # resolved again: what was new stays new
        _job = replace(_job, subdir=subdir)
        return
    made: list[Path] = []
    if not folder.exists() or (folder.is_dir() and all(map(_empty_log, folder.iterdir()))):
        made.append(folder)  # Hydra makes it, and its empty log, just before
    p = folder.parent
    while (p in _missing or not p.exists()) and p != p.parent:  # parents made for the job
        made.append(p)
        p = p.parent
    _missing.clear()
    _job = _Job(folder, subdir, tuple(made), time.time())


def _empty_log(path: Path) -> bool:
    return path.suffix == ".log" and path.is_file() and path.stat().st_size == 0


def _only_hydra_files(job: _Job, log: Path) -> bool:
    """Whether ``job.folder`` holds nothing but what Hydra and the run lock wrote for it."""
    saved = job.folder / job.subdir
    for path in job.folder.rglob("*"):
        if path.is_dir():
            continue
        if path.parent == saved and path.name in HYDRA_FILES:
            continue
        if path == log and (log.stat().st_size == 0 or not job.made):
            continue  # an existing folder's log is kept below, whatever it holds
        if path == job.folder / ".lock":
            continue
        if not job.made and path.stat().st_mtime < job.began:
            continue  # an existing folder's own files, untouched by this job
        return False
    return True


def discard_refused_job(job_name: str | None = None, output_dir: str | None = None) -> bool:
    """Remove what Hydra wrote for this process's job (``<subdir>/{config,hydra,overrides}.yaml``)
    and, for a folder the job made, its empty ``<job_name>.log``, the ``.lock`` and the folders
    themselves. Call it while the job still holds the folder's lock: a process that opens the
    ``.lock`` meanwhile is refused, and a ``.lock`` it makes keeps the folder. Nothing is
    removed when the folder holds anything else (see the module docstring). Returns whether
    anything was removed. ``output_dir``: the job's folder (Hydra's ``runtime.output_dir``),
    which must be the recorded one."""
    global _job
    job, _job = _job, None
    if job is None or not job.folder.is_dir():
        return False
    if output_dir is not None and Path(os.path.abspath(output_dir)) != job.folder:
        return False  # the record of another job (this one's folder was never recorded)
    log = job.folder / f"{job_name}.log" if job_name else job.folder / ".none"
    if not _only_hydra_files(job, log):
        return False
    saved = job.folder / job.subdir
    for name in HYDRA_FILES:
        (saved / name).unlink(missing_ok=True)
    rel = Path(job.subdir)
    for part in (rel, *rel.parents[:-1]):  # .hydra/resume_<time>, then .hydra; not the folder
        try:
            (job.folder / part).rmdir()
        except OSError:
            break  # not empty: an existing run's own .hydra/
    if job.made:  # a folder this job made: the rest is Hydra's and the lock's
        log.unlink(missing_ok=True)
        (job.folder / ".lock").unlink(missing_ok=True)
        for folder in job.made:
            try:
                folder.rmdir()
            except OSError:
                break
    return True
