"""``train.parallel_seeds=S``: seeds ``seed .. seed+S-1`` of one config trained in lockstep in
one process (:mod:`mddpg.runs.lockstep`), each written as an ordinary run folder.

Layout of a parallel run folder ``<out_dir>``::

    <out_dir>/parallel.yaml         seeds and folders of this run (marks it as parallel)
    <out_dir>/seeds.csv             one row per seed: last-100 training and final evaluation
    <out_dir>/seed_<seed>/          one ordinary run per seed, named by the seed's value:
        metrics.csv  checkpoint.pt  curves.png  eval_*  .hydra/config.yaml  .hydra/overrides.yaml

Each ``seed_<seed>`` folder is what ``mddpg-train seed=<seed>`` writes (its config has that
seed and ``train.parallel_seeds: 1``): ``mddpg-train resume=<out_dir>/seed_<seed>`` continues
it alone, ``mddpg-eval run=...`` and the report tools read it as any run, and its numbers equal
the single run's (``tests/parallel``). The whole parallel run resumes from ``<out_dir>``
(:func:`load_parallel`, then :func:`train_parallel` with the states); seeds whose checkpoints
are at different episodes (one folder resumed alone, a kill between two checkpoint writes)
first catch up, then continue together. ``init_from`` starts every seed from the same run (as
:func:`mddpg.train.train` does for one). :func:`check_parallel` refuses what cannot run in
lockstep (a robot, ``train.async_updates``).
"""

from __future__ import annotations

import copy
import csv
import logging
import math
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.runs.compose import ParallelConfigError, build, check_parallel
from mddpg.runs.files import (
    CHECKPOINT,
    METRICS,
    MetricsWriter,
    ResumeError,
    atomic_write_text,
    checkpoint_state,
    draws_figures,
    load_checkpoint,
    restore,
    save_checkpoint,
)
from mddpg.runs.lockstep import Lockstep, lockstep_train_loop
from mddpg.runs.loop import METRIC_COLUMNS, Schedule
from mddpg.runs.memory import keep_freed_memory
from mddpg.schema import exception_line

log = logging.getLogger("mddpg.train")

__all__ = [
    "MARKER",
    "ParallelConfigError",
    "check_parallel",
    "is_parallel_run",
    "load_parallel",
    "seed_config",
    "seed_folder",
    "train_parallel",
]

MARKER = "parallel.yaml"
SEEDS_TABLE = "seeds.csv"
_DROPPED = ("seed", "seeds", "train.parallel_seeds")  # overrides a seed folder does not inherit


