"""Every validation error of the loader, each with its message: source, key path, what was found,
what is allowed and the "did you mean" suggestion. A small fixture table is mutated per test."""

from __future__ import annotations

import copy
import math
import re
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from omegaconf import DictConfig, OmegaConf

from mddpg.fuzzy import NoRuleFiredError, RuleTableError, load_rule_system

# depth (3 terms) x speed (2 terms) grid -> 'first', which feeds a 2-input rule list with load
TINY: dict[str, Any] = {
    "description": "tiny test table",
    "variables": {
        "depth": {
            "unit": "mm",
            "universe": [0, 10],
            "terms": {
                "low": {"left_shoulder": [0, 5]},
                "mid": [0, 5, 10],
                "high": {"right_shoulder": [5, 10]},
            },
        },
        "speed": {"unit": "mm/s", "universe": [0, 1], "terms": {"even": ["slow", "fast"]}},
        "load": {"unit": "N", "universe": [0, 1], "terms": {"even": ["small", "large"]}},
        "first": {"universe": [-1, 1], "terms": {"even": ["neg", "pos"]}},
    },
    "sets": {
        "first": {
            "and": "product",
            "grid": {
                "rows": "depth",
                "cols": "speed",
                "values": [[-1, -0.5], [0, 0.5], [0.5, 1]],
            },
        },
        "final": {
            "and": "min",
            "divide_by": 2,
            "inputs": ["first", "load"],
            "rules": [
                {"if": {"first": "neg", "load": "small"}, "then": -2},
                {"if": {"first": "neg", "load": "large"}, "then": -1},
                {"if": {"first": "pos", "load": "small"}, "then": 1},
                {"if": {"first": "pos", "load": "large"}, "then": 2},
            ],
        },
    },
}
SRC = "tiny.yaml"


def table() -> dict[str, Any]:
    return copy.deepcopy(TINY)


def error_of(t: Any) -> RuleTableError:
    with pytest.raises(RuleTableError) as info:
        load_rule_system(t, name=SRC)
    assert isinstance(info.value, ValueError)
    return info.value


def check(err: RuleTableError, key: str, *parts: str) -> None:
    """The message is '<source>: <key>: ...' and contains every part."""
    msg = str(err)
    assert err.source == SRC
    assert err.key == key, msg
    assert msg.startswith(f"{SRC}: {key}: "), msg
    for part in parts:
        assert part in msg, f"{part!r} not in {msg!r}"


# ---------------------------------------------------------------------- the fixture itself
def test_fixture_table_loads_and_evaluates() -> None:
    system = load_rule_system(table(), name=SRC)
    assert system.inputs == ("depth", "speed", "load")
    assert system.output == "final"
    assert list(system.sets) == ["first", "final"]
    # depth 5 (mid), speed 1 (fast) -> first 0.5 -> neg 0.25, pos 0.75; load 0 (small):
    # min AND: weights 0.25 (-2) and 0.75 (1) -> 0.25 / 1 / 2
    out = system.evaluate_all({"depth": 5.0, "speed": 1.0, "load": 0.0})
    assert float(out["first"]) == 0.5
    assert float(out["final"]) == pytest.approx(0.125, abs=1e-15)


def test_omegaconf_dictconfig_table() -> None:
    cfg = OmegaConf.create(table())
    assert isinstance(cfg, DictConfig)
    system = load_rule_system(cfg)
    plain = load_rule_system(table())
    x = {"depth": np.linspace(-1, 11, 13), "speed": 0.3, "load": 0.9}
    np.testing.assert_array_equal(system.evaluate(x), plain.evaluate(x))
    # overrides the way Hydra applies them (dotted keys with list indices)
    OmegaConf.update(cfg, "sets.first.grid.values.2.1", -1)
    OmegaConf.update(cfg, "sets.final.and", "product")
    changed = load_rule_system(cfg)
    out = changed.evaluate_all({"depth": 10.0, "speed": 1.0, "load": 0.0})
    assert float(out["first"]) == -1
    assert changed.sets["final"].and_op == "product"
    # a bad DictConfig is reported like a bad dict
    cfg.sets.first["and"] = "prod"
    with pytest.raises(RuleTableError, match="did you mean 'product'"):
        load_rule_system(cfg)


def test_paper_table_through_omegaconf_load(tmp_path: Path) -> None:
    cfg = OmegaConf.load(Path(__file__).resolve().parents[2] / "rules/reward/paper.yaml")
    system = load_rule_system(cfg)
    assert system.n_rules == 75
    assert system.source == "<mapping>"


# ---------------------------------------------------------------------- names
def test_unknown_input_in_grid_rows() -> None:
    t = table()
    t["sets"]["first"]["grid"]["rows"] = "dpeth"
    check(
        error_of(t),
        "sets.first.grid.rows",
        "unknown input 'dpeth'",
        "allowed: depth, speed, load, first",
        "(did you mean 'depth'?)",
    )


def test_unknown_input_in_grid_cols() -> None:
    t = table()
    t["sets"]["first"]["grid"]["cols"] = "sped"
    check(error_of(t), "sets.first.grid.cols", "unknown input 'sped'", "did you mean 'speed'?")


