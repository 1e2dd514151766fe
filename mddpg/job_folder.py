"""What a refused command leaves behind: nothing.

Hydra makes a job's output folder (with its parents) and its log file, and saves ``.hydra/``
(config, hydra and overrides YAML), before the command's own checks run. A command refused
there (``mddpg-train +unknown=x``, ``controller.b=x``, ...) used to leave that folder, holding
nothing of a run, in ``outputs/``: one per mistake. So:

* :func:`note_missing` records the folders that do not exist yet, before Hydra makes them: the
  default output folders (the ``hydra.run.dir`` resolvers, ``${mddpg_new_dir:...}``) and a
  ``hydra.run.dir=`` given on the command line (:func:`note_command_line`);
* :func:`note_job_folder` (the ``hydra.output_subdir`` resolver, before Hydra saves
  ``.hydra/``) records the job: its folder, whether it was missing, its log file, and for a
  resumed run the size and modification time of its files;
* :func:`discard_refused_job` (when the command refuses) removes what Hydra wrote for the job.

Only two cases are cleaned, and only when nothing else is there:

* a folder the job made (found missing before Hydra made it), holding no more than Hydra's
  ``.hydra/`` files, the job's empty log and the run lock: the folder goes, and so do the
  parents made with it;
* an existing run given ``resume=``: its ``.hydra/resume_<time>/`` (the job's own, holding
  Hydra's files only) goes, if no file of the run changed since the job was recorded.

Any other folder (an existing one given as ``hydra.run.dir``, a sweep's job folder) is left as
Hydra made it. A failure while cleaning is ignored: the refusal's message is what counts.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from mddpg.runs.lock import LOCK_FILE

__all__ = [
    "HYDRA_FILES",
    "discard_refused_job",
    "note_command_line",
    "note_job_folder",
    "note_missing",
]

HYDRA_FILES = ("config.yaml", "hydra.yaml", "overrides.yaml")  # what Hydra saves per job
RUN_DIR_KEYS = ("hydra.run.dir",)  # command-line keys naming a job's folder

Snapshot = dict[str, tuple[int, int]]  # relative path -> (size, mtime_ns)


@dataclass(frozen=True)
class _Job:
    folder: Path  # the job's output folder (absolute)
    subdir: str  # hydra.output_subdir, relative to the folder
    made: tuple[Path, ...]  # the folders this job made, the job's own first, then its parents
    log: Path | None  # the job's log file
    files: Snapshot  # a resumed run's files (two levels deep) when the job was recorded


_job: _Job | None = None  # this process's current job (a launcher's worker runs one at a time)
_missing: set[Path] = set()  # folders found missing before Hydra made them


def _absolute(path: str | Path) -> Path:
    return Path(os.path.abspath(os.path.expanduser(str(path))))


def note_missing(folder: str | Path) -> None:
    """Record which of ``folder`` and its parents do not exist yet."""
    p = _absolute(folder)
    while not os.path.lexists(p) and p != p.parent:
        _missing.add(p)
        p = p.parent


def note_command_line(args: list[str]) -> None:
    """:func:`note_missing` for a job folder given on the command line (``hydra.run.dir=X``)."""
    for arg in args:
        key, sep, value = arg.partition("=")
        if sep and key.lstrip("+") in RUN_DIR_KEYS and value.strip("'\""):
            note_missing(value.strip("'\""))


def _snapshot(folder: Path, depth: int = 2) -> Snapshot:
    """(size, mtime_ns) of the regular files in ``folder`` and its subfolders to ``depth``
    levels (a run's files, a parallel run's seed folders), symbolic links not followed."""
    out: Snapshot = {}
    stack = [(folder, 0)]
    while stack:
        d, level = stack.pop()
        with os.scandir(d) as entries:
            for e in entries:
                if e.is_dir(follow_symlinks=False):
                    if level + 1 < depth:
                        stack.append((Path(e.path), level + 1))
                elif e.is_file(follow_symlinks=False):
                    st = e.stat(follow_symlinks=False)
                    out[os.path.relpath(e.path, folder)] = (st.st_size, st.st_mtime_ns)
    return out


def note_job_folder(folder: str | Path, subdir: str, log: str | Path | None = None) -> None:
    """Record the job writing ``folder`` (its ``hydra.output_subdir`` ``subdir``; ``log``, its
    log file if known) before Hydra saves its configs there. A second record of the folder (the
    resolver may run again) keeps the first one's findings."""
    global _job
    folder = _absolute(folder)
    if _job is not None and _job.folder == folder:  # resolved again: what was new stays new
        _job = replace(_job, subdir=subdir)
        return
    made: list[Path] = []
    p = folder
    while p in _missing:  # the job's folder, then the parents made with it
        made.append(p)
        p = p.parent
    _missing.clear()
    files: Snapshot = {}
    if not made and subdir != ".hydra" and folder.is_dir():  # a resumed run (small)
        try:
            files = _snapshot(folder)
        except OSError:
            files = {"?": (-1, -1)}  # unreadable: never matches, so nothing is removed
    _job = _Job(folder, subdir, tuple(made), None if log is None else _absolute(log), files)


