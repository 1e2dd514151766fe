import pytest

from mddpg.exploration.bounds import parse_bounds


def test_paper_table_parses(table):
    b = parse_bounds(table)
    assert b.action_noise.theta == 0.15 and b.action_noise.dt == 0.01
    assert b.action_noise.sigma_init == 0.2 and b.param_noise.sigma_init == 0.15
    assert b.action_noise.sigma_rule == "centred" and b.param_noise.delta_rule == "prose"
    assert b.param_noise.factor == 1.01


def test_typo_key_gets_suggestion(table):
    table["action_noise"]["sigma_mn"] = table["action_noise"].pop("sigma_min")
    with pytest.raises(
        ValueError, match=r"unknown key 'action_noise.sigma_mn'.*did you mean 'sigma_min'"
    ):
        parse_bounds(table)


def test_missing_key(table):
    del table["param_noise"]["epsilon"]
    with pytest.raises(ValueError, match=r"missing key 'param_noise.epsilon'"):
        parse_bounds(table)


def test_bad_rule_choice(table):
    table["action_noise"]["sigma_rule"] = "centered"
    with pytest.raises(ValueError, match=r"allowed: centred, as_written; did you mean 'centred'"):
        parse_bounds(table)


def test_bad_values(table):
    table["param_noise"]["sigma_min"] = 0.5  # above sigma_init 0.15
    with pytest.raises(ValueError, match="sigma_min <= sigma_init"):
        parse_bounds(table)
    table["param_noise"]["sigma_min"] = "small"
    with pytest.raises(ValueError, match="'param_noise.sigma_min' must be a finite number"):
        parse_bounds(table)


def test_unknown_section(table):
    table["action_nosie"] = table.pop("action_noise")
    with pytest.raises(ValueError, match="did you mean 'action_noise'"):
        parse_bounds(table)
