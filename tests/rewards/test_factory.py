"""The reward config group (mddpg.rewards.factory): schema, one-line errors, auto penalty."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mddpg.config import CONF_DIR, RULES_DIR
from mddpg.envs import StepData
from mddpg.rewards import (
    FuzzyReward,
    RewardConfigError,
    RewardGroup,
    TimeForceReward,
    TimeReward,
    make_reward,
    parse_reward_group,
)
from mddpg.schema import ConfigError

PAPER = RULES_DIR / "reward" / "paper.yaml"


def step(depth, dz, f, m, success=False, failed=False, steps=10) -> StepData:
    """One environment's step data."""
    one = lambda v, dt=float: np.array([v], dtype=dt)  # noqa: E731
    return StepData(
        depth=one(depth),
        dz=one(dz),
        f_max=one(f),
        m_max=one(m),
        success=one(success, bool),
        failed=one(failed, bool),
        steps=one(steps, int),
        k_max=50,
        goal_depth=40.0,
        executed=np.zeros((1, 6)),
        force=np.zeros((1, 3)),
        moment=np.zeros((1, 3)),
    )


def group(kind: str = "time", bonus: object = True, penalty: object = "auto") -> dict:
    return {"kind": kind, "success_bonus": bonus, "failure_penalty": penalty}


def error_of(cfg: object, **kwargs: object) -> str:
    with pytest.raises(RewardConfigError) as info:
        make_reward(cfg, source="conf/reward/x.yaml", **kwargs)  # type: ignore[arg-type]
    assert isinstance(info.value, ConfigError)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_make_reward_from_config() -> None:
    assert isinstance(make_reward(group("time", penalty=1.0)), TimeReward)
    assert isinstance(make_reward(group("time_force", penalty=1.0)), TimeForceReward)
    rew = make_reward(group("fuzzy", bonus=False, penalty=2), table=PAPER)
    assert isinstance(rew, FuzzyReward)
    assert rew.use_success_bonus is False and rew.failure_penalty == 2.0


def test_shipped_reward_groups_build_with_auto_penalties() -> None:
    import yaml

    expected = {"fuzzy": 20.0, "time": 20.0, "time_force": math.exp(7.0) / 0.05}
    for kind, penalty in expected.items():
        cfg = yaml.safe_load((CONF_DIR / "reward" / f"{kind}.yaml").read_text())
        assert cfg["failure_penalty"] == "auto"
        rew = make_reward(cfg, table=PAPER, gamma=0.95, max_force=150.0, max_moment=15.0)
        assert rew.name == kind and rew.use_success_bonus
        assert rew.failure_penalty == pytest.approx(penalty, rel=1e-12)


@pytest.mark.parametrize(
    ("cfg", "message"),
    [
        (
            group("fuzy"),
            "kind: found the text 'fuzy'; allowed: fuzzy | time | time_force "
            "(did you mean 'fuzzy'?)",
        ),
        (
            {**group(), "sucess_bonus": True},
            "sucess_bonus: unknown key; allowed: kind, success_bonus, failure_penalty "
            "(did you mean 'success_bonus'?)",
        ),
        ({"kind": "time", "success_bonus": True}, "failure_penalty: missing key"),
        (group(bonus=1), "success_bonus: found the number 1; allowed: true or false"),
        (
            group(penalty=-20.0),
            "failure_penalty: found the number -20.0; allowed: auto or a number >= 0 "
            "(a negative penalty pays for failing)",
        ),
        (
            group(penalty=math.nan),
            "failure_penalty: found the number nan; allowed: auto or a number >= 0",
        ),
        (
            group(penalty=math.inf),
            "failure_penalty: found the number inf; allowed: auto or a number >= 0",
        ),
        (
            group(penalty="aut"),
            "failure_penalty: found the text 'aut'; allowed: auto or a number >= 0 "
            "(did you mean 'auto'?)",
        ),
        (
            group(penalty=True),
            "failure_penalty: found the boolean true; allowed: auto or a number >= 0",
        ),
        (group("fuzzy"), "kind: found 'fuzzy' without a rule table"),
    ],
)
def test_reward_group_mistakes_are_one_line(cfg: dict, message: str) -> None:
    assert error_of(cfg, gamma=0.95) == f"conf/reward/x.yaml: {message}"


def test_the_group_can_be_checked_before_building() -> None:
    checked = parse_reward_group(group("time_force", penalty=3), source="conf/reward/x.yaml")
    assert isinstance(checked, RewardGroup) and checked.failure_penalty == 3.0
    assert make_reward(checked).failure_penalty == 3.0
    with pytest.raises(RewardConfigError, match=r"^conf/reward/x.yaml: kind: found the text 'f'"):
        parse_reward_group(group("f"), source="conf/reward/x.yaml")


def test_a_list_where_the_group_belongs() -> None:
    assert error_of(["time"]) == "conf/reward/x.yaml: found a list of 1; allowed: a mapping"


def test_nan_override_of_the_penalty_is_refused() -> None:
    from omegaconf import OmegaConf

    cfg = OmegaConf.create(group(penalty=1.0))
    cfg.merge_with_dotlist(["failure_penalty=.nan"])  # YAML's spelling; Hydra's is nan
    assert error_of(cfg).endswith(
        "failure_penalty: found the number nan; allowed: auto or a number >= 0"
    )


@pytest.mark.parametrize(
    ("gamma", "penalty"), [(0.9, 10.0), (0.95, 20.0), (0.99, 100.0), (0.5, 2.0)]
)
def test_auto_penalty_of_the_time_reward_follows_gamma(gamma: float, penalty: float) -> None:
    """Per-step time rewards are >= -1: auto = 1 / (1 - gamma). Catches: the penalty
    hard-coded at 20 whatever agent.gamma is."""
    rew = make_reward(group("time"), gamma=gamma)
    assert rew.failure_penalty == pytest.approx(penalty, rel=1e-12)
    assert rew.step_lower_bound() == -1.0


