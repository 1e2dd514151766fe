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


WEIGHT_LIMIT = 1e8
"""The largest force weight at the task's safety limits that training handles: beyond it the
returns, the auto failure penalty (weight / (1 - gamma)) and the critic's squared errors
leave float32's useful range (a weight of 6.5e12 at 60 Nm gave critic losses of 5e33; the
shipped tasks' limits give at most exp(14.5) = 2e6, dual_peg_authors' 30 Nm)."""


def limits_out_of_range(max_force: float, max_moment: float) -> tuple[str, str] | None:
    """``(key, why)`` when the time-and-force reward cannot train at these safety limits (N,
    Nm), else None:
    its weight there, ``max(exp(0.02 (F - 30)), exp(0.5 (M - 1)))`` (taken in logs, so no
    overflow), above :data:`WEIGHT_LIMIT`."""
    log_f, log_m = 0.02 * (max_force - 30.0), 0.5 * (max_moment - 1.0)
    if max(log_f, log_m) <= math.log(WEIGHT_LIMIT):
        return None
    which = "max_moment" if log_m >= log_f else "max_force"
    value, unit = (max_moment, "Nm") if which == "max_moment" else (max_force, "N")
    top_f = 30.0 + math.log(WEIGHT_LIMIT) / 0.02
    top_m = 1.0 + math.log(WEIGHT_LIMIT) / 0.5
    return (
        f"episode.{which}",
        f"found {value:g} {unit}: the time_force reward's weight there, "
        f"exp({max(log_f, log_m):.4g}), is beyond the {WEIGHT_LIMIT:g} training handles in "
        f"float32; allowed with reward=time_force: max_force <= {math.floor(top_f)} N and "
        f"max_moment <= {math.floor(top_m * 10) / 10:g} Nm (or reward=time / fuzzy)",
    )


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
