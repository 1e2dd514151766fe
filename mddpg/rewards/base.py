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

    def step_part_each(
        self,
        total: np.ndarray,
        success: np.ndarray,
        steps: np.ndarray,
        k_max: int,
        failed: np.ndarray,
    ) -> np.ndarray:
        """:meth:`step_part` of N environments at once, ``(N,)`` arrays in and out; entry
        ``k`` equals ``step_part(total[k], ...)`` bit for bit (the same operations)."""
        r = np.asarray(total, dtype=float)
        if self.use_success_bonus:
            r = r - np.where(success, 1.0 - np.asarray(steps, dtype=float) / k_max, 0.0)
        if self.failure_penalty:
            r = r + np.where(failed, self.failure_penalty, 0.0)
        return r

    def at_each(
        self,
        depth: np.ndarray,
        dz: np.ndarray,
        f_max: np.ndarray,
        m_max: np.ndarray,
        goal_depth: float,
        mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`at` of N points, each evaluated alone at plain floats (the path a single
        environment takes, so entry ``k`` equals the single call bit for bit; a batched
        :meth:`at` may round differently). ``(N,)`` arrays; 0 where ``mask`` is False."""
        out = np.zeros(np.shape(depth))
        idx = range(len(out)) if mask is None else np.flatnonzero(mask).tolist()
        d, z, f, m = (np.asarray(a, dtype=float).tolist() for a in (depth, dz, f_max, m_max))
        for k in idx:
            out[k] = float(self.at(d[k], z[k], f[k], m[k], goal_depth))
        return out

    def each(self, step: StepData, mask: np.ndarray | None = None) -> np.ndarray:
        """:meth:`__call__` of N environments, each as a one-environment call computes it
        (:meth:`at_each`, then the same bonus and penalty arithmetic); 0 where ``mask`` is
        False. The lockstep loop of parallel seeds uses it so that every seed's rewards equal
        its single run's."""
        r = self.at_each(step.depth, step.dz, step.f_max, step.m_max, step.goal_depth, mask)
        return self.finish_each(r, step, mask)

    def finish_each(
        self, values: np.ndarray, step: StepData, mask: np.ndarray | None = None
    ) -> np.ndarray:
        """:meth:`each` from the per-step terms ``values`` (N,) (:meth:`at_each` of the step,
        perhaps computed in one pass with other points): plus r1, minus the penalty."""
        r = np.asarray(values, dtype=float)
        if self.use_success_bonus:
            r = r + success_bonus(step.success, step.steps, step.k_max)
        if self.failure_penalty:
            r = r - self.failure_penalty * np.asarray(step.failed, dtype=float)
        if mask is not None:
            r[~np.asarray(mask, dtype=bool)] = 0.0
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