def test_unknown_input_in_rule_list_inputs() -> None:
    t = table()
    t["sets"]["final"]["inputs"] = ["first", "laod"]
    check(error_of(t), "sets.final.inputs[1]", "unknown input 'laod'", "did you mean 'load'?")


def test_unknown_term_in_row_terms() -> None:
    t = table()
    t["sets"]["first"]["grid"]["row_terms"] = ["low", "mid", "hihg"]
    check(
        error_of(t),
        "sets.first.grid.row_terms[2]",
        "unknown term of 'depth' 'hihg'",
        "allowed: low, mid, high",
        "did you mean 'high'?",
    )


def test_term_listed_twice_in_col_terms() -> None:
    t = table()
    t["sets"]["first"]["grid"]["col_terms"] = ["slow", "slow"]
    check(error_of(t), "sets.first.grid.col_terms", "term 'slow' is listed twice")


def test_unknown_term_in_a_rule() -> None:
    t = table()
    t["sets"]["final"]["rules"][1]["if"]["load"] = "larg"
    check(
        error_of(t),
        "sets.final.rules[1].if.load",
        "unknown term of 'load' 'larg'",
        "allowed: small, large",
        "did you mean 'large'?",
    )


def test_unknown_input_in_a_rule() -> None:
    t = table()
    rule = t["sets"]["final"]["rules"][2]
    rule["if"]["lod"] = rule["if"].pop("load")
    check(
        error_of(t),
        "sets.final.rules[2].if.lod",
        "unknown key",
        "allowed: first, load",
        "did you mean 'load'?",
    )


def test_rule_missing_a_condition() -> None:
    t = table()
    del t["sets"]["final"]["rules"][0]["if"]["load"]
    check(error_of(t), "sets.final.rules[0].if.load", "missing key")


# ---------------------------------------------------------------------- completeness
def test_empty_cell_in_a_complete_grid() -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"][1][0] = None
    check(
        error_of(t),
        "sets.first.grid.values[1][0] (depth=mid, speed=slow)",
        "empty cell in a complete grid",
        "partial: true",
    )


def test_grid_missing_a_row_term() -> None:
    t = table()
    grid = t["sets"]["first"]["grid"]
    grid["row_terms"] = ["low", "mid"]
    grid["values"] = grid["values"][:2]
    check(
        error_of(t),
        "sets.first.grid.row_terms",
        "incomplete grid: no row for term(s) high of 'depth'",
        "partial: true",
    )


def test_partial_grid_no_rule_fires_error_by_default() -> None:
    t = table()
    t["sets"]["first"]["partial"] = True
    t["sets"]["first"]["grid"]["values"][2] = [None, None]  # no rule for depth 'high'
    system = load_rule_system(t, name=SRC)
    assert system.sets["first"].n_rules == 4
    assert system.sets["first"].no_rule_fires is None
    ok = system.evaluate_all({"depth": 5.0, "speed": 0.0, "load": 0.0})
    assert float(ok["first"]) == 0.0  # only 'mid' is active: cell (mid, slow) = 0
    for depth in (10.0, np.array([1.0, 10.0])):
        with pytest.raises(NoRuleFiredError, match="rule set 'first': no rule fires") as info:
            system.evaluate({"depth": depth, "speed": 0.0, "load": 0.0})
        assert "no_rule_fires" in str(info.value)
        assert isinstance(info.value, ValueError)


def test_partial_grid_no_rule_fires_value() -> None:
    t = table()
    t["sets"]["first"]["partial"] = True
    t["sets"]["first"]["no_rule_fires"] = 0.25
    t["sets"]["first"]["grid"]["values"][2] = [None, None]
    system = load_rule_system(t, name=SRC)
    assert system.sets["first"].no_rule_fires == 0.25
    out = system.evaluate_all({"depth": np.array([10.0, 5.0]), "speed": 0.0, "load": 0.0})
    np.testing.assert_array_equal(out["first"], [0.25, 0.0])
    scalar = system.evaluate_all({"depth": 10.0, "speed": 0.0, "load": 0.0})
    assert float(scalar["first"]) == 0.25
    # 7.5: mid 0.5 (a rule) and high 0.5 (none): the average over the rules that exist
    assert float(system.evaluate_all({"depth": 7.5, "speed": 1.0, "load": 0.0})["first"]) == 0.5


def test_no_rule_fires_not_a_number() -> None:
    t = table()
    t["sets"]["first"]["no_rule_fires"] = "zero"
    check(
        error_of(t),
        "sets.first.no_rule_fires",
        "found the text 'zero'; allowed: error | a finite number",
    )


def test_partial_grid_with_no_rules_at_all() -> None:
    t = table()
    t["sets"]["first"]["partial"] = True
    t["sets"]["first"]["grid"]["values"] = [[None, None]] * 3
    check(error_of(t), "sets.first.grid.values", "the grid has no rules")


def test_partial_not_a_boolean() -> None:
    t = table()
    t["sets"]["first"]["partial"] = "yes"
    check(error_of(t), "sets.first.partial", "found the text 'yes'; allowed: true or false")


def test_duplicate_rule() -> None:
    t = table()
    t["sets"]["final"]["rules"].append({"if": {"first": "neg", "load": "large"}, "then": -1})
    check(
        error_of(t),
        "sets.final.rules[4]",
        "duplicate rule: same conditions as rules[1] (then -1 vs -1)",
    )


