"""Controller tables: schema, one-line errors, lookup (mddpg/control/table.py)."""

import pytest
import yaml
from omegaconf import OmegaConf

from mddpg.control import AXES, ControllerConfigError, load_controller
from mddpg.resources import find_file
from mddpg.schema import ConfigError

NAN, INF = float("nan"), float("inf")
GOOD = {
    "kp": dict.fromkeys(AXES, 0.1),
    "f_ref": {**dict.fromkeys(AXES, 0.0), "z": 100.0},
    "b": 0.2,
    "step_limit": {"translation": 1.0, "rotation": 1.0},
}


def with_(dotted: str, value) -> dict:
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    node, parts = raw, dotted.split(".")
    for p in parts[:-1]:
        node = node[p]
    if value is KeyError:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return raw


def error_of(table, source=None) -> str:
    with pytest.raises(ControllerConfigError) as info:
        load_controller(table, source=source)
    assert isinstance(info.value, ConfigError)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_shipped_tables_load():
    t = load_controller("paper_sim")
    assert t.name == "paper_sim" and t.kp == (0.003, 0.003, 0.02, 0.01, 0.01, 0.01)
    assert t.f_ref == (0.0, 0.0, 100.0, 0.0, 0.0, 0.0) and t.b == 0.2
    assert (t.step_translation, t.step_rotation) == (3.0, 0.5)
    assert load_controller("authors_code").kp[2] == 0.015
    assert load_controller("paper_robot").f_ref[2] == 70.0
    assert load_controller(find_file("rules/controller", "paper_sim")) == t  # a path
    assert load_controller(GOOD, source="mine").name == "mine"


@pytest.mark.parametrize(
    ("key", "value", "found", "allowed"),
    [
        ("step_limit.translation", NAN, "nan", "a finite number"),  # a NaN clamp would be off
        ("step_limit.rotation", INF, "inf", "a finite number"),
        ("kp.z", NAN, "nan", "a finite number"),
        ("f_ref.z", -INF, "-inf", "a finite number"),
        ("b", NAN, "nan", "a finite number"),
        ("b", -1, "-1", "a number > 0"),
        ("b", 0, "the number 0", "a number > 0"),
        ("step_limit.translation", 0.0, "0.0", "a number > 0"),
        ("kp.x", -0.003, "-0.003", "a number >= 0"),
        ("kp.rz", "0.01", "the text '0.01'", "a number"),
        ("b", True, "the boolean true", "a number"),
        ("kp", [0.1] * 6, "a list of 6", "a mapping"),
        ("step_limit", None, "nothing (null)", "a mapping"),
        ("f_ref.rx", None, "nothing (null)", "a number"),
        ("kp.z", 0.0, "the number 0.0", "a number > 0 (with kp.z = 0 neither"),
        ("f_ref.z", -100.0, "the number -100.0", "a number > 0 (the force pushing the pegs"),
        ("f_ref.z", 0, "the number 0", "with f_ref.z <= 0 a free peg does not descend"),
    ],
)
def test_bad_value_is_one_line_with_key_found_allowed(key, value, found, allowed):
    message = error_of(with_(key, value), source="rules/controller/mine.yaml")
    assert message.startswith(f"rules/controller/mine.yaml: {key}: found "), message
    assert found in message.split("allowed:")[0] and allowed in message.split("allowed:")[1]


@pytest.mark.parametrize("key", ["kp.z", "f_ref.ry", "b", "step_limit.rotation", "kp"])
def test_missing_key(key):
    assert error_of(with_(key, KeyError), source="t.yaml") == f"t.yaml: {key}: missing key"


def test_unknown_key_did_you_mean():
    raw = with_("kp.zz", 1.0)
    message = error_of(raw, source="t.yaml")
    assert message.startswith("t.yaml: kp.zz: unknown key; allowed: x, y, z, rx, ry, rz")
    assert message.endswith("(did you mean 'z'?)")
    assert "(did you mean 'step_limit'?)" in error_of(with_("step_limt", {}), source="t.yaml")


def test_hydra_deleted_key_and_bad_interpolation():
    cfg = OmegaConf.create(GOOD)
    del cfg.kp["z"]  # what `~controller.kp.z` does
    assert error_of(cfg, source="rules/controller/paper_sim.yaml").endswith(": kp.z: missing key")
    cfg = OmegaConf.create(GOOD)
    cfg.b = "${nope}"
    message = error_of(cfg, source="c.yaml")
    assert message.startswith("c.yaml: b: cannot be resolved")


def test_file_errors(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(GOOD).replace("b: 0.2", "b: .nan"))
    assert error_of(path) == f"{path}: b: found the number nan; allowed: a finite number"
    path.write_text("kp: {x: 1}\nkp: {y: 2}\n")
    assert f"{path}, line 2: kp: duplicate key" in error_of(path)
    path.write_text("kp: [1, 2\n")
    assert "YAML syntax error" in error_of(path)
    path.write_text("")
    assert error_of(path).startswith(f"{path}: kp: missing key")


def test_lookup_user_folder_first_and_not_found(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MDDPG_CONFIG_PATH", raising=False)
    folder = tmp_path / "rules" / "controller"
    folder.mkdir(parents=True)
    (folder / "mine.yaml").write_text(yaml.safe_dump(with_("b", 0.5)))
    (folder / "paper_sim.yaml").write_text(yaml.safe_dump(with_("b", 0.3)))
    assert load_controller("mine").b == 0.5
    assert load_controller("paper_sim").b == 0.3  # shadows the shipped table
    message = error_of("paper_sm")
    assert "controller table 'paper_sm'" in message and "(did you mean 'paper_sim'?)" in message
    assert "authors_code" in message  # what exists
    assert "found the number 3; allowed: a table name" in error_of(3)


def test_zero_lateral_gains_and_references_are_allowed():
    t = load_controller(with_("kp.x", 0.0))
    assert t.kp[0] == 0.0 and t.f_ref == (0.0, 0.0, 100.0, 0.0, 0.0, 0.0)
