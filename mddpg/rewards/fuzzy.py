"""The fuzzy reward of Section III: ``r = r1 + r2`` with ``r2`` from a rule table."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.fuzzy import RuleSystem, load_rule_system
from mddpg.rewards.base import DEFAULT_FAILURE_PENALTY, RewardConfigError, StepReward

INPUTS = ("depth", "dz", "force", "moment")


class FuzzyReward(StepReward):
    """``r2 = system(depth, dz, force = f_max, moment = m_max)``, plus ``r1`` on success.

    ``table`` is a rule table path, mapping or :class:`RuleSystem` whose crisp inputs are exactly
    ``depth`` (mm), ``dz`` (mm, executed z translation toward the goal), ``force`` (N, max |F|)
    and ``moment`` (Nm, max |M|).
    """

    name = "fuzzy"

    def __init__(
        self,
        table: str | Path | Mapping[str, Any] | RuleSystem,
        use_success_bonus: bool = True,
        failure_penalty: float = DEFAULT_FAILURE_PENALTY,
    ) -> None:
        super().__init__(use_success_bonus, failure_penalty)
        self.system = table if isinstance(table, RuleSystem) else load_rule_system(table)
        if set(self.system.inputs) != set(INPUTS):
            raise RewardConfigError(
                f"{self.system.source}: the fuzzy reward feeds the inputs {', '.join(INPUTS)}; "
                f"this table takes {', '.join(self.system.inputs)}"
            )

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        values = {"depth": depth, "dz": dz, "force": f_max, "moment": m_max}
        if all(type(v) is float for v in values.values()):  # one point: the fastest path
            return np.float64(self.system.evaluate_point(values))
        return self.system.evaluate(values)