def test_conflicting_rules() -> None:
    t = table()
    t["sets"]["final"]["rules"].append({"if": {"first": "pos", "load": "small"}, "then": 1.5})
    check(
        error_of(t),
        "sets.final.rules[4]",
        "conflicting rules: same conditions as rules[2] (then 1 vs 1.5)",
    )


def test_incomplete_rule_list() -> None:
    t = table()
    del t["sets"]["final"]["rules"][3]
    check(
        error_of(t),
        "sets.final.rules",
        "incomplete rule list: 3 of 4 combinations",
        "no rule for {first: pos, load: large}",
        "partial: true",
    )
    t["sets"]["final"]["partial"] = True
    system = load_rule_system(t, name=SRC)
    assert system.sets["final"].n_rules == 3


# ---------------------------------------------------------------------- memberships, universes
def test_breakpoints_out_of_order() -> None:
    t = table()
    t["variables"]["depth"]["terms"]["mid"] = [0, 6, 5]
    check(
        error_of(t),
        "variables.depth.terms.mid",
        "breakpoints out of order: found [0, 6, 5]",
        "allowed: breakpoints that do not decrease (a <= b <= c)",
    )


def test_shoulder_breakpoints_out_of_order() -> None:
    t = table()
    t["variables"]["depth"]["terms"]["low"] = {"left_shoulder": [5, 0]}
    check(error_of(t), "variables.depth.terms.low.left_shoulder", "breakpoints out of order")


def test_wrong_number_of_breakpoints() -> None:
    t = table()
    t["variables"]["depth"]["terms"]["high"] = {"right_shoulder": [5, 8, 10]}
    check(
        error_of(t),
        "variables.depth.terms.high.right_shoulder",
        "found a list of 3; allowed: [a, b] (finite numbers)",
    )
    t["variables"]["depth"]["terms"]["high"] = [5, 10]
    check(
        error_of(t),
        "variables.depth.terms.high",
        "found a list of 2; allowed: a triangle [a, b, c], a trapezoid [a, b, c, d]",
    )


def test_unknown_shape_key() -> None:
    t = table()
    t["variables"]["depth"]["terms"]["low"] = {"left_shoulde": [0, 5]}
    check(
        error_of(t),
        "variables.depth.terms.low.left_shoulde",
        "unknown key",
        "did you mean 'left_shoulder'?",
    )


def test_terms_leave_a_gap() -> None:
    t = table()
    t["variables"]["depth"]["terms"] = {
        "low": {"left_shoulder": [0, 3]},
        "mid": [4, 5, 6],
        "high": {"right_shoulder": [5, 10]},
    }
    err = error_of(t)
    check(err, "variables.depth.terms", "of the universe [0, 10] uncovered", "widen a term")
    assert re.search(r"leave (x = 3|\(3, 4\))", str(err)), str(err)


def test_terms_leave_a_single_point() -> None:
    t = table()
    t["variables"]["depth"]["terms"] = {
        "low": {"left_shoulder": [0, 5]},
        "high": {"right_shoulder": [5, 10]},
    }
    check(error_of(t), "variables.depth.terms", "the terms leave x = 5 of the universe [0, 10]")


def test_terms_leave_the_end_of_the_universe() -> None:
    t = table()
    t["variables"]["depth"]["terms"]["high"] = [5, 10, 10]  # fine: a vertical edge at 10
    load_rule_system(t)
    t["variables"]["depth"]["universe"] = [0, 12]
    check(error_of(t), "variables.depth.terms", "of the universe [0, 12] uncovered")


def test_universe_high_below_low() -> None:
    t = table()
    t["variables"]["depth"]["universe"] = [10, 0]
    check(
        error_of(t),
        "variables.depth.universe",
        "found [10, 0]; allowed: [low, high] with low < high",
    )


def test_universe_not_a_pair() -> None:
    t = table()
    t["variables"]["depth"]["universe"] = [0, 5, 10]
    check(error_of(t), "variables.depth.universe", "found a list of 3; allowed: [low, high]")
    t["variables"]["depth"]["universe"] = [0, "ten"]
    check(
        error_of(t), "variables.depth.universe[1]", "found the text 'ten'; allowed: a finite number"
    )


def test_set_output_outside_its_variable_universe() -> None:
    t = table()
    t["variables"]["first"]["universe"] = [-0.5, 1]
    check(
        error_of(t),
        "variables.first.universe",
        "set 'first' outputs values in [-1, 1]",
        "outside the universe [-0.5, 1]",
    )
    # the same consequents scaled into the universe are fine
    t["sets"]["first"]["scale"] = 0.5
    assert load_rule_system(t).sets["first"].output_range == (-0.5, 0.5)


# ---------------------------------------------------------------------- consequents, grids
@pytest.mark.parametrize(
    ("value", "found"),
    [("abc", "the text 'abc'"), (True, "the boolean true"), ([1], "a list of 1")],
)
def test_grid_consequent_not_a_number(value: object, found: str) -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"][0][1] = value
    check(
        error_of(t),
        "sets.first.grid.values[0][1] (depth=low, speed=fast)",
        f"found {found}; allowed: a finite number",
    )


