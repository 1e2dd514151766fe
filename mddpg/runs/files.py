"""A run's files: ``metrics.csv`` (one row per episode), ``checkpoint.pt``, and the resume rules.

Every rewrite is atomic (a temporary file, then ``os.replace``), so a kill at any moment leaves
either the old or the new file, never a truncated one. On resume the rows of every episode
before the checkpoint must all be there, once each and in order; rows after it (episodes that
will be trained again) are moved to ``metrics_dropped_<time>.csv``, never deleted.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.schema import ConfigError, exception_line

log = logging.getLogger("mddpg.train")

CHECKPOINT = "checkpoint.pt"
METRICS = "metrics.csv"
CHECKPOINT_FORMAT = 2

# keys of the composed config that a resumed run may change (when given on its command line)
RESUMABLE = (
    "train.episodes",
    "train.progress",
    "train.tensorboard",
    "train.checkpoint_every",
    "train.figures",
    "eval",
    "resume",
    "robot",  # the robot's address and link settings may change between sessions
)


def draws_figures(train: Mapping[str, Any], index: int = 0, folder: Path | None = None) -> bool:
    """Whether a run folder gets its PNGs under ``train.figures``: ``all`` every one, ``first``
    the first seed's of a parallel run (``index`` 0; a single run is its own first), ``none``
    none (the CSVs are always written). A ``folder`` that already holds ``curves.png`` (drawn
    by an earlier run or resume with other settings) always gets them again, so no PNG in a
    run folder is older than its CSVs."""
    figures = train.get("figures", "all")
    if figures == "all" or (figures == "first" and index == 0):
        return True
    return folder is not None and (Path(folder) / "curves.png").is_file()


class ResumeError(ConfigError):
    """A run cannot be resumed as asked (names the run folder and what is wrong)."""


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a kill leaves the old or the new file whole."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _csv_text(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def _fmt(v: Any) -> Any:
    if isinstance(v, bool | np.bool_):
        return int(v)
    if isinstance(v, float | np.floating):
        return f"{float(v):.7g}"
    return v


# ---------------------------------------------------------------------- metrics
_SAID: set[str] = set()


def _say_once(message: str) -> None:
    """Log ``message`` once per process (a run of many seeds opens one writer per seed)."""
    if message not in _SAID:
        _SAID.add(message)
        log.info(message)


class MetricsWriter:
    """Appends one row per episode to ``metrics.csv`` (flushed per row) and, optionally, to
    TensorBoard (``tensorboard_dir``; skipped with a log line when tensorboard is missing).

    ``keep_episodes`` is None for a new run (the file must not exist) or the checkpoint's
    episode counter for a resumed run (see :func:`prepare_resumed_metrics`).
    """

    def __init__(
        self,
        path: Path,
        columns: Sequence[str],
        tensorboard_dir: Path | None = None,
        keep_episodes: int | None = None,
    ) -> None:
        self.path = path
        self.columns = tuple(columns)
        if keep_episodes is None:
            if path.exists():
                raise ResumeError(
                    str(path), "", "exists; refusing to overwrite a run (use resume=<run folder>)"
                )
            atomic_write_text(path, _csv_text(self.columns, []))
        else:
            prepare_resumed_metrics(path, self.columns, keep_episodes)
        self.fh = path.open("a", newline="")
        self.writer = csv.DictWriter(self.fh, fieldnames=list(self.columns))
        self.tb = None
        if tensorboard_dir is not None:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:
                _say_once("tensorboard is not installed: no TensorBoard logs (metrics.csv only)")
            else:
                self.tb = SummaryWriter(str(tensorboard_dir))

    def write(self, row: Mapping[str, Any]) -> None:
        """One episode's row (missing columns are NaN)."""
        self.writer.writerow({k: _fmt(row.get(k, math.nan)) for k in self.columns})
        self.fh.flush()
        if self.tb is not None:
            ep = int(row["episode"])
            for k in self.columns[1:]:
                v = row.get(k)
                numeric = isinstance(v, int | float | bool | np.floating) and k != "wall_time"
                if numeric and not math.isnan(float(v)):
                    self.tb.add_scalar(f"train/{k}", float(v), ep)

    def close(self) -> None:
        self.fh.close()
        if self.tb is not None:
            self.tb.close()


