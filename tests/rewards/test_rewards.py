"""Each reward's formula on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mddpg.config import RULES_DIR
from mddpg.envs import StepData
from mddpg.fuzzy import load_rule_system
from mddpg.rewards import (
    FuzzyReward,
    RewardConfigError,
    TimeForceReward,
    TimeReward,
    success_bonus,
)
from mddpg.schema import ConfigError

PAPER = RULES_DIR / "reward" / "paper.yaml"


def step(depth, dz, f, m, success=False, failed=False, steps=10, k_max=50, goal=40.0) -> StepData:
    n = np.size(depth)
    arr = lambda v, dt=float: np.broadcast_to(np.asarray(v, dtype=dt), (n,)).copy()  # noqa: E731
    return StepData(
        depth=arr(depth),
        dz=arr(dz),
        f_max=arr(f),
        m_max=arr(m),
        success=arr(success, bool),
        failed=arr(failed, bool),
        steps=arr(steps, int),
        k_max=k_max,
        goal_depth=goal,
        executed=np.zeros((n, 6)),
        force=np.zeros((n, 3)),
        moment=np.zeros((n, 3)),
    )


def test_success_bonus_eq9() -> None:
    r1 = success_bonus(np.array([True, True, False]), np.array([10, 50, 20]), 50)
    np.testing.assert_allclose(r1, [0.8, 0.0, 0.0])


def test_time_reward_hand_values() -> None:
    r = TimeReward(use_success_bonus=False)(step([0.0, 10.0, 40.0, 45.0, -1.0], 1, 0, 0))
    np.testing.assert_allclose(r, [-1.0, -0.75, 0.0, 0.0, -1.0])


def test_time_force_reward_hand_values() -> None:
    rew = TimeForceReward(use_success_bonus=False)
    # d = 20 of D = 40: time part -0.5; f = 30 N -> exp(0) = 1; m = 3 Nm -> exp(1) = e
    r = rew(step([20.0, 20.0, 20.0], 1, [30.0, 80.0, 30.0], [1.0, 1.0, 3.0]))
    np.testing.assert_allclose(r, [-0.5, -0.5 * math.exp(1.0), -0.5 * math.e])


def test_success_bonus_added_once_at_success() -> None:
    rew = TimeReward()
    r = rew(step([40.0, 20.0], 1, 0, 0, success=[True, False], steps=[20, 20]))
    np.testing.assert_allclose(r, [0.0 + (1 - 20 / 50), -0.5])


def test_failure_penalty() -> None:
    rew = TimeReward(use_success_bonus=False, failure_penalty=2.0)
    np.testing.assert_allclose(rew(step(20.0, 1, 0, 0, failed=True)), [-2.5])


def test_fuzzy_reward_is_the_table_plus_r1() -> None:
    system = load_rule_system(PAPER)
    rew = FuzzyReward(system)
    s = step([5.0, 40.0], [1.0, 2.0], [20.0, 3.0], [0.5, 0.1], success=[False, True], steps=[7, 25])
    expected = system.evaluate(
        {"depth": s.depth, "dz": s.dz, "force": s.f_max, "moment": s.m_max}
    ) + np.array([0.0, 0.5])
    np.testing.assert_allclose(rew(s), expected)
    # best corner: both first-layer sets give their smallest cell 0.25 / -4 = -0.0625, which the
    # second layer reads as VG 0.75 and G 0.25 (peaks at 0 and -0.25); product weights
    # .5625 (VG,VG: 0.33), .1875 (VG,G: 0.48), .1875 (G,VG: 0.33), .0625 (G,G: 0.48)
    best = rew.at(40.0, 2.4, 0.0, 0.0, 40.0)
    expected = (0.5625 * 0.33 + 0.1875 * 0.48 + 0.1875 * 0.33 + 0.0625 * 0.48) / -3
    assert float(best) == pytest.approx(expected, abs=1e-12)
    assert expected == pytest.approx(-0.1225)


def test_fuzzy_reward_rejects_a_table_with_other_inputs() -> None:
    table = {
        "variables": {
            "x": {"universe": [0, 1], "terms": {"even": ["lo", "hi"]}},
            "y": {"universe": [0, 1], "terms": {"even": ["lo", "hi"]}},
        },
        "sets": {"s": {"grid": {"rows": "x", "cols": "y", "values": [[0, 1], [1, 0]]}}},
    }
    with pytest.raises(RewardConfigError) as info:
        FuzzyReward(load_rule_system(table, name="rules/reward/mine.yaml"))
    assert isinstance(info.value, ConfigError)
    assert str(info.value) == (
        "rules/reward/mine.yaml: variables: found the inputs x, y; allowed: exactly the inputs "
        "the fuzzy reward feeds, depth, dz, force, moment"
    )


def test_the_config_check_refuses_a_reward_table_with_other_inputs() -> None:
    """Before anything is printed or built (and in a sweep's check of each swept value): the
    same error as the reward's (before: only when the reward was built, after the summary)."""
    from mddpg.config import compose_plain
    from mddpg.runs.compose import check_config

    cfg = compose_plain("train", [])
    cfg["reward_rules"] = {
        "variables": {
            "depth": {"universe": [0, 1], "terms": {"even": ["lo", "hi"]}},
            "dz": {"universe": [0, 1], "terms": {"even": ["lo", "hi"]}},
        },
        "sets": {"s": {"grid": {"rows": "depth", "cols": "dz", "values": [[0, 1], [1, 0]]}}},
    }
    with pytest.raises(RewardConfigError) as info:
        check_config(cfg, {"reward_rules": "rules/reward/lst.yaml"})
    assert str(info.value) == (
        "rules/reward/lst.yaml: variables: found the inputs depth, dz; allowed: exactly the "
        "inputs the fuzzy reward feeds, depth, dz, force, moment"
    )


@pytest.mark.parametrize("bonus,penalty", [(True, 0.0), (False, 0.0), (True, 1.5)])
def test_step_part_recovers_the_per_step_term(bonus: bool, penalty: float) -> None:
    rew = FuzzyReward(PAPER, use_success_bonus=bonus, failure_penalty=penalty)
    for success, failed, steps in ((True, False, 18), (False, True, 3), (False, False, 9)):
        s = step(
            [41.0 if success else 12.0],
            [2.1],
            [30.0],
            [0.8],
            success=success,
            failed=failed,
            steps=steps,
        )
        total = float(rew(s)[0])
        part = rew.step_part(total, success, steps, 50, failed)
        assert part == pytest.approx(
            float(rew.at(s.depth, s.dz, s.f_max, s.m_max, 40.0)[0]), abs=1e-12
        )


def test_time_force_limits_beyond_float32_training_are_named() -> None:
    """ln(1e8) = 18.4207: max_force <= 30 + 18.4207 / 0.02 = 951.0 N, max_moment <= 1 +
    18.4207 / 0.5 = 37.84 Nm; the shipped limits (at most 30 Nm: weight exp(14.5)) pass."""
    from mddpg.rewards.accurate import limits_out_of_range

    assert limits_out_of_range(80.0, 5.0) is None and limits_out_of_range(951.0, 37.8) is None
    assert limits_out_of_range(100.0, 30.0) is None  # dual_peg_authors
    assert limits_out_of_range(952.0, 1.0) is not None
    key, why = limits_out_of_range(30.0, 60.0)
    assert key == "episode.max_moment"
    assert why == (
        "found 60 Nm: the time_force reward's weight there, exp(29.5), is beyond the 1e+08 "
        "training handles in float32; allowed with reward=time_force: max_force <= 951 N and "
        "max_moment <= 37.8 Nm (or reward=time / fuzzy)"
    )
    key, why = limits_out_of_range(1e5, 5.0)  # exp(1999.4) would overflow: taken in logs
    assert key == "episode.max_force" and why.startswith("found 100000 N: ")