def test_rule_consequent_not_a_number() -> None:
    t = table()
    t["sets"]["final"]["rules"][0]["then"] = "abc"
    check(error_of(t), "sets.final.rules[0].then", "found the text 'abc'; allowed: a finite number")
    t["sets"]["final"]["rules"][0]["then"] = float("nan")
    check(error_of(t), "sets.final.rules[0].then", "found the number nan; allowed: a finite number")


def test_grid_with_wrong_number_of_rows() -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"].pop()
    check(
        error_of(t),
        "sets.first.grid.values",
        "found a list of 2; allowed: a list of 3 rows, one per term of 'depth' (low, mid, high)",
    )


def test_grid_row_with_wrong_length() -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"][1] = [0, 0.5, 1]
    check(
        error_of(t),
        "sets.first.grid.values[1]",
        "found a list of 3 in row 'mid'; allowed: 2 values, one per term of 'speed' (slow, fast)",
    )


def test_grid_rows_and_cols_the_same() -> None:
    t = table()
    t["sets"]["first"]["grid"]["cols"] = "depth"
    check(error_of(t), "sets.first.grid.cols", "rows and cols both name 'depth'")


def test_grid_and_rules_together_or_neither() -> None:
    t = table()
    t["sets"]["first"]["rules"] = t["sets"]["final"]["rules"]
    check(error_of(t), "sets.first", "give either 'grid'")
    del t["sets"]["first"]["rules"], t["sets"]["first"]["grid"]
    check(error_of(t), "sets.first", "give either 'grid'")


def test_rule_list_without_inputs() -> None:
    t = table()
    del t["sets"]["final"]["inputs"]
    check(error_of(t), "sets.final.inputs", "missing key")


# ---------------------------------------------------------------------- cascade
def test_cascade_cycle() -> None:
    t = table()
    t["variables"]["final"] = {"universe": [-1, 1], "terms": {"even": ["lo", "hi"]}}
    t["sets"]["first"]["grid"]["cols"] = "final"  # first <- final <- first
    t["sets"]["first"]["grid"]["values"] = [[-1, -0.5], [0, 0.5], [0.5, 1]]
    t["output"] = "final"
    check(
        error_of(t),
        "sets.first",
        "cascade cycle: first -> final -> first",
        "cannot depend on its own output",
    )


def test_set_taking_its_own_output() -> None:
    t = table()
    t["sets"]["final"]["inputs"] = ["first", "load"]
    t["sets"]["first"]["grid"]["cols"] = "first"
    check(error_of(t), "sets.first.grid.cols", "set 'first' cannot take its own output")


def test_output_not_a_set() -> None:
    t = table()
    t["output"] = "fianl"
    check(error_of(t), "output", "unknown set 'fianl'", "allowed: first, final", "'final'?")


def test_several_final_sets_need_an_output() -> None:
    t = table()
    t["sets"]["other"] = copy.deepcopy(t["sets"]["first"])
    check(error_of(t), "output", "several sets feed no other set (final, other)")
    t["output"] = "other"
    assert load_rule_system(t).output == "other"


# ---------------------------------------------------------------------- operators and keys
def test_unknown_and_operator() -> None:
    t = table()
    t["sets"]["first"]["and"] = "prod"
    check(
        error_of(t),
        "sets.first.and",
        "unknown AND operator 'prod'",
        "allowed: product, min",
        "(did you mean 'product'?)",
    )


def test_scale_and_divide_by_together() -> None:
    t = table()
    t["sets"]["final"]["scale"] = 0.5
    check(error_of(t), "sets.final", "give 'scale' or 'divide_by', not both")


def test_divide_by_zero() -> None:
    t = table()
    t["sets"]["final"]["divide_by"] = 0
    check(error_of(t), "sets.final.divide_by", "found the number 0; allowed: a nonzero number")


def test_unknown_top_level_key() -> None:
    t = table()
    t["sett"] = t.pop("sets")
    check(
        error_of(t),
        "sett",
        "unknown key",
        "allowed: description, source, options, output, variables, sets",
        "did you mean 'sets'?",
    )


def test_missing_top_level_key() -> None:
    t = table()
    del t["variables"]
    err = error_of(t)
    assert str(err) == f"{SRC}: variables: missing key"


def test_unknown_set_key() -> None:
    t = table()
    t["sets"]["final"]["scael"] = 2
    check(error_of(t), "sets.final.scael", "unknown key", "did you mean 'scale'?")


def test_unknown_grid_key() -> None:
    t = table()
    t["sets"]["first"]["grid"]["row"] = "depth"
    check(error_of(t), "sets.first.grid.row", "unknown key", "did you mean 'rows'?")


def test_unknown_variable_key() -> None:
    t = table()
    t["variables"]["depth"]["univrse"] = t["variables"]["depth"].pop("universe")
    check(
        error_of(t),
        "variables.depth.univrse",
        "unknown key",
        "allowed: unit, universe, terms, description",
        "did you mean 'universe'?",
    )


def test_unknown_option() -> None:
    t = table()
    t["options"] = {"out_of_range": "clip"}
    check(
        error_of(t),
        "options.out_of_range",
        "unknown option 'clip'",
        "allowed: clamp, raise",
        "did you mean 'clamp'?",
    )
    t["options"] = {"out_of_rnage": "clamp"}
    check(error_of(t), "options.out_of_rnage", "did you mean 'out_of_range'?")


