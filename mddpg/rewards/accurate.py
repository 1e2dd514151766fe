"""The paper's "accurate" hand-written baselines (facts.md section 3), per step.

With ``d`` the depth clipped to ``[0, D]`` and ``D`` the goal depth:

- time only:      ``-(D - d) / D``                                             in [-1, 0]
- time and force: ``-(D - d) / D * max(exp(0.02 (f - 30)), exp(0.5 (m - 1)))``
  (f = max |F| in N, m = max |M| in Nm); on a step within the safety limits F_lim, M_lim it is
  at least ``-max(exp(0.02 (F_lim - 30)), exp(0.5 (M_lim - 1)))``: -1097 at the simulation's
  15 Nm (``conf/task/dual_peg.yaml``), -7.4 at the robot's 80 N and 5 Nm.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mddpg.rewards.base import StepReward


def time_penalty(depth: Any, goal_depth: float) -> np.ndarray:
    """``-(D - d) / D`` with ``d`` clipped to ``[0, D]``."""
    d = np.clip(np.asarray(depth, dtype=float), 0.0, goal_depth)
    return -(goal_depth - d) / goal_depth


def force_weight(f_max: Any, m_max: Any) -> np.ndarray:
    """``max(exp(0.02 (f - 30)), exp(0.5 (m - 1)))``, f in N, m in Nm."""
    f = np.asarray(f_max, dtype=float)
    m = np.asarray(m_max, dtype=float)
    return np.maximum(np.exp(0.02 * (f - 30.0)), np.exp(0.5 * (m - 1.0)))


class TimeReward(StepReward):
    """Accurate reward, assembly time only."""

    name = "time"

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        return time_penalty(depth, goal_depth)

    def step_lower_bound(
        self, max_force: float | None = None, max_moment: float | None = None
    ) -> float:
        """-1: no depth yet (the limits do not matter)."""
        return -1.0


class TimeForceReward(StepReward):
    """Accurate reward, assembly time weighted by the larger of two force/moment factors."""

    name = "time_force"

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        return time_penalty(depth, goal_depth) * force_weight(f_max, m_max)

    def step_lower_bound(
        self, max_force: float | None = None, max_moment: float | None = None
    ) -> float:
        """``-max(exp(0.02 (max_force - 30)), exp(0.5 (max_moment - 1)))``: no depth yet, at a
        safety limit. Needs both limits (the reward has no bound without them)."""
        if max_force is None or max_moment is None:
            raise TypeError("the time_force reward's bound needs max_force and max_moment")
        return -max(math.exp(0.02 * (max_force - 30.0)), math.exp(0.5 * (max_moment - 1.0)))
