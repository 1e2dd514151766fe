"""Which folders are training runs, and what each holds.

A run folder is any folder (given, or anywhere below a given folder: sweeps ``multirun/train/
<time>/<n>/``, parallel-seed runs ``<run>/seed_<k>/``) that holds ``metrics.csv``. It is
*complete* when it also holds its composed config ``.hydra/config.yaml`` and at least one
evaluation (``eval_episodes.csv`` from the config's ``eval.start``, ``eval_<start>_episodes.csv``
for further starts). Anything else is *skipped* with the reason, and the report lists it: a run
interrupted before its final evaluation, a run without a config, an unreadable file.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.analysis.curves import RunNotFoundError, find_runs, load_metrics
from mddpg.schema import ConfigError

CONFIG_FILE = Path(".hydra") / "config.yaml"
EVAL_FILE = "eval_episodes.csv"
EVAL_PATTERN = re.compile(r"^eval_(?P<start>.+)_episodes\.csv$")
EVAL_NUMERIC = ("success", "steps", "return", "peak_force", "peak_moment", "final_depth")
"""The numeric columns of an ``eval_*episodes.csv`` (one row per policy and test episode)."""


@dataclass
class Evaluation:
    """One start's test episodes of a run: policy -> column -> (tests,) values."""

    start: str
    file: Path
    policies: dict[str, dict[str, np.ndarray]]

    def tests(self, policy: str) -> int:
        """Number of test episodes of ``policy`` (0 when it is absent)."""
        cols = self.policies.get(policy)
        return len(next(iter(cols.values()))) if cols else 0


@dataclass
class Run:
    """A complete run folder: its composed config, training metrics and evaluations."""

    path: Path
    config: dict[str, Any] = field(repr=False)
    metrics: dict[str, np.ndarray] = field(repr=False)
    evaluations: dict[str, Evaluation] = field(repr=False)

    @property
    def seed(self) -> int | None:
        """The ``seed`` of the composed config."""
        seed = self.config.get("seed")
        return seed if isinstance(seed, int) and not isinstance(seed, bool) else None

    @property
    def episodes(self) -> int:
        """Training episodes in ``metrics.csv``."""
        return len(self.metrics["episode"])

    @property
    def wall_time(self) -> float:
        """Training wall time (s): the last ``wall_time`` of ``metrics.csv`` (NaN without one)."""
        wall = self.metrics.get("wall_time")
        if wall is None or not np.isfinite(wall).any():
            return math.nan
        return float(wall[np.isfinite(wall)][-1])

    @property
    def eval_start(self) -> str | None:
        """The config's ``eval.start`` (the start of ``eval_episodes.csv``)."""
        ev = self.config.get("eval")
        return str(ev.get("start")) if isinstance(ev, dict) and ev.get("start") else None

    @property
    def eval_seed(self) -> int | None:
        """The config's ``eval.seed`` (the first test episode's reset seed)."""
        ev = self.config.get("eval")
        seed = ev.get("seed") if isinstance(ev, dict) else None
        return seed if isinstance(seed, int) and not isinstance(seed, bool) else None


@dataclass
class Skipped:
    """A run folder left out of the report, and why."""

    path: Path
    reason: str
    episodes: int | None = None


def discover(
    paths: Sequence[Path], source: str = "<runs>", key: str = "runs"
) -> tuple[list[Run], list[Skipped]]:
    """The complete runs and the skipped run folders at or below ``paths``, in sweep order.

    A path with no ``metrics.csv`` at or below it is a :class:`ConfigError` naming it as
    ``<key>[i]`` of ``source`` (the config that gave the paths); a folder found twice (given
    directly and inside a sweep) counts once.
    """
    runs: list[Run] = []
    skipped: list[Skipped] = []
    seen: set[Path] = set()
    for folder in find_runs(list(paths), source=source, key=key):
        real = folder.resolve()
        if real in seen:
            continue
        seen.add(real)
        item = load_run(folder)
        (runs if isinstance(item, Run) else skipped).append(item)
    return runs, skipped


def load_run(folder: Path) -> Run | Skipped:
    """A :class:`Run`, or a :class:`Skipped` with the reason it cannot be used."""
    try:
        metrics = load_metrics(folder / "metrics.csv")
    except RunNotFoundError as exc:
        return Skipped(folder, f"metrics.csv: {exc.detail}")
    episodes = len(metrics["episode"])
    config_file = folder / CONFIG_FILE
    if not config_file.is_file():
        return Skipped(folder, f"no {CONFIG_FILE.as_posix()}: its variant cannot be told", episodes)
    config = _resumed_config(folder) or _read_config(config_file)
    if isinstance(config, str):
        return Skipped(folder, config, episodes)
    evaluations = {}
    for file in sorted(folder.glob("eval_*episodes.csv")):
        start = _start_of(file, config)
        if start is None:
            continue
        loaded = load_evaluation(file, start)
        if isinstance(loaded, str):
            return Skipped(folder, loaded, episodes)
        if start not in evaluations or file.name != EVAL_FILE:
            evaluations[start] = loaded  # eval_<start>_* wins over eval_episodes.csv
    if not evaluations:
        return Skipped(
            folder,
            f"no evaluation files ({EVAL_FILE}): interrupted before the final evaluation? "
            f"({episodes} training episodes in metrics.csv)",
            episodes,
        )
    return Run(folder, config, metrics, evaluations)


