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
                self.system.source,
                "variables",
                f"found the inputs {', '.join(self.system.inputs)}; allowed: exactly the inputs "
                f"the fuzzy reward feeds, {', '.join(INPUTS)}",
            )

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        values = {"depth": depth, "dz": dz, "force": f_max, "moment": m_max}
        if all(type(v) is float for v in values.values()):  # one point: the fastest path
            return np.float64(self.system.evaluate_point(values))
        return self.system.evaluate(values)

    def step_lower_bound(
        self, max_force: float | None = None, max_moment: float | None = None
    ) -> float:
        """The output set's smallest scaled consequent (or its ``no_rule_fires`` value): a
        weighted average of consequents never goes below it (-1 for ``rules/reward/paper.yaml``).
        """
        return self.system.sets[self.system.output].output_range[0]
