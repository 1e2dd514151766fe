"""The fuzzy reward of Section III: ``r = r1 + r2`` with ``r2`` from a rule table."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.fuzzy import RuleSystem, load_rule_system
from mddpg.fuzzy.membership import Trapezoid
from mddpg.rewards.base import DEFAULT_FAILURE_PENALTY, RewardConfigError, StepReward

INPUTS = ("depth", "dz", "force", "moment")


class PointwiseBatch:
    """:meth:`RuleSystem.evaluate_point` at n points in one vectorised pass, bit for bit.

    The batched :meth:`RuleSystem.evaluate` factors the grid sums and divides before scaling,
    so it rounds differently from the one-point path. This evaluates each set as the one-point
    path does: memberships of the piecewise-linear terms (the same expressions), the rules'
    weights in the one-point order (lexicographic in the term indices), numerator and
    denominator accumulated rule by rule (``np.cumsum`` over the rules: a sequential sum; rules
    that do not fire add exact zeros), then ``scale * num / den``. Built only for systems whose
    terms are all piecewise linear and that clamp their inputs (:meth:`build` returns None
    otherwise: the caller then evaluates point by point).
    """

    def __init__(self, system: RuleSystem) -> None:
        self.system = system
        self.sets = []
        for name, rs in system.sets.items():
            keys = sorted(rs.lookup)
            index = np.array(keys, dtype=np.intp).reshape(len(keys), len(rs.inputs))
            values = np.array([rs.lookup[k] for k in keys])[:, None]
            self.sets.append((name, rs, index, values))

    @classmethod
    def build(cls, system: RuleSystem) -> PointwiseBatch | None:
        linear = all(
            isinstance(t, Trapezoid) for v in system.variables.values() for t in v.terms.values()
        )
        if not linear or system.out_of_range != "clamp":
            return None
        return cls(system)

    def __call__(self, values: Mapping[str, np.ndarray]) -> np.ndarray | None:
        """Output at each point (n,); None where some point fires no rule (the caller's
        one-point path then raises or returns ``no_rule_fires`` as it does)."""
        system = self.system
        known: dict[str, np.ndarray] = {}
        for name in system.inputs:
            x = np.asarray(values[name], dtype=float)
            if not np.all(np.isfinite(x)):
                return None
            known[name] = x
        for name, rs, index, consequents in self.sets:
            mus = []
            for v in rs.inputs:
                lo, hi = system.variables[v].universe
                x = np.minimum(np.maximum(known[v], lo), hi)
                mus.append(system.variables[v].bank.evaluate(x))
            w = mus[0][index[:, 0]]
            for k in range(1, len(mus)):
                m = mus[k][index[:, k]]
                w = w * m if rs.and_op == "product" else np.minimum(w, m)
            den = np.cumsum(w, axis=0)[-1]
            if not np.all(den > 0.0):
                return None
            num = np.cumsum(w * consequents, axis=0)[-1]
            known[name] = rs.scale * num / den
        return known[system.output]


def check_reward_inputs(system: RuleSystem) -> None:
    """A reward table's crisp inputs must be exactly :data:`INPUTS` (what the fuzzy reward
    feeds it): else :class:`RewardConfigError` naming the table's file."""
    if set(system.inputs) != set(INPUTS):
        raise RewardConfigError(
            system.source,
            "variables",
            f"found the inputs {', '.join(system.inputs)}; allowed: exactly the inputs the "
            f"fuzzy reward feeds, {', '.join(INPUTS)}",
        )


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
        check_reward_inputs(self.system)
        self._points = PointwiseBatch.build(self.system)

    def at(self, depth: Any, dz: Any, f_max: Any, m_max: Any, goal_depth: float) -> np.ndarray:
        values = {"depth": depth, "dz": dz, "force": f_max, "moment": m_max}
        if all(type(v) is float for v in values.values()):  # one point: the fastest path
            return np.float64(self.system.evaluate_point(values))
        return self.system.evaluate(values)

    def at_each(
        self,
        depth: Any,
        dz: Any,
        f_max: Any,
        m_max: Any,
        goal_depth: float,
        mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`StepReward.at_each` (each point as the one-point path computes it), in one
        vectorised pass where the table allows (:class:`PointwiseBatch`)."""
        if self._points is None:
            return super().at_each(depth, dz, f_max, m_max, goal_depth, mask)
        out = np.zeros(np.shape(depth))
        idx = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        values = {"depth": depth, "dz": dz, "force": f_max, "moment": m_max}
        picked = {k: np.asarray(v, dtype=float)[idx] for k, v in values.items()}
        if picked["depth"].size == 0:
            return out
        r = self._points(picked)
        if r is None:
            return super().at_each(depth, dz, f_max, m_max, goal_depth, mask)
        out[idx] = r
        return out

    def step_lower_bound(
        self, max_force: float | None = None, max_moment: float | None = None
    ) -> float:
        """The output set's smallest scaled consequent (or its ``no_rule_fires`` value): a
        weighted average of consequents never goes below it (-1 for ``rules/reward/paper.yaml``).
        """
        return self.system.sets[self.system.output].output_range[0]
