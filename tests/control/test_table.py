"""Controller tables: schema, one-line errors, lookup (mddpg/control/table.py)."""

import pytest
import yaml
from omegaconf import OmegaConf

from mddpg.control import AXES, MODES, ControllerConfigError, load_controller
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
        ("b", 1.0, "the number 1.0 with mode 'multiplicative'", "a number < 1 (a_bar = a_e"),
        ("b", 2, "the number 2.0 with mode 'multiplicative'", "and with b > 1 reverse it"),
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


# ---------------------------------------------------------------- mode and residual_scale
SCALE = {"x": 0.25, "y": 0.25, "z": 4.0, "rx": 0.5, "ry": 0.5, "rz": 0.5}


def moded(mode, scale=SCALE, **changes) -> dict:
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    raw["mode"] = mode
    if scale is not KeyError:
        raw["residual_scale"] = yaml.safe_load(yaml.safe_dump(scale))  # a copy
    for dotted, value in changes.items():
        node, parts = raw, dotted.split("__")
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = value
    return raw


def test_mode_defaults_to_multiplicative_and_scale_is_optional_there():
    t = load_controller(GOOD)
    assert t.mode == "multiplicative" and t.residual_scale is None
    assert load_controller(moded("multiplicative", None)).residual_scale is None
    t = load_controller(moded("multiplicative"))  # given but unused (ignored, no warning)
    assert t.mode == "multiplicative" and t.residual_scale == (0.25, 0.25, 4.0, 0.5, 0.5, 0.5)
    r = load_controller(moded("residual"))
    assert r.mode == "residual" and r.residual_scale[2] == 4.0


def test_shipped_tables_carry_both_keys_and_accept_every_mode():
    for name in ("paper_sim", "paper_robot", "authors_code"):
        raw = yaml.safe_load(find_file("rules/controller", name).read_text())
        assert raw["mode"] == "multiplicative" and set(raw["residual_scale"]) == set(AXES)
        for mode in MODES:  # what `controller.mode=<mode>` gives
            t = load_controller({**raw, "mode": mode}, source=name)
            assert t.mode == mode and t.residual_scale is not None


@pytest.mark.parametrize("mode", ["residual", "direct"])
@pytest.mark.parametrize("scale", [None, KeyError])
def test_residual_and_direct_need_a_scale(mode, scale):
    message = error_of(moded(mode, scale), source="c.yaml")
    assert message.startswith(
        f"c.yaml: residual_scale: found nothing (null) with mode '{mode}'; allowed: a mapping "
        "{x, y, z, rx, ry, rz} of numbers > 0"
    ), message
    assert ("a_bar = a_e + c * a" if mode == "residual" else "a_bar = c * a") in message


def test_unknown_mode_did_you_mean():
    message = error_of(moded("residul"), source="c.yaml")
    assert message == (
        "c.yaml: mode: found the text 'residul'; allowed: multiplicative | residual | direct "
        "(did you mean 'residual'?)"
    )
    assert "found the number 1; allowed: multiplicative | residual | direct" in error_of(
        moded(1), source="c.yaml"
    )


@pytest.mark.parametrize(
    ("axis", "value", "found", "allowed"),
    [
        ("z", 0.0, "the number 0.0", "a number > 0"),
        ("x", -0.1, "the number -0.1", "a number > 0"),
        ("rz", NAN, "nan", "a finite number"),
        ("ry", INF, "inf", "a finite number"),
        ("y", "0.2", "the text '0.2'", "a number"),
        ("rx", None, "nothing (null)", "a number"),
    ],
)
def test_bad_scale_value(axis, value, found, allowed):
    for mode in ("residual", "multiplicative"):  # checked even where it is unused
        message = error_of(moded(mode, {**SCALE, axis: value}), source="c.yaml")
        assert message.startswith(f"c.yaml: residual_scale.{axis}: found "), message
        assert found in message.split("allowed:")[0]
        assert message.split("allowed: ")[1].startswith(allowed)


def test_scale_keys_missing_or_unknown():
    partial = {k: v for k, v in SCALE.items() if k != "rz"}
    assert error_of(moded("residual", partial), source="c.yaml") == (
        "c.yaml: residual_scale.rz: missing key"
    )
    message = error_of(moded("residual", {**SCALE, "zz": 1.0}), source="c.yaml")
    assert message.startswith("c.yaml: residual_scale.zz: unknown key; allowed: x, y, z, rx")
    assert message.endswith("(did you mean 'z'?)")
    assert error_of(moded("residual", [1.0] * 6), source="c.yaml") == (
        "c.yaml: residual_scale: found a list of 6; allowed: a mapping"
    )


def test_direct_scale_must_stay_within_the_step_limit():
    # GOOD: b = 0.2, step limits 1 mm and 1 deg -> c <= 5
    assert load_controller(moded("direct", {**SCALE, "z": 5.0})).residual_scale[2] == 5.0
    message = error_of(moded("direct", {**SCALE, "z": 6.0}), source="c.yaml")
    assert message.startswith(
        "c.yaml: residual_scale.z: found the number 6.0; allowed: a number <= 5 (step_limit / b)"
    ), message
    assert "reaches 1.2 mm, beyond the step limit of 1 mm" in message
    message = error_of(moded("direct", {**SCALE, "rx": 7.5}), source="c.yaml")
    assert "residual_scale.rx: found the number 7.5" in message and "1.5 deg" in message
    # residual mode: a_e + c a may exceed the clamp either way; not refused
    assert load_controller(moded("residual", {**SCALE, "z": 6.0})).residual_scale[2] == 6.0


def test_direct_mode_does_not_need_a_descending_p_controller():
    t = load_controller(moded("direct", kp__z=0.0, f_ref__z=-5.0))
    assert t.kp[2] == 0.0 and t.f_ref[2] == -5.0
    message = error_of(moded("residual", kp__z=0.0), source="c.yaml")
    assert message.startswith("c.yaml: kp.z: found the number 0.0; allowed: a number > 0")
    assert "the P controller, which the zero action runs, does not move the pegs" in message
    assert "with f_ref.z <= 0 a free peg does not descend" in error_of(
        moded("residual", f_ref__z=0.0), source="c.yaml"
    )


def test_hydra_overrides_of_mode_and_scale():
    from hydra import compose, initialize_config_dir

    conf = find_file("rules/controller", "paper_sim").parents[2] / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = compose(
            "train", overrides=["controller.mode=residual", "controller.residual_scale.x=0.5"]
        )
        t = load_controller(cfg.controller, source="rules/controller/paper_sim.yaml")
        assert t.mode == "residual" and t.residual_scale[:2] == (0.5, 0.25)
        cfg = compose(
            "train", overrides=["controller.mode=direct", "controller.residual_scale=null"]
        )
        message = error_of(cfg.controller, source="rules/controller/paper_sim.yaml")
        assert message.startswith("rules/controller/paper_sim.yaml: residual_scale: found nothing")


def test_b_below_one_in_multiplicative_mode_only():
    """b >= 1 lets a = -b cancel or reverse a_e in a_bar = a_e (1 + a); the other modes scale a
    by c and take any b > 0 (direct: within the step limit)."""
    assert load_controller(with_("b", 0.999)).b == 0.999
    assert load_controller({**moded("residual"), "b": 1.0}).b == 1.0
    assert load_controller({**moded("residual"), "b": 3.0}).b == 3.0
    direct = moded("direct", b=1.0, step_limit__translation=4.0)  # b c within the limit
    assert load_controller(direct).b == 1.0
