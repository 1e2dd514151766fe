"""The ``reward`` config group (``conf/reward/<name>.yaml``): its schema and the reward it builds.

::

    kind: fuzzy | time | time_force
    success_bonus: true | false          # r1 = 1 - K / K_max on success (Eq. 9)
    failure_penalty: auto | <number >= 0>

The failure penalty is subtracted when a safety limit ends the episode. The paper has none; but
every step's reward is negative, so without one tripping a limit early (no future rewards) pays
better than inserting. ``auto`` sets it to what the rest of an episode can cost at most::

    failure_penalty = -min(0, r_min) / (1 - gamma)

with ``gamma`` the agent's discount (``agent.gamma``) and ``r_min`` the reward's smallest per-step
term on a step within the safety limits (:meth:`~mddpg.rewards.base.StepReward.step_lower_bound`):

* ``fuzzy``: the output set's smallest scaled consequent (-1 for ``rules/reward/paper.yaml`` and
  ``authors_code.yaml``): 20 at gamma = 0.95;
* ``time``: -1: 20 at gamma = 0.95, 10 at gamma = 0.9;
* ``time_force``: ``-max(exp(0.02 (F_lim - 30)), exp(0.5 (M_lim - 1)))`` at the task's
  ``episode.max_force`` F_lim and ``episode.max_moment`` M_lim: -1097 at 150 N and 15 Nm
  (``dual_peg``), so about 21,900 at gamma = 0.95. Honest but large: the critic's targets then
  span four orders of magnitude; give a number to choose otherwise.

The infinite-horizon sum is the right bound although episodes stop after K_max steps: a
truncated transition bootstraps from its next state, so the critic learns infinite-horizon values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import field_validator

from mddpg.rewards.accurate import TimeForceReward, TimeReward
from mddpg.rewards.base import RewardConfigError, StepReward
from mddpg.rewards.fuzzy import FuzzyReward
from mddpg.schema import (
    Bool,
    ConfigError,
    Invalid,
    Schema,
    describe,
    did_you_mean,
    is_finite_number,
    validate,
)

RewardKind = Literal["fuzzy", "time", "time_force"]
AUTO = "auto"


class RewardGroup(Schema):
    """The ``reward`` config group; every key is required."""

    kind: RewardKind
    success_bonus: Bool
    failure_penalty: float | Literal["auto"]

    @field_validator("failure_penalty", mode="before")
    @classmethod
    def _penalty(cls, value: Any) -> float | str:
        if isinstance(value, str) and value == AUTO:
            return AUTO
        if is_finite_number(value) and value >= 0:
            return float(value)
        hint = did_you_mean(value, [AUTO]) if isinstance(value, str) else ""
        why = " (a negative penalty pays for failing)" if is_finite_number(value) else ""
        raise Invalid("", f"found {describe(value)}; allowed: auto or a number >= 0{why}{hint}")


def parse_reward_group(cfg: Mapping[str, Any] | RewardGroup, source: str = "reward") -> RewardGroup:
    """The ``reward`` group validated (:class:`RewardConfigError` otherwise), e.g. to check a
    config before anything is built or printed."""
    try:
        return validate(RewardGroup, cfg, source)
    except ConfigError as exc:
        raise RewardConfigError(exc.source, exc.key, exc.detail) from None


def auto_failure_penalty(step_lower_bound: float, gamma: float) -> float:
    """``-min(0, r_min) / (1 - gamma)``: the most the rest of an episode can cost, discounted."""
    return -min(0.0, step_lower_bound) / (1.0 - gamma)


def make_reward(
    cfg: Mapping[str, Any] | RewardGroup,
    table: Any = None,
    source: str = "reward",
    *,
    gamma: float | None = None,
    max_force: float | None = None,
    max_moment: float | None = None,
) -> StepReward:
    """Build the reward from the ``reward`` config group (see the module docstring).

    Args:
        cfg: ``{kind, success_bonus, failure_penalty}`` (or a :class:`RewardGroup`).
        table: the fuzzy rule table (path, mapping or RuleSystem) for ``kind: fuzzy``.
        source: label of the group in messages (e.g. ``conf/reward/fuzzy.yaml``).
        gamma: the agent's discount (``agent.gamma``), needed by ``failure_penalty: auto``.
        max_force, max_moment: the task's safety limits (N, Nm; ``task.episode``), needed by
            ``failure_penalty: auto`` with ``kind: time_force``.

    Raises :class:`RewardConfigError` for a wrong group; ``TypeError`` where ``auto`` needs an
    argument the caller did not pass.
    """
    group = parse_reward_group(cfg, source)
    reward: StepReward
    if group.kind == "fuzzy":
        if table is None:
            raise RewardConfigError(source, "kind", "found 'fuzzy' without a rule table")
        reward = FuzzyReward(table, use_success_bonus=group.success_bonus, failure_penalty=0.0)
    elif group.kind == "time":
        reward = TimeReward(use_success_bonus=group.success_bonus, failure_penalty=0.0)
    else:
        reward = TimeForceReward(use_success_bonus=group.success_bonus, failure_penalty=0.0)
    if group.failure_penalty != AUTO:
        reward.failure_penalty = float(group.failure_penalty)
        return reward
    if gamma is None:
        raise TypeError("make_reward: failure_penalty 'auto' needs gamma (agent.gamma)")
    if not (math.isfinite(gamma) and 0.0 < gamma < 1.0):
        raise RewardConfigError(
            source,
            "failure_penalty",
            f"found auto with agent.gamma = {gamma}; allowed: auto with 0 < gamma < 1 "
            "(1 / (1 - gamma) is infinite), or a number >= 0",
        )
    lower = reward.step_lower_bound(max_force, max_moment)
    reward.failure_penalty = auto_failure_penalty(lower, gamma)
    return reward