def test_even_terms_errors() -> None:
    t = table()
    t["variables"]["speed"]["terms"] = {"even": ["only"]}
    check(
        error_of(t),
        "variables.speed.terms.even",
        "found a list of 1; allowed: a list of 2 or more term names",
    )
    t["variables"]["speed"]["terms"] = {"even": ["slow", "slow"]}
    check(error_of(t), "variables.speed.terms.even", "term 'slow' is listed twice")
    t["variables"]["speed"]["terms"] = {"even": ["slow", "fast"], "shoulders": "no"}
    check(
        error_of(t),
        "variables.speed.terms.shoulders",
        "found the text 'no'; allowed: true or false",
    )


def test_term_name_not_text() -> None:
    """YAML reads an unquoted ``no`` as false: the message says to quote it."""
    t = table()
    t["variables"]["load"]["terms"] = {"even": ["small", False]}
    check(error_of(t), "variables.load.terms.even", "found the boolean false", "quote names")


# ---------------------------------------------------------------------- files
def test_yaml_that_does_not_parse(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("variables: [unclosed\nsets: {a: 1\n")
    with pytest.raises(RuleTableError) as info:
        load_rule_system(path)
    assert str(info.value).startswith(f"{path}, line 2: YAML syntax error"), str(info.value)


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(RuleTableError, match="nope.yaml': no such file"):
        load_rule_system(path)


def test_file_whose_top_is_not_a_mapping(tmp_path: Path) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(RuleTableError, match="list.yaml: found a list of 2; allowed: a mapping"):
        load_rule_system(path)


def test_errors_from_a_file_name_the_file(tmp_path: Path) -> None:
    t = table()
    t["sets"]["first"]["and"] = "mni"
    path = tmp_path / "table.yaml"
    path.write_text(yaml.safe_dump(t, sort_keys=False))
    with pytest.raises(RuleTableError) as info:
        load_rule_system(path)
    assert str(info.value).startswith(f"{path}: sets.first.and: unknown AND operator 'mni'")
    assert "did you mean 'min'?" in str(info.value)
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(table(), sort_keys=False))
    system = load_rule_system(good)
    assert system.source == str(good)
    assert float(system.evaluate({"depth": 5.0, "speed": 1.0, "load": 0.0})) == pytest.approx(0.125)


def test_unused_variable() -> None:
    t = table()
    t["variables"]["spare"] = {"universe": [0, 1], "terms": {"even": ["lo", "hi"]}}
    check(error_of(t), "variables.spare", "not used by any set")


def test_a_term_named_even_is_a_term() -> None:
    two = {"universe": [0, 1], "terms": {"even": [0, 0, 1], "odd": [0, 1, 1]}}
    t = {
        "variables": {"x": two, "y": copy.deepcopy(two)},
        "sets": {"s": {"grid": {"rows": "x", "cols": "y", "values": [[0, 1], [2, 3]]}}},
    }
    system = load_rule_system(t, name="tiny.yaml")
    assert system.variables["x"].term_names == ("even", "odd")
    assert float(system.evaluate({"x": 1.0, "y": 0.0})) == 2.0  # x odd, y even


def test_boolean_inputs_are_rejected() -> None:
    system = load_rule_system(table(), name="tiny.yaml")
    values = {n: 0.5 for n in system.inputs}
    values[system.inputs[0]] = np.array([True, False])
    with pytest.raises(ValueError, match="must be numbers, found an array of bool"):
        system.evaluate(values)


# ---------------------------------------------------------------------- one error format
def test_rule_table_error_is_the_project_config_error() -> None:
    from mddpg import schema
    from mddpg.fuzzy import errors

    err = error_of({"variables": {}, "sets": {}})
    assert isinstance(err, schema.ConfigError)
    assert (err.source, err.key) == (SRC, "variables")
    assert str(err) == f"{SRC}: variables: {err.detail}"
    # the "did you mean" helpers are the schema's (rewards/base.py imports them from here)
    assert errors.did_you_mean is schema.did_you_mean
    assert errors.allowed_list is schema.allowed_list


# ---------------------------------------------------------------------- NaN and inf everywhere
NAN, INF = float("nan"), float("inf")
# (dotted key as Hydra writes an override, key path in the message); every numeric field
NUMERIC_FIELDS = [
    ("variables.depth.universe.0", "variables.depth.universe[0]"),
    ("variables.depth.universe.1", "variables.depth.universe[1]"),
    ("variables.depth.terms.mid.1", "variables.depth.terms.mid[1]"),
    ("variables.depth.terms.low.left_shoulder.1", "variables.depth.terms.low.left_shoulder[1]"),
    ("sets.first.grid.values.1.0", "sets.first.grid.values[1][0] (depth=mid, speed=slow)"),
    ("sets.final.rules.2.then", "sets.final.rules[2].then"),
    ("sets.first.scale", "sets.first.scale"),
    ("sets.first.no_rule_fires", "sets.first.no_rule_fires"),
]


