"""Composed training configs for the run tests."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir

from mddpg.config import CONF_DIR, register_resolvers, to_plain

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
    from mddpg.cli import register_run_resolvers

    register_resolvers()
    register_run_resolvers()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return to_plain(compose(config_name="train", overrides=overrides))


@pytest.fixture
def tiny_cfg() -> dict:
    return composed(TINY)