def check_resumed_metrics(
    path: Path, columns: Sequence[str], keep_episodes: int
) -> list[dict[str, str]] | None:
    """The rows of ``path`` (None: no file, which only a checkpoint at episode 0 allows), after
    checking, without writing anything, that resuming loses none of them: episodes ``0 ..
    keep_episodes - 1`` once each and in order, and no column this version does not write
    (an added or renamed column would be dropped). Else :class:`ResumeError`. A byte-order
    mark (a file saved by a spreadsheet) is read as none."""
    if not path.is_file():
        if keep_episodes == 0:
            return None
        raise ResumeError(
            str(path), "", f"missing, but the checkpoint is at episode {keep_episodes}"
        )
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            rows = list(reader)
            header = list(reader.fieldnames or [])
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ResumeError(str(path), "", f"not a readable CSV file ({exc})") from None
    extra = [c for c in header if c not in columns]
    if extra:
        raise ResumeError(
            str(path),
            "header",
            f"found the column(s) {', '.join(extra)}, which this version does not write: "
            f"resuming would drop them; allowed: the columns {', '.join(columns)} (restore "
            "the file, or start a new run)",
        )
    try:
        episodes = [int(r["episode"]) for r in rows]
    except (KeyError, TypeError, ValueError):
        raise ResumeError(str(path), "episode", "a row has no valid episode number") from None
    kept_eps = [e for e in episodes if e < keep_episodes]
    if kept_eps != list(range(keep_episodes)):
        missing = sorted(set(range(keep_episodes)) - set(kept_eps))
        what = (
            f"episodes {_ranges(missing)} are missing"
            if missing
            else "episodes are repeated or out of order"
        )
        raise ResumeError(
            str(path),
            "",
            f"{what}, but the checkpoint is at episode {keep_episodes}; resuming would lose "
            "them: restore the file, or start a new run",
        )
    return rows


def prepare_resumed_metrics(path: Path, columns: Sequence[str], keep_episodes: int) -> None:
    """:func:`check_resumed_metrics`, then move the rows after episode ``keep_episodes - 1``
    to ``metrics_dropped_<time>.csv`` and rewrite ``path`` atomically (with the header of
    ``columns``)."""
    rows = check_resumed_metrics(path, columns, keep_episodes)
    if rows is None:
        atomic_write_text(path, _csv_text(columns, []))
        return
    episodes = [int(r["episode"]) for r in rows]
    kept = [r for r, e in zip(rows, episodes, strict=True) if e < keep_episodes]
    dropped = [r for r, e in zip(rows, episodes, strict=True) if e >= keep_episodes]
    if dropped:
        stamp = time.strftime("%Y-%m-%d_%H-%M-%S")
        aside = path.with_name(f"metrics_dropped_{stamp}.csv")
        atomic_write_text(aside, _csv_text(list(rows[0].keys()), dropped))
        print(
            f"{path}: {len(dropped)} episode row(s) after the checkpoint (episode "
            f"{keep_episodes}) will be trained again; they are kept in {aside.name}"
        )
    atomic_write_text(path, _csv_text(columns, kept))


def _ranges(values: Sequence[int]) -> str:
    """``[0, 1, 2, 5]`` -> ``"0-2, 5"``."""
    out, start, prev = [], None, None
    for v in [*values, None]:
        if v is not None and prev is not None and v == prev + 1:
            prev = v
            continue
        if start is not None:
            out.append(f"{start}-{prev}" if prev != start else f"{start}")
        start = prev = v
    return ", ".join(out)


# ---------------------------------------------------------------------- checkpoints
def save_checkpoint(path: Path, state: Mapping[str, Any]) -> None:
    """Write a checkpoint dict atomically (``torch.save`` to a temporary file, then replace)."""
    import torch

    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": CHECKPOINT_FORMAT, **state}, tmp)
    os.replace(tmp, path)


