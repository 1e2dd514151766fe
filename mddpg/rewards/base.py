"""The shared shape of a reward: ``r = r1 + r_step`` (Eq. 8) minus a failure penalty."""

from __future__ import annotations

from typing import Any

import numpy as np

from mddpg.envs import StepData
from mddpg.schema import ConfigError

# The class default of ``failure_penalty``: ``auto`` (mddpg.rewards.factory) for per-step rewards
# >= -1 (the paper's fuzzy table, the time reward) at gamma = 0.95 (Table I): 1 / (1 - 0.95).
DEFAULT_FAILURE_PENALTY = 20.0


class RewardConfigError(ConfigError):
    """The ``reward`` config group or the reward's table is wrong (file, key, found, allowed)."""


def success_bonus(success: np.ndarray, steps: np.ndarray, k_max: int) -> np.ndarray:
    """Eq. 9: ``r1 = 1 - K / K_max`` where the episode succeeded at step K, else 0; ``(N,)``."""
    return np.asarray(success, dtype=float) * (1.0 - np.asarray(steps, dtype=float) / k_max)


class StepReward:
    """Base class: ``__call__(step) = at(...) + r1 (if enabled) - failure_penalty * failed``.

    Subclasses implement :meth:`at`, the per-step reward at explicit values (arrays ``(N,)``):
    depth (mm), dz (executed z translation toward the goal, mm), f_max (N), m_max (Nm); and
    :meth:`step_lower_bound`, the smallest value :meth:`at` takes on a step the episode survives.
    """

    name = "base"

    def __init__(
        self, use_success_bonus: bool = True, failure_penalty: float = DEFAULT_FAILURE_PENALTY
    ) -> None:
        self.use_success_bonus = use_success_bonus
        self.failure_penalty = failure_penalty

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        raise NotImplementedError

    def step_lower_bound(
        self, max_force: float | None = None, max_moment: float | None = None
    ) -> float:
        """Smallest per-step term :meth:`at` on a step within the safety limits (``f_max <=
        max_force`` N, ``m_max <= max_moment`` Nm); the step that trips a limit is excluded."""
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
