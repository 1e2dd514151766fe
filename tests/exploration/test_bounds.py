"""The exploration table's schema: every mistake one line naming file, key, found, allowed."""

import math
import warnings

import pytest
from omegaconf import OmegaConf

from mddpg.exploration.bounds import (
    ExplorationBounds,
    ExplorationConfigError,
    ExplorationWarning,
    parse_bounds,
)
from mddpg.schema import ConfigError

SRC = "rules/exploration/paper.yaml"


def _error(table) -> str:
    with pytest.raises(ExplorationConfigError) as info:
        parse_bounds(table, SRC)
    assert isinstance(info.value, ConfigError)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_paper_table_parses(table):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the shipped table draws no warning
        b = parse_bounds(table, SRC)
    assert isinstance(b, ExplorationBounds)
    assert b.action_noise.theta == 0.15 and b.action_noise.dt == 0.01
    assert b.action_noise.sigma_init == 0.2 and b.param_noise.sigma_init == 0.15
    assert b.action_noise.sigma_rule == "centred" and b.param_noise.delta_rule == "prose"
    assert b.param_noise.factor == 1.01
    assert parse_bounds(b) is b


def test_an_omegaconf_table_with_an_override_parses(table):
    cfg = OmegaConf.create(table)
    cfg.merge_with_dotlist(["action_noise.sigma_rule=as_written", "param_noise.factor=1.02"])
    b = parse_bounds(cfg, SRC)
    assert b.action_noise.sigma_rule == "as_written" and b.param_noise.factor == 1.02


def test_typo_key_gets_suggestion(table):
    table["action_noise"]["sigma_mn"] = table["action_noise"].pop("sigma_min")
    msg = _error(table)
    assert msg.startswith(f"{SRC}: action_noise.sigma_mn: unknown key; allowed: theta, dt, ")
    assert msg.endswith("(did you mean 'sigma_min'?)")


def test_missing_key(table):
    del table["param_noise"]["epsilon"]
    assert _error(table) == f"{SRC}: param_noise.epsilon: missing key"


def test_unknown_section(table):
    table["action_nosie"] = table.pop("action_noise")
    assert "action_nosie: unknown key; allowed: action_noise, param_noise" in _error(table)
    assert "(did you mean 'action_noise'?)" in _error(table)


def test_a_list_where_a_mapping_belongs(table):
    table["param_noise"] = [1, 2]
    assert _error(table) == f"{SRC}: param_noise: found a list of 2; allowed: a mapping"
    assert _error([1]) == f"{SRC}: found a list of 1; allowed: a mapping"


@pytest.mark.parametrize(
    ("section", "key", "value", "hint"),
    [
        ("action_noise", "sigma_rule", "centered", "centred"),
        ("param_noise", "delta_rule", "pros", "prose"),
    ],
)
def test_bad_rule_choice(table, section, key, value, hint):
    table[section][key] = value
    msg = _error(table)
    assert msg.startswith(f"{SRC}: {section}.{key}: found the text '{value}'; allowed: ")
    assert msg.endswith(f"as_written (did you mean '{hint}'?)")