def seed_config(cfg: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The composed config of one seed of a parallel run: ``seed`` set, one seed per run."""
    out = copy.deepcopy(dict(cfg))
    out["seed"] = int(seed)
    if "seeds" in out:
        out["seeds"] = 1
    out["train"] = dict(out["train"])
    out["train"]["parallel_seeds"] = 1
    return out


def seed_folder(out_dir: Path, seed: int) -> Path:
    """``<out_dir>/seed_<seed>`` (named by the seed's value, not its index)."""
    return Path(out_dir) / f"seed_{int(seed)}"


def is_parallel_run(folder: Path) -> bool:
    """True for a folder written by :func:`train_parallel` (it holds :data:`MARKER`)."""
    return (Path(folder) / MARKER).is_file()


def load_parallel(folder: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The base config (``seed`` the first seed, ``train.parallel_seeds`` S) and the S seeds'
    checkpoints of a parallel run folder, for ``train_parallel(cfg, folder, ...,
    resume_states=states)``. A missing checkpoint is a :class:`ResumeError` naming it."""
    import yaml

    folder = Path(folder)
    try:
        info = yaml.safe_load((folder / MARKER).read_text())
        seeds = [int(s) for s in info["seeds"]]
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise ResumeError(
            str(folder / MARKER),
            "seeds",
            f"cannot be read ({exception_line(exc)}); allowed: the file as "
            "mddpg-train wrote it (seeds: a list of the run's seeds), or resume= one seed folder",
        ) from None
    if not seeds:
        raise ResumeError(str(folder / MARKER), "seeds", "found none; allowed: the run's seeds")
    states = [load_checkpoint(seed_folder(folder, s) / CHECKPOINT) for s in seeds]
    cfg = copy.deepcopy(dict(states[0]["config"]))
    cfg["seed"] = seeds[0]
    if "seeds" in cfg:
        cfg["seeds"] = len(seeds)
    cfg["train"] = dict(cfg["train"])
    cfg["train"]["parallel_seeds"] = len(seeds)
    for s, st in zip(seeds, states, strict=True):
        if int(st["config"]["seed"]) != s:
            raise ResumeError(
                str(seed_folder(folder, s) / CHECKPOINT),
                "seed",
                f"found {st['config']['seed']}; allowed: {s} (the folder's seed)",
            )
    return cfg, states


def _flat(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping) and value:
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def check_seeds_agree(folder: Path, states: Sequence[Mapping[str, Any]], given: Sequence[str]):
    """A parallel run resumed as a whole trains every seed with one config (the first
    seed's, plus the keys ``given`` on the command line). A seed resumed alone with other
    settings (``resume=<run>/seed_1 train.episodes=100``) would have them replaced silently:
    a :class:`ResumeError` naming the first key where a seed's saved config differs from the
    first seed's and that the command line does not set."""
    first = _flat(states[0]["config"])
    for state in states[1:]:
        mine = _flat(state["config"])
        seed = mine.get("seed")
        for key in sorted(set(first) | set(mine)):
            if key in ("seed", "resume") or any(key == g or key.startswith(g + ".") for g in given):
                continue
            if first.get(key) != mine.get(key):
                raise ResumeError(
                    str(seed_folder(folder, int(seed)) / CHECKPOINT),
                    key,
                    f"found {mine.get(key)!r}, seed {first.get('seed')}'s is {first.get(key)!r} "
                    "(a seed resumed alone with other settings); allowed: the same for every "
                    f"seed: give {key}=<value> with resume={folder} to set it for all of them",
                )


class _SeedYaml:
    """The seeds' ``.hydra/config.yaml`` texts: the first config rendered by OmegaConf, the
    next ones (configs equal to it but for ``seed``, as :func:`seed_config` makes them) that
    text with its top-level ``seed:`` line replaced; any other config rendered in full (saves
    ~0.2 s a seed)."""

    def __init__(self) -> None:
        self._first: tuple[dict[str, Any], int, str] | None = None

    def __call__(self, cfg: Mapping[str, Any], seed: int) -> str:
        from omegaconf import OmegaConf

        cfg = dict(cfg)
        if self._first is not None:
            first, first_seed, text = self._first
            if {**cfg, "seed": first_seed} == first:
                line = re.compile(rf"^seed: {first_seed}$", re.M)
                return line.sub(f"seed: {int(seed)}", text)
        text = OmegaConf.to_yaml(OmegaConf.create(cfg))
        if len(re.findall(rf"^seed: {int(seed)}$", text, re.M)) == 1:
            self._first = (copy.deepcopy(cfg), int(seed), text)
        return text


def _write_seed_hydra(
    folder: Path, cfg: Mapping[str, Any], seed: int, parent: Path, render: _SeedYaml | None = None
) -> None:
    """``.hydra/config.yaml`` (the seed's composed config) and ``.hydra/overrides.yaml`` (the
    parallel run's overrides without seed counts, plus ``seed=<seed>``) of a seed folder."""
    import yaml

    hydra = folder / ".hydra"
    hydra.mkdir(parents=True, exist_ok=True)
    atomic_write_text(hydra / "config.yaml", (render or _SeedYaml())(cfg, seed))
    given: list[str] = []
    parent_file = parent / ".hydra" / "overrides.yaml"
    if parent_file.is_file():
        loaded = yaml.safe_load(parent_file.read_text()) or []
        given = [str(o) for o in loaded if str(o).split("=", 1)[0].lstrip("+~") not in _DROPPED]
    atomic_write_text(hydra / "overrides.yaml", yaml.safe_dump([*given, f"seed={seed}"]))


def train_parallel(
    cfg: Mapping[str, Any],
    out_dir: Path,
    sources: Mapping[str, str] | None = None,
    resume_states: Sequence[Mapping[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """Train seeds ``cfg["seed"] .. + train.parallel_seeds - 1`` in lockstep into
    ``out_dir/seed_<seed>/``; return each seed's final evaluation summaries (as
    :func:`mddpg.train.train` returns one run's), in seed order.

    ``cfg`` is the plain composed config (``conf/train.yaml``); ``resume_states`` the seeds'
    checkpoints (:func:`load_parallel`) to continue from.
    """
    from tqdm import tqdm

    from mddpg.analysis.curves import load_metrics, plot_run
    from mddpg.runs.evaluation import final_evaluation

    source = (sources or {}).get("app", "train config")
    check_parallel(cfg, source)
    keep_freed_memory()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = cfg["train"]
    n = int(t["parallel_seeds"])
    seeds = [int(cfg["seed"]) + k for k in range(n)]
    if resume_states is not None and len(resume_states) != n:
        raise ResumeError(
            str(out_dir), "train.parallel_seeds", f"found {n} seeds for {len(resume_states)} "
            "checkpoints; allowed: the run's own seed count"
        )  # fmt: skip
    cfgs = [seed_config(cfg, s) for s in seeds]
    folders = [seed_folder(out_dir, s) for s in seeds]
    from mddpg.runs.lock import lock_run

    for folder in folders:  # a seed resumed alone elsewhere (resume=<run>/seed_<k>) holds its own
        lock_run(folder, "resume" if resume_states is not None else "hydra.run.dir")
    parts = [build(c, sources) for c in cfgs]
    starts, walls = [0] * n, [0.0] * n
    if resume_states is not None:
        starts = [restore(p, st) for p, st in zip(parts, resume_states, strict=True)]
        walls = [float(st.get("wall_time", 0.0)) for st in resume_states]
    elif cfg.get("init_from"):  # transfer: every seed starts from the same trained run
        from mddpg.runs.transfer import check_transfer, init_from_run

        state = check_transfer(cfgs[0], source)
        for p in parts:
            init_from_run(p, state, bool(cfg.get("init_replay")))
    schedule = Schedule(
        episodes=int(t["episodes"]),
        updates_every=int(t["updates_every"]),
        updates=int(t["updates"]),
        warmup=int(t["warmup"]),
        checkpoint_every=int(t["checkpoint_every"]),
        seed=seeds[0],
    )
    if max(starts) > schedule.episodes:
        k = int(np.argmax(starts))
        raise ResumeError(
            "resume",
            "train.episodes",
            f"found {schedule.episodes}, but seed {seeds[k]} already has {starts[k]} episodes; "
            f"allowed: a number >= {starts[k]}",
        )
    import yaml

    atomic_write_text(
        out_dir / MARKER,
        yaml.safe_dump({"seeds": seeds, "folders": [f.name for f in folders]}, sort_keys=False),
    )
    render = _SeedYaml()
    for folder, c, s in zip(folders, cfgs, seeds, strict=True):
        folder.mkdir(parents=True, exist_ok=True)
        if resume_states is None or not (folder / ".hydra" / "config.yaml").is_file():
            _write_seed_hydra(folder, c, s, out_dir, render)  # a resumed run keeps its own
    sinks = [
        MetricsWriter(
            f / METRICS,
            METRIC_COLUMNS,
            f / "tb" if t["tensorboard"] else None,
            keep_episodes=starts[k] if resume_states is not None else None,
        )
        for k, f in enumerate(folders)
    ]
    ls = Lockstep(parts, seeds, exact=bool(t.get("parallel_exact", True)))
    bar = tqdm(
        total=schedule.episodes,
        initial=min(starts),
        disable=not t["progress"],
        unit="ep",
        dynamic_ncols=True,
        desc=f"train x{n}",
    )

    def checkpoint(done: int, wall: Sequence[float], members: np.ndarray) -> None:
        ls.export()
        for k in np.flatnonzero(members).tolist():
            state = checkpoint_state(parts[k], done, cfgs[k], float(wall[k]))
            save_checkpoint(folders[k] / CHECKPOINT, state)

    def periodic(done: int, elapsed: float, members: np.ndarray) -> None:
        checkpoint(done, [w + elapsed for w in walls], members)

    began = time.perf_counter()
    try:
        final_walls = lockstep_train_loop(ls, schedule, sinks, starts, walls, periodic, bar)
        checkpoint(schedule.episodes, final_walls, np.ones(n, dtype=bool))
    finally:
        bar.close()
        for sink in sinks:
            sink.close()
    log.info(
        "trained %d seeds to %d episodes in %.1f s",
        n,
        schedule.episodes,
        time.perf_counter() - began,
    )
    p_cache, traces = _batched_final_episodes(parts, cfgs[0])
    summaries = []
    for k, folder in enumerate(folders):
        figures = draws_figures(t, k, folder)
        if figures:
            plot_run(
                load_metrics(folder / METRICS),
                folder / "curves.png",
                title=f"{out_dir.name}/{folder.name}: {parts[k].env.task.name}",
            )
        summaries.append(
            final_evaluation(
                parts[k],
                cfgs[k],
                folder,
                f"{out_dir.name}/{folder.name}",
                figure=figures,
                p_cache=p_cache,
                traces={start: by_seed[k] for start, by_seed in traces.items()},
            )  # fmt: skip
        )
    _write_seeds_table(out_dir / SEEDS_TABLE, seeds, folders, summaries)
    return summaries


def _batched_final_episodes(parts: Sequence[Any], cfg: Mapping[str, Any]) -> tuple[dict, dict]:
    """The final evaluation's test episodes of every seed (and of the P controller, once: the
    seeds share task, controller and reward), each start as one batched run
    (:mod:`mddpg.runs.batched_eval`, the one-by-one traces bit for bit): a ``p_cache`` and the
    trained policies' traces by start, then by seed."""
    from mddpg.runs.batched_eval import batched_test_episodes, stacked_actor
    from mddpg.runs.evaluation import eval_starts, p_cache_key, p_controller_env, zero_policy

    ev = cfg["eval"]
    episodes, seed = int(ev["episodes"]), int(ev["seed"])
    envs = [p.env for p in parts]
    norm = parts[0].normalize
    act = stacked_actor([p.agent.policy for p in parts], norm, episodes)
    singles = [lambda o, p=p: p.agent.act(p.normalize(o)) for p in parts]
    p_env = p_controller_env(parts[0].env)

    def zeros(obs: np.ndarray) -> np.ndarray:
        return np.zeros((len(obs), 6), np.float32)

    p_cache: dict = {}
    traces: dict[str, list] = {}
    for start in eval_starts(cfg):
        pose = ev.get("pose") if start == ev["start"] else None
        traces[start] = batched_test_episodes(envs, act, singles, episodes, seed, start, pose)
        p_cache[p_cache_key(start, episodes, seed, pose)] = batched_test_episodes(
            [p_env], zeros, [zero_policy], episodes, seed, start, pose
        )[0]
    return p_cache, traces


def _write_seeds_table(
    path: Path, seeds: Sequence[int], folders: Sequence[Path], summaries: Sequence[Mapping]
) -> None:
    """One row per seed: last-100 training success and steps, and the final evaluation."""
    rows = []
    for s, folder, summary in zip(seeds, folders, summaries, strict=True):
        with (folder / METRICS).open(newline="") as fh:
            last = list(csv.DictReader(fh))[-100:]
        row: dict[str, Any] = {
            "seed": s,
            "folder": folder.name,
            "train_success": np.mean([int(r["success"]) for r in last]) if last else math.nan,
            "train_steps": np.mean([int(r["steps"]) for r in last]) if last else math.nan,
        }
        for policy, values in summary.items():
            row.update({f"{policy}_{k}": v for k, v in values.items()})
        rows.append(row)
    columns = list(rows[0])
    lines = [",".join(columns)]
    for r in rows:
        lines.append(
            ",".join(f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c]) for c in columns)
        )
    atomic_write_text(path, "\n".join(lines) + "\n")
