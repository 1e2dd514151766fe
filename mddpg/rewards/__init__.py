"""Rewards: the fuzzy reward of Section III and the "accurate" baselines, plus the success bonus.

Every reward is a batched callable of :class:`mddpg.envs.StepData` returning ``(N,)`` floats, and
can also be evaluated at explicit values (``at(depth, dz, f_max, m_max)``) for the feedback
exploration's expert reward ``r_e`` (Eq. 12). :func:`make_reward` builds one from the ``reward``
config group (:mod:`mddpg.rewards.factory`).
"""

from mddpg.rewards.accurate import TimeForceReward, TimeReward
from mddpg.rewards.base import (
    DEFAULT_FAILURE_PENALTY,
    RewardConfigError,
    StepReward,
    success_bonus,
)
from mddpg.rewards.factory import (
    RewardGroup,
    auto_failure_penalty,
    make_reward,
    parse_reward_group,
)
from mddpg.rewards.fuzzy import FuzzyReward

__all__ = [
    "DEFAULT_FAILURE_PENALTY",
    "FuzzyReward",
    "RewardConfigError",
    "RewardGroup",
    "StepReward",
    "TimeForceReward",
    "TimeReward",
    "auto_failure_penalty",
    "make_reward",
    "parse_reward_group",
    "success_bonus",
]