@pytest.mark.parametrize("section", ["action_noise", "param_noise"])
@pytest.mark.parametrize("key", ["sigma_init", "sigma_max"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_nan_and_inf_refused_with_the_key(table, section, key, value):
    table[section][key] = value
    assert _error(table) == (
        f"{SRC}: {section}.{key}: found the number {value}; allowed: a finite number"
    )


@pytest.mark.parametrize("key", ["theta", "dt", "b_sigma", "b_mu"])
def test_nan_in_every_action_noise_number(table, key):
    table["action_noise"][key] = math.nan
    assert f"action_noise.{key}: found the number nan; allowed: a finite number" in _error(table)


@pytest.mark.parametrize("key", ["factor", "target_distance", "update_rate", "epsilon"])
def test_nan_in_every_param_noise_number(table, key):
    table["param_noise"][key] = math.nan
    assert f"param_noise.{key}: found the number nan; allowed: a finite number" in _error(table)


def test_nan_given_as_an_override_is_refused(table):
    cfg = OmegaConf.create(table)
    cfg.merge_with_dotlist(["action_noise.theta=.nan"])  # YAML spelling; Hydra: nan
    assert "action_noise.theta: found the number nan; allowed: a finite number" in _error(cfg)


@pytest.mark.parametrize("value", [True, "0.1", None, [0.1]])
def test_wrong_types(table, value):
    table["action_noise"]["b_mu"] = value
    assert _error(table).startswith(f"{SRC}: action_noise.b_mu: found ")
    assert _error(table).endswith("allowed: a number")


def test_ou_time_step_zero_means_no_exploration(table):
    table["action_noise"]["dt"] = 0
    msg = _error(table)
    assert msg.startswith(f"{SRC}: action_noise.dt: found the number 0")
    assert "allowed: a number > 0" in msg and "no exploration" in msg


def test_ou_noise_that_diverges_is_refused(table):
    table["action_noise"]["theta"] = 200.0  # theta * dt = 2: |1 - theta dt| = 1
    msg = _error(table)
    assert msg.startswith(f"{SRC}: action_noise.theta: found theta 200.0 with dt 0.01")
    assert "(theta * dt = 2)" in msg and "allowed: theta * dt < 2" in msg and "diverges" in msg
    table["action_noise"]["theta"] = -0.5  # pushes away from the mean
    assert "action_noise.theta: found the number -0.5; allowed: a number >= 0" in _error(table)


def test_anti_correlated_ou_noise_is_accepted_with_a_warning(table):
    table["action_noise"]["theta"] = 150.0  # theta * dt = 1.5
    with pytest.warns(ExplorationWarning) as record:
        parse_bounds(table, SRC)
    (w,) = record
    assert str(w.message).startswith(f"{SRC}: action_noise.theta: theta * dt = 1.5 > 1")
    assert "changes sign from step to step" in str(w.message)


@pytest.mark.parametrize("section", ["action_noise", "param_noise"])
def test_sigma_bounds_must_be_ordered(table, section):
    init = table[section]["sigma_init"]
    table[section]["sigma_min"] = init * 2  # above sigma_init (and sigma_max for action noise)
    msg = _error(table)
    assert f"found sigma_min {init * 2}, sigma_init {init}" in msg
    assert msg.endswith("allowed: sigma_min <= sigma_init <= sigma_max")
    table[section]["sigma_min"] = 0.0
    assert f"{section}.sigma_min: found the number 0.0; allowed: a number > 0" in _error(table)


def test_sigma_init_above_sigma_max_names_sigma_init(table):
    table["action_noise"]["sigma_init"] = 0.5  # sigma_max 0.4
    msg = _error(table)
    assert msg.startswith(f"{SRC}: action_noise.sigma_init: found sigma_min 0.01, sigma_init 0.5")


def test_fixed_sigma_is_accepted_with_a_warning(table):
    table["param_noise"].update(sigma_min=0.15, sigma_max=0.15)
    with pytest.warns(ExplorationWarning, match=r"param_noise.sigma_max: sigma_min = sigma_max"):
        parse_bounds(table, SRC)


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("factor", 1.0, "allowed: a number > 1"),
        ("factor", 0.99, "allowed: a number > 1"),
        ("target_distance", 0.0, "allowed: a number > 0"),
        ("update_rate", 0.0, "allowed: a number > 0"),
        ("update_rate", 1.5, "allowed: a number <= 1"),
        ("epsilon", -0.01, "allowed: a number >= 0"),
    ],
)
def test_meaningless_param_noise_values(table, key, value, allowed):
    table["param_noise"][key] = value
    msg = _error(table)
    assert msg.startswith(f"{SRC}: param_noise.{key}: found the number {value}; {allowed}")


@pytest.mark.parametrize("key", ["b_sigma", "b_mu"])
def test_negative_feedback_bounds(table, key):
    table["action_noise"][key] = -0.01
    assert f"action_noise.{key}: found the number -0.01; allowed: a number >= 0" in _error(table)


def test_default_source_label_is_the_config_key(table):
    table["param_noise"]["factor"] = 1.0
    with pytest.raises(ExplorationConfigError, match=r"^exploration_rules: param_noise.factor"):
        parse_bounds(table)