def test_auto_penalty_of_the_fuzzy_reward_is_the_tables_worst_output() -> None:
    """The reward set's smallest consequent -3 / 3 = -1 (paper and authors' tables): 10 at gamma
    0.9. Divided by -1.5 instead, the worst cell is -2: 20 at gamma 0.9."""
    for name in ("paper", "authors_code"):
        rew = make_reward(group("fuzzy"), table=RULES_DIR / "reward" / f"{name}.yaml", gamma=0.9)
        assert rew.step_lower_bound() == pytest.approx(-1.0, rel=1e-12)
        assert rew.failure_penalty == pytest.approx(10.0, rel=1e-12)
    import yaml

    table = yaml.safe_load(PAPER.read_text())
    table["sets"]["reward"]["divide_by"] = -1.5
    rew = make_reward(group("fuzzy"), table=table, gamma=0.9)
    assert rew.step_lower_bound() == pytest.approx(-2.0, rel=1e-12)
    assert rew.failure_penalty == pytest.approx(20.0, rel=1e-12)
    # no step of the table's reward is below the bound (a grid over the inputs' universes)
    g = np.meshgrid(*(np.linspace(0, hi, 9) for hi in (40.0, 3.0, 150.0, 15.0)))
    assert rew.at(*(x.ravel() for x in g), 40.0).min() >= -2.0 - 1e-12


@pytest.mark.parametrize(
    ("max_force", "max_moment", "bound"),
    [
        (150.0, 15.0, -math.exp(7.0)),  # dual_peg: the moment term, exp(0.5 * 14) = 1096.6
        (80.0, 5.0, -math.exp(2.0)),  # the robot's limits: exp(0.5 * 4) > exp(0.02 * 50)
        (230.0, 2.0, -math.exp(4.0)),  # the force term: exp(0.02 * 200) > exp(0.5 * 1)
    ],
)
def test_auto_penalty_of_the_time_force_reward_uses_the_task_limits(
    max_force: float, max_moment: float, bound: float
) -> None:
    rew = make_reward(group("time_force"), gamma=0.9, max_force=max_force, max_moment=max_moment)
    assert rew.step_lower_bound(max_force, max_moment) == pytest.approx(bound, rel=1e-12)
    assert rew.failure_penalty == pytest.approx(-bound / 0.1, rel=1e-12)
    # reached at depth 0 on the limit, never below it within the limits
    assert float(rew.at(0.0, 0.0, max_force, max_moment, 40.0)) == pytest.approx(bound, rel=1e-12)
    f, m = np.meshgrid(np.linspace(0, max_force, 31), np.linspace(0, max_moment, 31))
    assert rew.at(np.zeros(f.size), 0.0, f.ravel(), m.ravel(), 40.0).min() >= bound * (1 + 1e-12)


def test_a_number_sets_the_penalty_whatever_gamma() -> None:
    assert make_reward(group("time", penalty=5), gamma=0.5).failure_penalty == 5.0
    assert make_reward(group("time_force", penalty=0)).failure_penalty == 0.0  # no limits needed


def test_auto_needs_gamma_below_one_and_the_limits() -> None:
    assert error_of(group("time"), gamma=1.0) == (
        "conf/reward/x.yaml: failure_penalty: found auto with agent.gamma = 1.0; allowed: auto "
        "with 0 < gamma < 1 (1 / (1 - gamma) is infinite), or a number >= 0"
    )
    with pytest.raises(TypeError, match="needs gamma"):
        make_reward(group("time"))
    with pytest.raises(TypeError, match="needs max_force and max_moment"):
        make_reward(group("time_force"), gamma=0.95)


def test_rewards_have_no_import_cycle() -> None:
    """base.py (the shared shape) imports no concrete reward; the factory imports them all."""
    import ast
    import pathlib

    root = pathlib.Path(__file__).parents[2] / "mddpg" / "rewards"
    imports: dict[str, set[str]] = {}
    for path in root.glob("*.py"):
        names = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mddpg.rewards"):
                names.add(node.module.rsplit(".", 1)[-1])
        imports[path.stem] = names
    assert imports["base"] == set()
    assert imports["accurate"] == imports["fuzzy"] == {"base"}
    assert imports["factory"] == {"accurate", "base", "fuzzy"}


def test_a_safety_stop_costs_more_than_any_insertion_by_default() -> None:
    """With every step's reward negative, a safety stop ends the sum early: without the failure
    penalty tripping a limit at once would pay better than inserting. The auto penalty, 20 =
    1 / (1 - gamma) at gamma = 0.95, exceeds the discounted cost of any insertion (rewards >= -1
    per step)."""
    gamma = 0.95
    rew = make_reward(group("fuzzy"), table=PAPER, gamma=gamma)
    assert rew.failure_penalty == pytest.approx(20.0) == FuzzyReward(PAPER).failure_penalty
    stop = float(rew(step(1.0, 2.0, 160.0, 1.0, failed=True, steps=1))[0])
    last = float(rew(step(40.0, 2.0, 5.0, 0.1, success=True, steps=50))[0])
    slowest_success = sum(-(gamma**k) for k in range(49)) + gamma**49 * last
    assert stop < slowest_success
    no_penalty = FuzzyReward(PAPER, failure_penalty=0.0)
    assert (
        float(no_penalty(step(1.0, 2.0, 160.0, 1.0, failed=True, steps=1))[0]) > slowest_success
    )  # the perverse incentive the penalty removes
