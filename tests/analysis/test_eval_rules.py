"""mddpg-eval-rules: every set's output at given inputs; missing inputs named or filled."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.analysis.eval_rules import EvalRulesAppSchema, complete_inputs, format_evaluation
from mddpg.config import REPO_ROOT
from mddpg.fuzzy import load_rule_system
from mddpg.schema import ConfigError, validate

PAPER = REPO_ROOT / "rules" / "reward" / "paper.yaml"
SRC = "conf/eval_rules.yaml"


def eval_rules(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mddpg.analysis.eval_rules", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )


def test_eval_command_prints_every_set(tmp_path: Path) -> None:
    result = eval_rules(tmp_path, "at={depth: [0, 40], dz: 1, force: 30, moment: 1}")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert "translation_depth" in lines[1] and "reward" in lines[1]
    assert len(lines) == 4
    system = load_rule_system(PAPER)
    expected = float(system.evaluate({"depth": 40.0, "dz": 1.0, "force": 30.0, "moment": 1.0}))
    assert float(lines[3].split()[-1]) == pytest.approx(expected, rel=1e-5)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_missing_inputs_are_named_not_filled(tmp_path: Path) -> None:
    result = eval_rules(tmp_path, "at={depth: 10, dz: 1.2}")
    assert result.returncode == 1 and result.stdout == ""
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: conf/eval_rules.yaml with overrides at={depth: 10, dz: 1.2}: ")
    assert ": at: missing input(s) force, moment; " in line
    assert "takes depth, dz, force, moment" in line
    assert "fill=mid" in line and "'at={depth: 20, dz: 1.2, force: 50, moment: 2.5}'" in line


def test_fill_mid_says_what_it_filled(tmp_path: Path) -> None:
    result = eval_rules(tmp_path, "at={depth: 10, dz: 1.2}", "fill=mid")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[1] == (
        "filled with the middle of their universe (fill=mid): force = 50 N, moment = 2.5 Nm"
    )
    system = load_rule_system(PAPER)
    expected = float(system.evaluate({"depth": 10.0, "dz": 1.2, "force": 50.0, "moment": 2.5}))
    assert float(lines[3].split()[-1]) == pytest.approx(expected, rel=1e-5)


def test_complete_inputs() -> None:
    system = load_rule_system(PAPER)
    inputs, filled = complete_inputs(
        system, {"depth": [0, 20], "dz": 1, "force": 3, "moment": 0}, None, SRC
    )
    assert filled == {} and inputs["depth"].tolist() == [0.0, 20.0]
    inputs, filled = complete_inputs(system, {"depth": 5}, "mid", SRC)
    assert filled == {"dz": 1.2, "force": 50.0, "moment": 2.5}  # dz universe [0, 2.4]
    assert float(inputs["moment"]) == 2.5
    with pytest.raises(ConfigError) as err:
        complete_inputs(system, {"depht": 5}, "mid", SRC)
    assert str(err.value) == (
        f"{SRC}: at.depht: not an input of {system.source}; allowed: depth, dz, force, "
        "moment (did you mean 'depth'?)"
    )
    with pytest.raises(ConfigError, match=r"at: missing input\(s\) depth, dz, force, moment"):
        complete_inputs(system, {}, None, SRC)


def test_format_evaluation_without_filling() -> None:
    system = load_rule_system(PAPER)
    text = format_evaluation(system, {"depth": 1, "dz": 1, "force": 1, "moment": 1})
    assert "filled" not in text and len(text.splitlines()) == 3


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"at": {"depth": "x"}}, "at.depth: found the text 'x'; allowed: a finite number"),
        ({"at": {"depth": float("inf")}}, "at.depth: found the number inf; allowed: a finite"),
        ({"at": {"depth": [1, None]}}, "at.depth: found nothing (null); allowed: a finite"),
        ({"at": {"depth": []}}, "at.depth: found an empty list"),
        (
            {"at": {"depth": [1, 2, 3], "dz": [1, 2]}},
            "at: found lists of different lengths (depth: 3, dz: 2); allowed: lists of one",
        ),
        ({"at": [1, 2]}, "at: found a list of 2; allowed: a mapping"),
        ({"fill": "max"}, "fill: found the text 'max'; allowed: mid"),
        ({"fil": "mid"}, "fil: unknown key; allowed: rules, at, fill (did you mean 'fill'?)"),
    ],
)
def test_config_mistakes(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        validate(EvalRulesAppSchema, {"rules": {}, **raw}, SRC)
    assert str(err.value).startswith(f"{SRC}: {message}")


def test_single_numbers_broadcast_against_one_list() -> None:
    c = validate(EvalRulesAppSchema, {"rules": {}, "at": {"depth": [1, 2, 3], "dz": [1]}}, SRC)
    system = load_rule_system(PAPER)
    text = format_evaluation(system, c.at or {}, "mid")
    assert len(text.splitlines()) == 2 + 1 + 3
