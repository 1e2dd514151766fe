"""Every validation error of the loader, each with its message: source, key path, what was found,
what is allowed and the "did you mean" suggestion. A small fixture table is mutated per test."""

from __future__ import annotations

import copy
import re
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
    check(error_of(t), "sets.final.rules[0].if", "missing key 'load'")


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
        "expected 'error' or a number, found the text 'zero'",
    )


def test_partial_grid_with_no_rules_at_all() -> None:
    t = table()
    t["sets"]["first"]["partial"] = True
    t["sets"]["first"]["grid"]["values"] = [[None, None]] * 3
    check(error_of(t), "sets.first.grid.values", "the grid has no rules")


def test_partial_not_a_boolean() -> None:
    t = table()
    t["sets"]["first"]["partial"] = "yes"
    check(error_of(t), "sets.first.partial", "expected true or false")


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
        "breakpoints out of order: [0.0, 6.0, 5.0]",
        "must not decrease",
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
        "expected 2 breakpoints, found a list of 3",
    )
    t["variables"]["depth"]["terms"]["high"] = [5, 10]
    check(error_of(t), "variables.depth.terms.high", "expected a triangle [a, b, c]")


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
    check(error_of(t), "variables.depth.universe", "low must be below high, found [10, 0]")


def test_universe_not_a_pair() -> None:
    t = table()
    t["variables"]["depth"]["universe"] = [0, 5, 10]
    check(error_of(t), "variables.depth.universe", "expected [low, high], found a list of 3")
    t["variables"]["depth"]["universe"] = [0, "ten"]
    check(error_of(t), "variables.depth.universe[1]", "expected a number, found the text 'ten'")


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
    [("abc", "the text 'abc'"), (True, "a boolean (True)"), ([1], "a list of 1")],
)
def test_grid_consequent_not_a_number(value: object, found: str) -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"][0][1] = value
    check(
        error_of(t),
        "sets.first.grid.values[0][1] (depth=low, speed=fast)",
        f"expected a number, found {found}",
    )


def test_rule_consequent_not_a_number() -> None:
    t = table()
    t["sets"]["final"]["rules"][0]["then"] = "abc"
    check(error_of(t), "sets.final.rules[0].then", "expected a number, found the text 'abc'")
    t["sets"]["final"]["rules"][0]["then"] = float("nan")
    check(error_of(t), "sets.final.rules[0].then", "expected a number, found the number nan")


def test_grid_with_wrong_number_of_rows() -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"].pop()
    check(
        error_of(t),
        "sets.first.grid.values",
        "grid has 2 rows; expected 3, one per term of 'depth' (low, mid, high)",
    )


def test_grid_row_with_wrong_length() -> None:
    t = table()
    t["sets"]["first"]["grid"]["values"][1] = [0, 0.5, 1]
    check(
        error_of(t),
        "sets.first.grid.values[1]",
        "row 'mid' has a list of 3; expected 2 values, one per term of 'speed' (slow, fast)",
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
    check(error_of(t), "sets.final", "missing key 'inputs'")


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
    check(error_of(t), "sets.final.divide_by", "must not be 0")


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
    assert str(err) == f"{SRC}: missing key 'variables'"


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
    check(error_of(t), "variables.speed.terms.even", "expected a list of 2 or more term names")
    t["variables"]["speed"]["terms"] = {"even": ["slow", "slow"]}
    check(error_of(t), "variables.speed.terms.even", "term 'slow' is listed twice")
    t["variables"]["speed"]["terms"] = {"even": ["slow", "fast"], "shoulders": "no"}
    check(error_of(t), "variables.speed.terms.shoulders", "expected true or false")


def test_term_name_not_text() -> None:
    """YAML reads an unquoted ``no`` as false: the message says to quote it."""
    t = table()
    t["variables"]["load"]["terms"] = {"even": ["small", False]}
    check(error_of(t), "variables.load.terms.even", "found a boolean (False)", "quote names")


# ---------------------------------------------------------------------- files
def test_yaml_that_does_not_parse(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("variables: [unclosed\nsets: {a: 1\n")
    with pytest.raises(RuleTableError) as info:
        load_rule_system(path)
    assert str(info.value).startswith(f"{path}: YAML does not parse")
    assert "line" in str(info.value)


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(RuleTableError, match="nope.yaml: file not found"):
        load_rule_system(path)


def test_file_whose_top_is_not_a_mapping(tmp_path: Path) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(RuleTableError, match="expected a mapping at the top, found a list of 2"):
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
