"""Composed ``conf/train_sb3.yaml`` configs for the baseline tests."""

from __future__ import annotations

from mddpg.config import compose_plain

# 4 episodes, an update round of 3 gradient steps after every 2nd (replay holds >= 16
# transitions by then: >= 8 steps per episode)
TINY = [
    "train.episodes=4",
    "train.updates_every=2",
    "train.updates=3",
    "train.warmup=16",
    "agent.batch_size=16",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=2",
]


def composed(overrides: list[str]) -> dict:
    """The plain composed ``conf/train_sb3.yaml`` with ``overrides``."""
    return compose_plain("train_sb3", overrides)
