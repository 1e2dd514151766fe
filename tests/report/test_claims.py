"""The claims file: the shipped one loads; every mistake is one ConfigError (file, key,
allowed)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mddpg.report.claims import ClaimsFile, load_claims
from mddpg.schema import ConfigError

GOOD = {
    "metrics": {"final_steps": {"source": "train", "column": "steps", "better": "lower"}},
    "claims": [
        {
            "id": "C1",
            "statement": "fuzzy beats time_force",
            "comparisons": [
                {
                    "metric": "final_steps",
                    "a": {"reward.kind": "fuzzy"},
                    "b": {"reward.kind": "time"},
                }
            ],
        }
    ],
}


def write(tmp_path: Path, data: object, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def error(tmp_path: Path, data: object) -> str:
    with pytest.raises(ConfigError) as err:
        load_claims(str(write(tmp_path, data)))
    return str(err.value)


def edit(path: str, value: object) -> dict:
    """GOOD with the value at ``path`` (``claims.0.comparisons.0.a``) replaced."""
    import copy

    data = copy.deepcopy(GOOD)
    node = data
    *parents, last = path.split(".")
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return data


def test_the_shipped_claims_load_by_name() -> None:
    claims, label = load_claims("paper")
    assert isinstance(claims, ClaimsFile)
    assert label.endswith("conf/report/claims/paper.yaml")
    assert [c.id for c in claims.claims] == ["C1", "C2", "C3", "C4", "C5", "C6"]
    c4 = claims.claims[3]
    assert c4.traces and claims.metric_of(c4.comparisons[0]).start == "robustness"
    a, b = c4.comparisons[1].sides()
    assert (a.policy, b.value) == ("p_controller", 0.0)


def test_a_good_file_and_its_metric_title(tmp_path: Path) -> None:
    claims, label = load_claims(str(write(tmp_path, GOOD)))
    assert label.endswith("c.yaml")
    metric = claims.metric_of(claims.claims[0].comparisons[0])
    assert metric.title(100) == "train steps, last 100"


def test_unknown_names_say_what_exists(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        load_claims("papr")
    assert "claims 'papr': not found; looked in" in str(err.value)
    assert "(did you mean 'paper'?)" in str(err.value)
    text = error(tmp_path, edit("claims.0.comparisons.0.metric", "final_step"))
    assert text == (
        f"{tmp_path / 'c.yaml'}: claims[0].comparisons[0].metric: found 'final_step', not a "
        "name in metrics:; allowed: final_steps, or a mapping (source, column, better, ...) "
        "(did you mean 'final_steps'?)"
    )


@pytest.mark.parametrize(
    ("path", "value", "key", "message"),
    [
        (
            "claims.0.comparisons.0.expct",
            "better",
            "claims[0].comparisons[0].expct",
            "unknown key; allowed: label, metric, where, a, b, expect, margin (did you mean "
            "'expect'?)",
        ),
        (
            "claims.0.comparisons.0.expect",
            "worse",
            "claims[0].comparisons[0].expect",
            "found the text 'worse'; allowed: better | not_worse",
        ),
        (
            "claims.0.comparisons.0.margin",
            0.5,
            "claims[0].comparisons[0].margin",
            "found the number 0.5 with expect: better; allowed: 0 (a margin belongs to expect: "
            "not_worse)",
        ),
        (
            "claims.0.comparisons.0.a",
            {"value": 1.0},
            "claims[0].comparisons[0].a.value",
            "found a constant on side a; allowed: a constant on side b only",
        ),
        (
            "claims.0.comparisons.0.b",
            {"value": 1.0, "reward.kind": "time"},
            "claims[0].comparisons[0].b",
            "found value with reward.kind; allowed: value alone (a constant)",
        ),
        (
            "claims.0.comparisons.0.b",
            {"reward.kind": "fuzzy"},
            "claims[0].comparisons[0].b",
            "found the same selection as a (reward.kind=fuzzy)",
        ),
        (
            "claims.0.comparisons.0.a",
            {"policy": "mddpg"},
            "claims[0].comparisons[0].a.policy",
            "found policy with a train metric; allowed: policy only with source: eval",
        ),
        (
            "metrics.final_steps.better",
            "smaller",
            "metrics.final_steps.better",
            "found the text 'smaller'; allowed: higher | lower",
        ),
        (
            "metrics.final_steps.start",
            "robustness",
            "metrics.final_steps.start",
            "found the text 'robustness' with source: train; allowed: null",
        ),
        ("claims.0.comparisons", [], "claims[0].comparisons", "allowed: a list of 1 or more"),
        ("claims.0.id", "", "claims[0].id", "found the text ''"),
    ],
)
def test_mistakes_name_the_key_and_what_is_allowed(
    tmp_path: Path, path: str, value: object, key: str, message: str
) -> None:
    text = error(tmp_path, edit(path, value))
    assert text.startswith(f"{tmp_path / 'c.yaml'}: {key}: "), text
    assert message in text


def test_eval_policy_and_constant_checks(tmp_path: Path) -> None:
    data = edit("metrics.final_steps", {"source": "eval", "column": "steps", "better": "lower"})
    data["claims"][0]["comparisons"][0]["a"] = {"policy": "trained"}
    assert "claims[0].comparisons[0].a.policy: found the text 'trained'; allowed: mddpg | " in (
        error(tmp_path, data)
    )
    data["claims"][0]["comparisons"][0]["a"] = {"policy": "mddpg"}
    data["claims"][0]["comparisons"][0]["b"] = {"value": float("nan")}
    assert "claims[0].comparisons[0].b.value: found" in error(tmp_path, data)
    data["metrics"]["final_steps"]["episodes"] = "all"
    assert "metrics.final_steps.episodes: found the text 'all' with source: eval" in error(
        tmp_path, data
    )


def test_duplicate_ids_and_yaml_errors(tmp_path: Path) -> None:
    data = {**GOOD, "claims": [GOOD["claims"][0], GOOD["claims"][0]]}
    assert "claims[1].id: found 'C1', already the id of claims[0]" in error(tmp_path, data)
    bad = tmp_path / "bad.yaml"
    bad.write_text("claims:\n  - id: C1\n    id: C2\n")
    with pytest.raises(ConfigError, match=r"bad.yaml, line 3: id: duplicate key"):
        load_claims(str(bad))
    assert "found a list of 1; allowed: a mapping with claims:" in error(tmp_path, [1])