def _entries(folder: Path) -> list[os.DirEntry[str]]:
    with os.scandir(folder) as it:
        return list(it)


def _holds_only(folder: Path, names: set[str]) -> bool:
    """Whether ``folder`` holds regular files named in ``names`` and nothing else."""
    return all(e.is_file(follow_symlinks=False) and e.name in names for e in _entries(folder))


def _made_folder_is_hydras_only(job: _Job) -> bool:
    saved = job.folder / job.subdir
    for e in _entries(job.folder):
        path = Path(e.path)
        if e.is_dir(follow_symlinks=False) and saved.is_relative_to(path):
            continue  # checked below
        if not e.is_file(follow_symlinks=False):
            return False
        if path == job.log and e.stat(follow_symlinks=False).st_size == 0:
            continue
        if e.name != LOCK_FILE:
            return False
    return not saved.is_dir() or _holds_only(saved, set(HYDRA_FILES))


def _remove_saved(job: _Job) -> None:
    """``<subdir>/{config,hydra,overrides}.yaml``, then ``<subdir>`` and its parents inside the
    folder while they are empty."""
    saved = job.folder / job.subdir
    for name in HYDRA_FILES:
        (saved / name).unlink(missing_ok=True)
    rel = Path(job.subdir)
    for part in (rel, *rel.parents[:-1]):  # .hydra/resume_<time>, then .hydra; not the folder
        try:
            (job.folder / part).rmdir()
        except OSError:
            break  # not empty: an existing run's own .hydra/


def _discard_made(job: _Job) -> bool:
    """A folder the job made: all of it, with the parents made with it, if it is Hydra's only."""
    if not _made_folder_is_hydras_only(job):
        return False
    _remove_saved(job)
    if job.log is not None:
        job.log.unlink(missing_ok=True)
    (job.folder / LOCK_FILE).unlink(missing_ok=True)  # (held by this process still)
    for folder in job.made:
        try:
            folder.rmdir()
        except OSError:
            break  # not empty: something else is there now
    return True


def _discard_resume_subdir(job: _Job) -> bool:
    """An existing run's folder: the job's own ``.hydra/resume_<time>/``, if it holds Hydra's
    files only and no file of the run changed since the job was recorded."""
    saved = job.folder / job.subdir
    if job.subdir == ".hydra" or not saved.is_dir() or not _holds_only(saved, set(HYDRA_FILES)):
        return False  # an existing folder's own .hydra/ (Hydra wrote over it): left as it is
    skip = {os.path.join(job.subdir, name) for name in HYDRA_FILES} | {LOCK_FILE}
    if job.log is not None:  # (Hydra's handler may append to the run's own log)
        skip.add(os.path.relpath(job.log, job.folder))

    def kept(files: Snapshot) -> Snapshot:
        return {k: v for k, v in files.items() if k not in skip}

    if kept(_snapshot(job.folder)) != kept(job.files):
        return False  # the run changed (or grew) since: the record of what changed it stays
    _remove_saved(job)
    return True


def discard_refused_job(output_dir: str | Path | None = None) -> bool:
    """Remove what Hydra wrote for this process's job (see the module docstring); call it
    while the job still holds its folder's lock (a process that opens the ``.lock`` meanwhile
    is refused). ``output_dir``: the job's folder (Hydra's ``runtime.output_dir``), which must
    be the recorded one. Returns whether anything was removed; never raises ``OSError``."""
    global _job
    job, _job = _job, None
    if job is None or (output_dir is not None and _absolute(output_dir) != job.folder):
        return False  # no record, or another job's (this one's folder was never recorded)
    try:
        if not job.folder.is_dir():
            return False
        return _discard_made(job) if job.made else _discard_resume_subdir(job)
    except OSError:  # a file that went away meanwhile, one that cannot be read, ...
        return False