@pytest.mark.parametrize("bad", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize(("override", "key"), NUMERIC_FIELDS, ids=[k for k, _ in NUMERIC_FIELDS])
def test_non_finite_numbers_are_refused_in_every_field(override: str, key: str, bad: float) -> None:
    """In the mapping and as a Hydra override (OmegaConf parses ``=nan`` to a float)."""
    cfg = OmegaConf.create(table())
    OmegaConf.update(cfg, override, bad)
    err = error_of(cfg)
    check(err, key, f"found the number {bad}", "allowed: ")
    assert "finite number" in str(err)


@pytest.mark.parametrize("bad", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
def test_non_finite_divide_by_and_curve_parameters(bad: float) -> None:
    t = table()
    t["sets"]["final"]["divide_by"] = bad
    check(error_of(t), "sets.final.divide_by", f"found the number {bad}; allowed: a finite number")
    t = table()
    t["variables"]["depth"]["terms"]["mid"] = {"gauss": [5, bad]}
    check(error_of(t), "variables.depth.terms.mid.gauss[1]", f"found the number {bad}")


def test_nan_and_inf_written_in_a_yaml_file(tmp_path: Path) -> None:
    text = yaml.safe_dump(table(), sort_keys=False).replace("divide_by: 2", "divide_by: .nan")
    path = tmp_path / "nan.yaml"
    path.write_text(text)
    with pytest.raises(RuleTableError) as info:
        load_rule_system(path)
    assert (
        str(info.value)
        == f"{path}: sets.final.divide_by: found the number nan; allowed: a finite number"
    )
    path.write_text(text.replace("divide_by: .nan", "divide_by: -.inf"))
    with pytest.raises(RuleTableError, match="found the number -inf; allowed: a finite number"):
        load_rule_system(path)


# ---------------------------------------------------------------------- meaningless numbers
def test_scale_zero_is_a_constant_output() -> None:
    t = table()
    t["sets"]["first"]["scale"] = 0
    check(
        error_of(t),
        "sets.first.scale",
        "found the number 0",
        "every output of the set would be 0 whatever the inputs (a constant reward)",
        "allowed: a nonzero number",
    )
    t["sets"]["first"]["scale"] = 0.0
    check(error_of(t), "sets.first.scale", "constant reward")


def one_set(values: list[list[float]], **options: Any) -> dict[str, Any]:
    """A one-set table: 'depth' x 'speed' of the fixture, the given 3 x 2 grid."""
    t = table()
    variables = {k: t["variables"][k] for k in ("depth", "speed")}
    grid = {"rows": "depth", "cols": "speed", "values": values}
    return {"variables": variables, "sets": {"s": {"grid": grid, **options}}}


def test_divide_by_so_large_that_the_outputs_underflow() -> None:
    values = [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]
    check(
        error_of(one_set(values, divide_by=1e308)),
        "sets.s.divide_by",
        "found a scale of 1e-308",
        "below 2.23e-308 (the smallest normal float)",
        "constant reward",
    )
    check(error_of(one_set(values, scale=1e-310)), "sets.s.scale", "the smallest normal float")
    # a small scale that keeps the outputs normal floats is fine
    system = load_rule_system(one_set(values, scale=1e-300))
    assert system.evaluate_point({"depth": 10.0, "speed": 1.0}) == pytest.approx(6e-301)


def test_divide_by_so_small_that_its_inverse_overflows() -> None:
    check(
        error_of(one_set([[1, 2], [3, 4], [5, 6]], divide_by=1e-320)),
        "sets.s.divide_by",
        "found 1e-320, whose inverse overflows",
        "allowed: |divide_by| above 5.56e-309",
    )


def test_consequents_whose_weighted_sum_overflows() -> None:
    big = [[1e308, 1e308], [1, 1], [1, 1]]
    check(
        error_of(one_set(big)),
        "sets.s.grid.values[0][0] (depth=low, speed=slow)",
        "found 1e+308",
        "magnitudes sum to more than 1.8e+308",
        "allowed: consequents whose magnitudes sum below 1.8e+308",
    )
    t = table()
    t["sets"]["final"]["rules"][3]["then"] = -1.5e308
    t["sets"]["final"]["rules"][0]["then"] = -1e308
    check(error_of(t), "sets.final.rules[3].then", "found -1.5e+308", "overflows to inf")


def test_scale_that_makes_the_weighted_sum_overflow() -> None:
    values = [[1e300, 2e300], [3e300, 4e300], [5e300, 6e300]]  # sum 2.1e301
    check(
        error_of(one_set(values, scale=1e8)),
        "sets.s.scale",
        "found a scale of 100000000",
        "(up to 2.1e+301) it overflows to inf",
        "allowed: |scale| below 8.56e+06",
    )


@pytest.mark.parametrize("and_op", ["product", "min"])
def test_consequents_just_inside_the_bound_evaluate_to_finite_values(and_op: str) -> None:
    """The bound is the real one: consequents summing to 0.9 of the largest float, scaled by
    just under the allowed factor, give finite outputs on both paths."""
    c = 0.15 * sys.float_info.max  # six cells: the magnitudes sum to 0.9 of the largest float
    system = load_rule_system(one_set([[c, -c], [c, c], [-c, c]], scale=1.1, **{"and": and_op}))
    xs = {"depth": np.linspace(0, 10, 101), "speed": np.linspace(0, 1, 101)[::-1]}
    out = system.evaluate(xs)
    assert np.all(np.isfinite(out))
    for d, s in zip(xs["depth"], xs["speed"], strict=True):
        assert math.isfinite(system.evaluate_point({"depth": float(d), "speed": float(s)}))
    assert float(np.abs(out).max()) == pytest.approx(1.1 * c, rel=1e-12)


def test_universe_whose_width_overflows() -> None:
    t = table()
    t["variables"]["depth"]["universe"] = [-1e308, 1e308]
    check(error_of(t), "variables.depth.universe", "found [-1e+308, 1e+308], whose width overflows")


def test_universe_of_zero_width() -> None:
    t = table()
    t["variables"]["speed"]["universe"] = [1, 1]
    check(
        error_of(t),
        "variables.speed.universe",
        "found [1, 1]; allowed: [low, high] with low < high",
    )


@pytest.mark.parametrize(
    ("shape", "found"),
    [
        ([20, 30, 40], "found triangle [20, 30, 40]"),
        ([10, 20, 30], "found triangle [10, 20, 30]"),  # touches the universe at a foot only
        ({"right_shoulder": [10, 12]}, "found right shoulder (0 up to 10, 1 from 12)"),
        ({"left_shoulder": [-5, 0]}, "found left shoulder (1 up to -5, 0 from 0)"),
        ({"gauss": [1000, 1]}, "found gauss (mean 1000, sigma 1)"),  # exp underflows to 0
        ({"smf": [10, 20]}, "found smf (foot 10, ceiling 20)"),
        ({"pimf": [-9, -5, -3, 0]}, "found pimf (a -9, b -5, c -3, d 0)"),
    ],
)
def test_a_term_entirely_outside_its_universe(shape: object, found: str) -> None:
    t = table()
    t["variables"]["depth"]["terms"]["extra"] = shape
    check(
        error_of(t),
        "variables.depth.terms.extra",
        found,
        "which is 0 on the whole universe [0, 10] (no rule with it can fire)",
        "allowed: a term above 0 somewhere in the universe",
    )


def test_a_term_peaking_outside_its_universe_warns() -> None:
    from mddpg.fuzzy.errors import RuleTableWarning

    t = table()
    t["variables"]["depth"]["terms"]["high"] = [5, 15, 25]
    with pytest.warns(RuleTableWarning) as record:
        system = load_rule_system(t, name=SRC)
    (warning,) = record
    assert warning.filename == __file__  # it points at the caller of load_rule_system
    assert str(warning.message) == (
        f"{SRC}: variables.depth.terms.high: triangle [5, 15, 25] peaks at 15, outside the "
        "universe [0, 10]: inside it the membership reaches only 0.5 (at 10); move the peak "
        "inside if that is not meant"
    )
    assert system.variables["depth"].terms["high"].scalar(10.0) == 0.5


def test_tables_that_mean_what_they_say_do_not_warn() -> None:
    from ._oracle import AUTHORS, PAPER

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_rule_system(table(), name=SRC)
        load_rule_system(PAPER)
        load_rule_system(AUTHORS)


def test_a_set_whose_consequents_are_all_equal_warns() -> None:
    from mddpg.fuzzy.errors import RuleTableWarning

    with pytest.warns(
        RuleTableWarning,
        match=r"tiny.yaml: sets.s: every consequent is 2: the set's output is 1 whatever",
    ):
        system = load_rule_system(one_set([[2, 2], [2, 2], [2, 2]], scale=0.5), name=SRC)
    assert system.evaluate_point({"depth": 3.0, "speed": 0.2}) == 1.0


# ---------------------------------------------------------------------- curve terms
@pytest.mark.parametrize(
    ("shape", "key", "message"),
    [
        ({"gauss": [5, 0]}, "gauss", "found sigma = 0; allowed: sigma >= 1.05e-154 (> 0)"),
        ({"gauss": [5, -1]}, "gauss", "found sigma = -1; allowed: sigma >= 1.05e-154 (> 0)"),
        ({"gauss": [5, 1e-170]}, "gauss", "found sigma = 1e-170; allowed: sigma >= 1.05e-154"),
        ({"gauss": [5]}, "gauss", "found a list of 1; allowed: [mean, sigma] (finite numbers)"),
        ({"gauss": [5, "wide"]}, "gauss[1]", "found the text 'wide'; allowed: a finite number"),
        (
            {"gauss2": [6, 1, 4, 1]},
            "gauss2",
            "found mean1 = 6 > mean2 = 4; allowed: mean1 <= mean2",
        ),
        (
            {"gauss2": [4, 1, 6, 0]},
            "gauss2",
            "found sigma1 = 1, sigma2 = 0; allowed: sigma1 and sigma2 >= 1.05e-154 (> 0)",
        ),
        ({"gbell": [0, 2, 5]}, "gbell", "found width = 0, slope = 2; allowed: both > 0"),
        ({"gbell": [1, -2, 5]}, "gbell", "found width = 1, slope = -2; allowed: both > 0"),
        ({"sigmoid": [5, 0]}, "sigmoid", "found slope = 0 (a constant 0.5)"),
        ({"smf": [6, 6]}, "smf", "found [6, 6]; allowed: foot < ceiling"),
        ({"zmf": [6, 2]}, "zmf", "found [6, 2]; allowed: ceiling < foot"),
        ({"pimf": [0, 5, 4, 10]}, "pimf", "found [0, 5, 4, 10]; allowed: a < b <= c < d"),
        ({"pimf": [0, 0, 4, 10]}, "pimf", "found [0, 0, 4, 10]; allowed: a < b <= c < d"),
        ({"gaus": [5, 1]}, "gaus", "unknown key; allowed: left_shoulder"),
        (
            {"gauss": [5, 1], "smf": [0, 1]},
            "",
            "found 2 shape keys (gauss, smf); allowed: exactly one",
        ),
    ],
)
def test_bad_curve_parameters(shape: object, key: str, message: str) -> None:
    t = table()
    t["variables"]["depth"]["terms"]["mid"] = shape
    full = "variables.depth.terms.mid" + (f".{key}" if key else "")
    err = error_of(t)
    check(err, full, message)
    if key == "gaus":
        assert "did you mean 'gauss'?" in str(err)


def test_curves_leaving_a_gap_in_the_universe() -> None:
    """Gaussians are positive everywhere on paper, but their float values underflow to 0 some
    38 sigmas away: narrow ones leave a gap where no rule could fire."""
    t = table()
    t["variables"]["depth"]["terms"] = {
        "low": {"gauss": [0, 0.05]},
        "mid": {"gauss": [5, 0.05]},
        "high": {"gauss": [10, 0.05]},
    }
    err = error_of(t)
    check(err, "variables.depth.terms", "the terms leave (", "of the universe [0, 10] uncovered")
    assert "leave (1.930" in str(err), str(err)  # 38.6 sigmas from the first mean
    for name in ("low", "mid", "high"):
        t["variables"]["depth"]["terms"][name]["gauss"][1] = 0.5
    system = load_rule_system(t, name=SRC)
    assert math.isfinite(system.evaluate_point({"depth": 2.5, "speed": 0.3, "load": 0.1}))


# ---------------------------------------------------------------------- files and names
def test_duplicate_key_in_a_file_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "dup.yaml"
    text = yaml.safe_dump(table(), sort_keys=False)
    path.write_text(
        text.replace(
            "  first:\n    and: product\n", "  first:\n    and: product\n    and: min\n", 1
        )
    )
    with pytest.raises(RuleTableError) as info:
        load_rule_system(path)
    line = text.splitlines().index("    and: product") + 2
    assert str(info.value) == (
        f"{path}, line {line}: and: duplicate key (first given at line {line - 1}); "
        "give each key once"
    )


def test_numbers_without_a_dot_in_a_file_are_numbers(tmp_path: Path) -> None:
    """``1e-3`` is text for plain YAML 1.1 but a float for OmegaConf: a file reads like Hydra."""
    text = yaml.safe_dump(table(), sort_keys=False).replace("divide_by: 2", "divide_by: 2e+0")
    path = tmp_path / "exp.yaml"
    path.write_text(text.replace("universe:\n    - 0\n    - 10", "universe:\n    - 0\n    - 1e1"))
    system = load_rule_system(path)
    assert system.sets["final"].scale == 0.5
    assert system.variables["depth"].universe == (0.0, 10.0)


def test_interpolation_that_does_not_resolve() -> None:
    cfg = OmegaConf.create(table())
    cfg.sets.first.scale = "${nowhere}"
    err = error_of(cfg)
    assert err.key == ""
    assert str(err).startswith(f"{SRC}: cannot be resolved: ")
    assert "nowhere" in str(err)


def test_a_shipped_table_by_name(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from mddpg.resources import ENV_VAR

    from ._oracle import PAPER

    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)  # an empty working directory: only the shipped tables
    system = load_rule_system("reward/paper")
    assert Path(system.source).resolve() == PAPER.resolve()
    by_path = load_rule_system(PAPER)
    at = {"depth": 12.0, "dz": 0.7, "force": 40.0, "moment": 2.0}
    assert system.evaluate_point(at) == by_path.evaluate_point(at)


def test_a_user_table_by_name_comes_first(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from mddpg.resources import ENV_VAR

    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "rules" / "reward").mkdir(parents=True)
    mine = tmp_path / "rules" / "reward" / "mine.yaml"
    mine.write_text(yaml.safe_dump(table(), sort_keys=False))
    system = load_rule_system("reward/mine")
    assert Path(system.source).resolve() == mine.resolve()
    assert system.inputs == ("depth", "speed", "load")
    # a relative path is relative to the working directory, as before
    assert load_rule_system("rules/reward/mine.yaml").source == "rules/reward/mine.yaml"


def test_an_unknown_table_name_lists_where_it_looked(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from mddpg.fuzzy.errors import RuleTableNotFoundError
    from mddpg.resources import ENV_VAR, ConfigNotFoundError

    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RuleTableNotFoundError) as info:
        load_rule_system("reward/papr")
    err = info.value
    assert isinstance(err, RuleTableError)
    assert isinstance(err, ConfigNotFoundError)
    msg = str(err)
    assert msg.startswith("rule table 'reward/papr': not found; looked in ")
    assert "reward/paper" in msg and "reward/authors_code" in msg
    assert "(did you mean 'reward/paper'?)" in msg