def _resumed_config(folder: Path) -> dict[str, Any] | str | None:
    """A resumed run's config: its checkpoint's (``.hydra/config.yaml`` is the first
    command's, so a resume with more ``train.episodes`` would be grouped, and its windows
    read, as the run it continued). None for a run never resumed (``.hydra/resume_*``, its
    own or its parallel run's, absent); the reason when the checkpoint cannot be read."""
    parent = folder.parent
    marks = [folder / ".hydra"]
    if (parent / "parallel.yaml").is_file():  # a seed of a parallel run: resumed as a whole
        marks.append(parent / ".hydra")
    if not any(next(m.glob("resume_*"), None) for m in marks if m.is_dir()):
        return None
    from mddpg.runs.files import load_checkpoint

    try:
        config = load_checkpoint(folder / "checkpoint.pt").get("config")
    except ConfigError as exc:
        return f"resumed, and its checkpoint (the config it was resumed with) cannot be read: {exc}"
    return config if isinstance(config, dict) else None


def _read_config(file: Path) -> dict[str, Any] | str:
    """The composed config, or the reason it cannot be read."""
    from mddpg.schema import read_yaml

    try:
        config = read_yaml(file)
    except ConfigError as exc:
        return str(exc)
    if not isinstance(config, dict):
        return f"{file}: not a mapping"
    return _resolved(config)


def _resolved(config: dict[str, Any]) -> dict[str, Any]:
    """``config`` with its interpolations resolved (Hydra saves ``.hydra/config.yaml`` as
    composed: ``mddpg-train-sb3``'s ``sb3.gamma: ${agent.gamma}``); as saved where one does
    not resolve here (a resolver of another program, a missing key)."""
    if "${" not in repr(config):
        return config
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        out = OmegaConf.to_container(OmegaConf.create(config), resolve=True)
    except (OmegaConfBaseException, ValueError, TypeError):
        return config
    return out if isinstance(out, dict) else config


def _start_of(file: Path, config: dict[str, Any]) -> str | None:
    """The start an evaluation file belongs to: ``eval_<start>_episodes.csv`` -> ``<start>``;
    ``eval_episodes.csv`` -> the config's ``eval.start``."""
    if file.name == EVAL_FILE:
        ev = config.get("eval")
        return str(ev.get("start", "random")) if isinstance(ev, dict) else "random"
    match = EVAL_PATTERN.match(file.name)
    return match["start"] if match else None


def load_evaluation(file: Path, start: str) -> Evaluation | str:
    """An ``eval_*episodes.csv`` as an :class:`Evaluation`, or the reason it cannot be read."""
    try:
        with file.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            rows = list(reader)
            columns = list(reader.fieldnames or [])
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        return f"{file.name}: cannot be read as a CSV file ({exc})"
    missing = [c for c in ("policy", *EVAL_NUMERIC[:3]) if c not in columns]
    if missing:
        return f"{file.name}: missing column(s) {', '.join(missing)}"
    if not rows:
        return f"{file.name}: no test episodes (only its header)"
    policies: dict[str, dict[str, list[float]]] = {}
    for line, row in enumerate(rows, 2):
        name = trained_policy(row["policy"])
        cols = policies.setdefault(name, {c: [] for c in EVAL_NUMERIC if c in columns})
        for c in cols:
            value = _num(row[c])
            if value is None:
                return f"{file.name}: line {line}, column {c}: found {row[c][:40]!r}, not a number"
            cols[c].append(value)
    return Evaluation(
        start,
        file,
        {p: {c: np.array(v, dtype=float) for c, v in cols.items()} for p, cols in policies.items()},
    )


TRAINED = "mddpg"
"""The key of the trained policy in an :class:`Evaluation`, whatever the learner's name in the
files (``mddpg``; ``td3``/``sac`` of ``mddpg-train-sb3``): every row that is not the P
controller is the run's trained policy."""


def trained_policy(name: str) -> str:
    """``p_controller`` as it is; any other policy name -> :data:`TRAINED`."""
    return name if name == "p_controller" else TRAINED


def _num(text: str | None) -> float | None:
    """A cell as a float, NaN where empty or missing (a line cut short), None if not a number."""
    if text is None or not text.strip():
        return math.nan
    try:
        return float(text)
    except ValueError:
        return None
