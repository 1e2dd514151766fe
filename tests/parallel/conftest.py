"""Shared helpers of the parallel-seed tests: single runs and lockstep runs of one config."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mddpg.config import compose_plain
from mddpg.runs.compose import Parts, build
from mddpg.runs.lockstep import Lockstep, lockstep_train_loop
from mddpg.runs.loop import Schedule, train_loop
from mddpg.runs.parallel import seed_config

TINY = [
    "train.updates_every=3",
    "train.updates=4",
    "train.warmup=32",
    "agent.batch_size=32",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=1",
]


class ListSink:
    """Rows in a list."""

    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []

    def write(self, row: dict[str, Any]) -> None:
        self.rows.append(dict(row))


def composed(overrides: list[str]) -> dict:
    return compose_plain("train", [*TINY, *overrides])


def schedule(cfg: dict, episodes: int, seed: int = 0) -> Schedule:
    t = cfg["train"]
    return Schedule(episodes, t["updates_every"], t["updates"], t["warmup"], 10**9, seed)


def single_runs(cfg: dict, seeds: list[int], episodes: int) -> tuple[list[Parts], list[list]]:
    """Each seed trained alone by :func:`train_loop` (the reference)."""
    parts, rows = [], []
    for s in seeds:
        p, sink = build(seed_config(cfg, s)), ListSink()
        train_loop(p, schedule(cfg, episodes, s), sink)
        parts.append(p)
        rows.append(sink.rows)
    return parts, rows


def lockstep_runs(
    cfg: dict, seeds: list[int], episodes: int
) -> tuple[Lockstep, list[Parts], list[list]]:
    """The same seeds in lockstep."""
    parts = [build(seed_config(cfg, s)) for s in seeds]
    ls = Lockstep(parts, seeds)
    sinks = [ListSink() for _ in seeds]
    lockstep_train_loop(
        ls, schedule(cfg, episodes, seeds[0]), sinks, [0] * len(seeds), [0.0] * len(seeds)
    )
    ls.export()
    return ls, parts, [s.rows for s in sinks]


def assert_rows_equal(expected: list[dict], got: list[dict], what: str = "") -> None:
    """Every metric of every episode equal (NaN equals NaN), wall time aside."""
    assert len(expected) == len(got), what
    for a, b in zip(expected, got, strict=True):
        assert a.keys() == b.keys(), what
        for key, va in a.items():
            if key == "wall_time":
                continue
            vb = b[key]
            nan = isinstance(va, float) and math.isnan(va) and math.isnan(vb)
            assert nan or va == vb, f"{what} episode {a['episode']}: {key} {va!r} != {vb!r}"
            assert type(va) is type(vb) or (isinstance(va, float) and isinstance(vb, float)), key


def assert_replays_equal(a: Any, b: Any) -> None:
    assert len(a) == len(b)
    for field in ("obs", "action", "reward", "next_obs", "terminated"):
        np.testing.assert_array_equal(getattr(a, field)[: len(a)], getattr(b, field)[: len(b)])


def assert_nested_equal(a: Any, b: Any, path: str = "") -> None:
    """Two checkpoint-like structures (dicts, lists, tensors, arrays, numbers) equal exactly."""
    import torch

    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{path}: keys"
        for k in a:
            assert_nested_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), f"{path}: length"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_nested_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b), f"{path}: tensors differ"
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"
