"""The paper's "accurate" hand-written baselines (facts.md section 3), per step.

With ``d`` the depth clipped to ``[0, D]`` and ``D`` the goal depth:

- time only:      ``-(D - d) / D``                                             in [-1, 0]
- time and force: ``-(D - d) / D * max(exp(0.02 (f - 30)), exp(0.5 (m - 1)))``
  (f = max |F| in N, m = max |M| in Nm)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mddpg.rewards.base import StepReward


def time_penalty(depth: Any, goal_depth: float) -> np.ndarray:
    """``-(D - d) / D`` with ``d`` clipped to ``[0, D]``."""
    d = np.clip(np.asarray(depth, dtype=float), 0.0, goal_depth)
    return -(goal_depth - d) / goal_depth


class TimeReward(StepReward):
    """Accurate reward, assembly time only."""

    name = "time"

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        return time_penalty(depth, goal_depth)


class TimeForceReward(StepReward):
    """Accurate reward, assembly time weighted by the larger of two force/moment factors."""

    name = "time_force"

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        f = np.asarray(f_max, dtype=float)
        m = np.asarray(m_max, dtype=float)
        weight = np.maximum(np.exp(0.02 * (f - 30.0)), np.exp(0.5 * (m - 1.0)))
        return time_penalty(depth, goal_depth) * weight
