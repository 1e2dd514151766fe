"""Composed training configs for the run tests."""

from __future__ import annotations

import pytest

from mddpg.config import compose_plain

TINY = [
    "train.episodes=6",
    "train.updates_every=2",
    "train.updates=3",
    "train.warmup=32",
    "agent.batch_size=32",
    "train.checkpoint_every=3",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=2",
]


def composed(overrides: list[str]) -> dict:
    """The plain composed ``conf/train.yaml`` with ``overrides``."""
    return compose_plain("train", overrides)


@pytest.fixture
def tiny_cfg() -> dict:
    return composed(TINY)
