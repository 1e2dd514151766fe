"""Rewards: the fuzzy reward of Section III and the "accurate" baselines, plus the success bonus.

Every reward is a batched callable of :class:`mddpg.envs.StepData` returning ``(N,)`` floats, and
can also be evaluated at explicit values (``at(depth, dz, f_max, m_max)``) for the feedback
exploration's expert reward ``r_e`` (Eq. 12).
"""

from mddpg.rewards.accurate import TimeForceReward, TimeReward
from mddpg.rewards.base import (
    DEFAULT_FAILURE_PENALTY,
    RewardConfigError,
    StepReward,
    make_reward,
    success_bonus,
)
from mddpg.rewards.fuzzy import FuzzyReward

__all__ = [
    "DEFAULT_FAILURE_PENALTY",
    "FuzzyReward",
    "RewardConfigError",
    "StepReward",
    "TimeForceReward",
    "TimeReward",
    "make_reward",
    "success_bonus",
]