def run_folder(value: Any, source: str, key: str) -> Path:
    """``value`` as a run folder holding a checkpoint, or one :class:`ResumeError` naming
    ``source`` and ``key`` (checked before Hydra creates any folder)."""
    if not value:
        raise ResumeError(source, key, "missing; give the run folder, e.g. outputs/train/<time>")
    folder = Path(str(value))
    if folder.is_file():
        hint = f"its folder, {key or source}={folder.parent}" if folder.parent.is_dir() else ""
        raise ResumeError(
            source,
            key,
            f"found '{value}', a file; allowed: a run folder written by mddpg-train"
            + (f" ({hint})" if (folder.parent / CHECKPOINT).is_file() else ""),
        )
    if not (folder / CHECKPOINT).is_file() and (folder / "parallel.yaml").is_file():
        import yaml

        try:
            names = [
                str(n) for n in yaml.safe_load((folder / "parallel.yaml").read_text())["folders"]
            ]
        except (yaml.YAMLError, OSError, KeyError, TypeError):
            names = sorted(p.name for p in folder.glob("seed_*"))
        raise ResumeError(
            source,
            key,
            f"found '{value}', a parallel run (one run folder per seed); allowed: one of its "
            f"seed folders, e.g. {folder / (names[0] if names else 'seed_0')}",
        )
    if not (folder / CHECKPOINT).is_file():
        raise ResumeError(
            source,
            key,
            f"found '{value}': no {CHECKPOINT} there"
            + ("" if folder.is_dir() else " (no such folder)")
            + "; allowed: a run folder written by mddpg-train",
        )
    return folder


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint written by :func:`save_checkpoint`."""
    import torch

    if not path.is_file():
        folder = path.parent
        raise ResumeError(
            str(folder),
            "",
            f"no {path.name} in this folder"
            + ("" if folder.is_dir() else " (the folder does not exist)")
            + "; give a run folder written by mddpg-train",
        )
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # a damaged file: torch, pickle and zipfile raise many kinds
        raise ResumeError(
            str(path),
            "",
            f"cannot be read ({exception_line(exc)}); allowed: a {path.name} as mddpg-train "
            "writes it (a damaged or cut copy cannot be resumed or evaluated: copy the run "
            "folder again, or start a new run)",
        ) from None
    if not (isinstance(state, dict) and "episode" in state):
        raise ResumeError(
            str(path), "", f"not a checkpoint of mddpg-train (found {type(state).__name__})"
        )
    return state


def checkpoint_state(
    parts: Any, episode: int, cfg: Mapping[str, Any], wall_time: float
) -> dict[str, Any]:
    """Everything needed to continue a run after ``episode`` episodes."""
    return {
        "episode": episode,
        "wall_time": wall_time,
        "config": dict(cfg),
        "agent": parts.agent.state_dict(),
        "replay": parts.replay.state_dict(),
        "explorer": parts.explorer.state_dict(),
        "sample_rng": parts.sample_rng.bit_generator.state,
    }


def restore(parts: Any, state: Mapping[str, Any]) -> int:
    """Load a checkpoint's state into freshly built parts; return its episode counter."""
    parts.agent.load_state_dict(state["agent"])
    parts.replay.load_state_dict(state["replay"])
    parts.explorer.load_state_dict(state["explorer"])
    parts.sample_rng.bit_generator.state = state["sample_rng"]
    return int(state["episode"])


def resumed_config(
    saved: Mapping[str, Any], current: Mapping[str, Any], given: Sequence[str]
) -> dict[str, Any]:
    """The saved run's config; the :data:`RESUMABLE` keys given on this command line (``given``,
    e.g. ``["resume", "train.episodes"]``) are taken from ``current``.

    Any other given key is an error naming it: a resumed run is the same run, so it keeps the
    settings it was trained with (the original overrides need not be repeated). The group
    choice ``env`` may be given when it is the run's own (``env=robot``: what brings the
    ``robot.*`` keys into the composed config, to change the robot's address).
    """

    def resumable(key: str) -> bool:
        return any(key == r or key.startswith(r + ".") for r in RESUMABLE)

    if "env" in given:  # the group choice that brings robot.* into the composed config
        kind, was = current.get("env", {}).get("kind"), saved.get("env", {}).get("kind", "sim")
        if kind != was:
            raise ResumeError(
                "resume",
                "env",
                f"found env.kind '{kind}' for a run trained with '{was}'; allowed: the run's "
                f"own env (env={'sim' if was == 'sim' else 'robot'}), or no env= at all",
            )
        given = [k for k in given if k != "env"]
    fixed = [k for k in given if not resumable(k)]
    if fixed:
        raise ResumeError(
            "resume",
            fixed[0],
            f"cannot change when a run is resumed (it keeps the settings it was trained "
            f"with); a resumed run may change only {', '.join(RESUMABLE)}",
        )
    merged = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in saved.items()}
    for key in given:
        top, _, rest = key.partition(".")
        if top == "resume":
            continue
        if not rest:
            merged[top] = current[top]
            continue
        node, src = merged[top], current[top]
        parts = rest.split(".")
        for p in parts[:-1]:
            node[p] = dict(node[p])
            node, src = node[p], src[p]
        node[parts[-1]] = src[parts[-1]]
    merged["resume"] = current.get("resume")
    return merged
