"""The shared shape of a reward: ``r = r1 + r_step`` (Eq. 8), and the factory from config."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from mddpg.envs import StepData
from mddpg.fuzzy.errors import allowed_list, did_you_mean

KINDS = ("fuzzy", "time", "time_force")
# Subtracted when a safety limit ends the episode. The paper gives none; without one, every
# step's reward being negative, tripping a limit early (no future rewards) pays better than
# inserting. 1 / (1 - gamma) = 20 at gamma = 0.95 bounds what any remaining episode can cost.
DEFAULT_FAILURE_PENALTY = 20.0
KEYS = ("kind", "success_bonus", "failure_penalty")


class RewardConfigError(ValueError):
    """The ``reward`` config group is wrong (names the key and what is allowed)."""


def success_bonus(success: np.ndarray, steps: np.ndarray, k_max: int) -> np.ndarray:
    """Eq. 9: ``r1 = 1 - K / K_max`` where the episode succeeded at step K, else 0; ``(N,)``."""
    return np.asarray(success, dtype=float) * (1.0 - np.asarray(steps, dtype=float) / k_max)


class StepReward:
    """Base class: ``__call__(step) = at(...) + r1 (if enabled) - failure_penalty * failed``.

    Subclasses implement :meth:`at`, the per-step reward at explicit values (arrays ``(N,)``):
    depth (mm), dz (executed z translation toward the goal, mm), f_max (N), m_max (Nm).
    """

    name = "base"

    def __init__(
        self, use_success_bonus: bool = True, failure_penalty: float = DEFAULT_FAILURE_PENALTY
    ) -> None:
        self.use_success_bonus = use_success_bonus
        self.failure_penalty = failure_penalty

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        raise NotImplementedError

    def step_part(self, total: float, success: bool, steps: int, k_max: int, failed: bool) -> float:
        """The per-step term ``at(...)`` of a reward ``total`` returned by :meth:`__call__`
        (removes r1 and the failure penalty again), without evaluating the table once more."""
        r = float(total)
        if self.use_success_bonus and success:
            r -= 1.0 - steps / k_max
        if self.failure_penalty and failed:
            r += self.failure_penalty
        return r

    def __call__(self, step: StepData) -> np.ndarray:
        if np.shape(step.depth) == (1,):  # one environment: evaluate at plain floats (faster)
            value = self.at(
                float(step.depth[0]),
                float(step.dz[0]),
                float(step.f_max[0]),
                float(step.m_max[0]),
                step.goal_depth,
            )
            r = np.array([float(value)])
        else:
            r = np.asarray(
                self.at(step.depth, step.dz, step.f_max, step.m_max, step.goal_depth), dtype=float
            ).reshape(np.shape(step.depth))
        if self.use_success_bonus:
            r = r + success_bonus(step.success, step.steps, step.k_max)
        if self.failure_penalty:
            r = r - self.failure_penalty * np.asarray(step.failed, dtype=float)
        return r


def make_reward(cfg: Mapping[str, Any], table: Any = None, source: str = "reward") -> StepReward:
    """Build the reward from the ``reward`` config group.

    ``cfg``: ``{kind: fuzzy|time|time_force, success_bonus: bool, failure_penalty: float}``;
    ``table``: the fuzzy rule table (path, mapping or RuleSystem) for ``kind: fuzzy``.
    """
    from mddpg.rewards.accurate import TimeForceReward, TimeReward
    from mddpg.rewards.fuzzy import FuzzyReward

    for key in cfg:
        if key not in KEYS:
            raise RewardConfigError(
                f"{source}.{key}: unknown key; allowed: {allowed_list(KEYS)}"
                f"{did_you_mean(key, KEYS)}"
            )
    kind = cfg.get("kind", "fuzzy")
    if kind not in KINDS:
        raise RewardConfigError(
            f"{source}.kind: unknown reward {kind!r}; allowed: "
            f"{allowed_list(KINDS)}{did_you_mean(kind, KINDS)}"
        )
    bonus = cfg.get("success_bonus", True)
    if not isinstance(bonus, bool):
        raise RewardConfigError(f"{source}.success_bonus: expected true or false, found {bonus!r}")
    penalty = cfg.get("failure_penalty", DEFAULT_FAILURE_PENALTY)
    if isinstance(penalty, bool) or not isinstance(penalty, (int, float)):
        raise RewardConfigError(f"{source}.failure_penalty: expected a number, found {penalty!r}")
    if kind == "fuzzy":
        if table is None:
            raise RewardConfigError(f"{source}.kind: 'fuzzy' needs a rule table")
        return FuzzyReward(table, use_success_bonus=bonus, failure_penalty=float(penalty))
    cls = TimeReward if kind == "time" else TimeForceReward
    return cls(use_success_bonus=bonus, failure_penalty=float(penalty))
