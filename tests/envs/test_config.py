"""Task files: schema, cross-field checks, warnings, lookup (mddpg/envs/config.py)."""

import math
import re
import warnings

import numpy as np
import pytest
import yaml
from omegaconf import OmegaConf

from mddpg.envs import (
    EnvArgumentError,
    Geometry,
    TaskConfigError,
    TaskConfigWarning,
    forces_one,
    load_task,
    sample_start,
)
from mddpg.envs.config import tip_depths
from mddpg.resources import find_file
from mddpg.schema import ConfigError

NAN, INF = float("nan"), float("inf")


def dual_peg_raw() -> dict:
    return yaml.safe_load(find_file("task", "dual_peg").read_text())


def error_of(*args, **overrides) -> str:
    with pytest.raises(TaskConfigError) as info:
        load_task(*args, **overrides)
    assert isinstance(info.value, ConfigError)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_shipped_tasks_load_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("dual_peg", "dual_peg_authors", "single_peg", "triple_peg", "quad_peg"):
            t = load_task(name)
            assert t.name == name and t.source.endswith(f"conf/task/{name}.yaml")
    t = load_task("dual_peg")
    assert t.peg_diameter == (29.96, 29.96) and t.hole_offsets == ((0.0, 0.0), (0.0, 0.0))
    assert t.start_depth == (0.5, 2.0) and t.k_max == 50 and t.force_z_clip is None
    assert load_task("dual_peg_authors").force_z_clip == (0.0, 100.0)


# (override, key named, what was found, what is allowed)
CASES = [
    # NaN and inf in numeric fields, as overrides
    ({"start.xy": NAN}, "start.xy", "nan", "a finite number"),
    ({"episode.max_force": INF}, "episode.max_force", "inf", "a finite number"),
    ({"contact.friction": NAN}, "contact.friction", "nan", "a finite number"),
    ({"noise.sensor.force": -INF}, "noise.sensor.force", "-inf", "a finite number"),
    ({"start.angles": [0.1, NAN, 0.1]}, "start.angles[1]", "nan", "a finite number"),
    ({"bounds.low": [NAN] * 12}, "bounds.low[0]", "nan", "a finite number"),
    ({"pegs.diameter": [29.0, NAN]}, "pegs.diameter[1]", "nan", "a finite number"),
    ({"pegs.positions": [[0.0, INF], [100.0, 0.0]]}, "pegs.positions[0][1]", "inf", "finite"),
    ({"start.pose": [0, 0, 159, 0, 0, NAN]}, "start.pose[5]", "nan", "a finite number"),
    ({"noise.force_z_clip": [0.0, NAN]}, "noise.force_z_clip[1]", "nan", "a finite number"),
    ({"start.robustness.rotate_z": NAN}, "start.robustness.rotate_z", "nan", "finite"),
    # ranges and types
    ({"contact.stiffness": -1}, "contact.stiffness", "-1", "a number > 0"),
    ({"episode.k_max": 0}, "episode.k_max", "0", ">= 1"),
    ({"episode.k_max": 2.5}, "episode.k_max", "2.5", "a whole number"),
    ({"start.max_tries": 0}, "start.max_tries", "0", ">= 1"),
    ({"pegs.length": True}, "pegs.length", "true", "a number"),
    ({"pegs.diameter": {"a": 1}}, "pegs.diameter", "a mapping", "a number or a list"),
    ({"pegs": [1, 2]}, "pegs", "a list of 2", "a mapping"),
    ({"tool_point_height": None}, "tool_point_height", "nothing (null)", "a number"),
    ({"bounds.low": [0.0]}, "bounds.low", "a list of 1", "a list of 12 numbers"),
    ({"start.angles": [1, 2]}, "start.angles", "a list of 2", "a list of 3 numbers"),
    ({"start.pose": [1, 2, 3]}, "start.pose", "a list of 3", "a list of 6 numbers"),
    ({"pegs.positions": []}, "pegs.positions", "a list of 0", "1 or more"),
    ({"pegs.diameter": [29.0]}, "pegs.diameter", "a list of 1", "a list of 2"),
    ({"holes.diameter": [30, 30, 30]}, "holes.diameter", "a list of 3", "a list of 2"),
    ({"holes.offsets": [[0, 0]]}, "holes.offsets", "a list of 1", "a list of 2"),
    ({"start.mode": "randon"}, "start.mode", "'randon'", "random | robustness | exact"),
    ({"noise.sensor.kind": "addtive"}, "noise.sensor.kind", "'addtive'", "additive |"),
    ({"contact.fricton": 0.1}, "contact.fricton", "unknown key", "stiffness, friction"),
    ({"contactt.friction": 0.1}, "contactt", "unknown key", "contact"),
    ({"episode.k_max.x": 1}, "episode.k_max", "the number 50", "a mapping"),
    # zero inside a list
    ({"pegs.diameter": [29.0, 0.0]}, "pegs.diameter[1]", "the number 0.0", "a number > 0"),
    ({"holes.diameter": [30.0, 0]}, "holes.diameter[1]", "the number 0", "a number > 0"),
    ({"pegs.length": [60.0, 0]}, "pegs.length[1]", "the number 0", "a number > 0"),
    # valid each, impossible together
    ({"start.depth": [0.5, 40.0]}, "start.depth", "[0.5, 40]", "< episode.goal_depth = 40"),
    ({"start.depth": [45.0, 50.0]}, "start.depth", "[45, 50]", "< episode.goal_depth = 40"),
    ({"start.depth": [2.0, 1.0]}, "start.depth", "[2, 1]", "lo <= hi"),
    ({"start.robustness.depth": 40.0}, "start.robustness.depth", "40", "< episode.goal_depth"),
    ({"start.min_force": 150.0}, "start.min_force", "150", "< episode.max_force = 150"),
    ({"episode.goal_depth": 100.0}, "episode.goal_depth", "100", "< holes.depth = 100"),
    ({"episode.goal_depth": 70.0}, "episode.goal_depth", "70", "pegs.length = 60"),
    ({"pegs.diameter": 30.0}, "pegs.diameter", "30", "< holes.diameter = 30"),
    ({"pegs.diameter": [29.0, 31.0]}, "pegs.diameter[1]", "31", "< holes.diameter = 30"),
    ({"holes.diameter": [30.0, 29.0]}, "pegs.diameter", "29.96", "< holes.diameter[1] = 29"),
    ({"holes.chamfer": 100.0}, "holes.chamfer", "100", "< holes.depth = 100"),
    ({"holes.chamfer": 150.0}, "holes.chamfer", "150", "< holes.depth = 100"),
    ({"noise.force_z_clip": [5.0, 1.0]}, "noise.force_z_clip", "[5, 1]", "lo < hi"),
    ({"noise.force_z_clip": [5.0, 10.0]}, "noise.force_z_clip", "[5, 10]", "holding 0"),
    ({"bounds.high": [0.0] * 12}, "bounds.high[2]", "0", "> bounds.low[2] = 115"),
    ({"start.mode": "exact"}, "start.pose", "nothing (null)", "when start.mode is 'exact'"),
    (
        {"start.mode": "exact", "start.pose": [0, 0, 110, 0, 0, 0]},
        "start.pose",
        "[0, 0, 110, 0, 0, 0]",
        "shallower than episode.goal_depth = 40",
    ),
    (
        {"pegs.positions": [[0.0, 0.0], [20.0, 0.0]]},
        "pegs.positions[1]",
        "peg 1 overlaps peg 0",
        "at least 29.96 mm apart",
    ),
    (
        {"holes.offsets": [[0.0, 0.0], [-180.0, 0.0]]},
        "holes.offsets[1]",
        "hole 1 overlaps hole 0",
        "at least 30 mm apart",
    ),
    (
        {"holes.chamfer": 90.0},
        "holes.diameter",
        "hole 1 overlaps hole 0",
        "at least 210 mm apart",
    ),
    (
        {"pegs.positions": [[-14.0, 0.0], [14.0, 0.0]], "pegs.diameter": 20.0},
        "holes.diameter",
        "hole 1 overlaps hole 0",
        "at least 30 mm apart",
    ),
]


@pytest.mark.parametrize(("overrides", "key", "found", "allowed"), CASES)
def test_one_line_error_names_file_key_found_allowed(overrides, key, found, allowed):
    message = error_of("dual_peg", **overrides)
    head, _, rest = message.partition(" with overrides ")
    assert head.endswith("conf/task/dual_peg.yaml")
    assert f": {key}: " in rest, message
    detail = rest.split(f": {key}: ", 1)[1]
    assert found in detail.split("allowed:")[0], message
    assert allowed in detail, message


def test_did_you_mean_hints():
    assert "(did you mean 'friction'?)" in error_of("dual_peg", **{"contact.fricton": 0.1})
    assert "(did you mean 'contact'?)" in error_of("dual_peg", **{"contactt.friction": 0.1})
    assert "(did you mean 'random'?)" in error_of("dual_peg", **{"start.mode": "randon"})
    assert "(did you mean 'additive'?)" in error_of("dual_peg", **{"noise.sensor.kind": "addtive"})


def test_overrides_with_double_underscore_and_on_a_loaded_task():
    t = load_task("dual_peg", episode__k_max=7, **{"start.xy": 0.2})
    assert t.k_max == 7 and t.start_xy == 0.2
    t2 = load_task(t, **{"contact.friction": 0.1})
    assert t2.friction == 0.1 and t2.k_max == 7 and t.friction == 0.01
    message = error_of(t, **{"contact.friction": NAN})
    assert "dual_peg.yaml with overrides episode.k_max=7" in message
    assert "contact.friction=nan: contact.friction: found the number nan" in message


def write(tmp_path, text: str, name: str = "task.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_nan_and_inf_in_the_file(tmp_path):
    raw = dual_peg_raw()
    text = yaml.safe_dump(raw).replace("max_force: 150.0", "max_force: .nan")
    message = error_of(write(tmp_path, text))
    assert message.startswith(str(tmp_path / "task.yaml"))
    assert "episode.max_force: found the number nan; allowed: a finite number" in message
    text = yaml.safe_dump(raw).replace("translation: 0.005", "translation: .inf")
    message = error_of(write(tmp_path, text))
    assert "noise.action.translation: found the number inf; allowed: a finite number" in message


def test_wrong_types_and_missing_keys_in_the_file(tmp_path):
    raw = dual_peg_raw()
    raw["contact"] = [200.0, 0.01]
    message = error_of(write(tmp_path, yaml.safe_dump(raw)))
    assert "task.yaml: contact: found a list of 2; allowed: a mapping" in message
    raw = dual_peg_raw()
    del raw["episode"]["k_max"]
    assert "task.yaml: episode.k_max: missing key" in error_of(write(tmp_path, yaml.safe_dump(raw)))
    assert "task.yaml: found nothing (null); allowed: a mapping" not in error_of(
        write(tmp_path, "pegs: 1\n")
    )
    assert ": pegs: found the number 1; allowed: a mapping" in error_of(
        write(tmp_path, "pegs: 1\n")
    )
    assert "found a list of 1; allowed: a mapping" in error_of(write(tmp_path, "- 1\n"))


def test_yaml_syntax_error_and_duplicate_key_name_file_and_line(tmp_path):
    message = error_of(write(tmp_path, "pegs: {positions: [1, 2\nholes: 3\n"))
    assert str(tmp_path / "task.yaml") in message and "line" in message and "YAML" in message
    message = error_of(write(tmp_path, "pegs: 1\nholes: 2\npegs: 3\n"))
    assert "task.yaml, line 3: pegs: duplicate key (first given at line 1)" in message


def test_hydra_config_with_a_deleted_key_and_a_bad_interpolation():
    cfg = OmegaConf.create(dual_peg_raw())
    del cfg.episode["k_max"]  # what `~task.episode.k_max` does
    message = error_of(cfg, source="conf/task/dual_peg.yaml")
    assert message == "conf/task/dual_peg.yaml: episode.k_max: missing key"
    cfg = OmegaConf.create(dual_peg_raw())
    del cfg.start["pose"]  # an optional key: deleting it is fine
    assert load_task(cfg, source="x").start_pose is None
    cfg.episode.max_force = "${nope}"
    message = error_of(cfg, source="conf/task/dual_peg.yaml")
    assert message.startswith("conf/task/dual_peg.yaml: episode.max_force: cannot be resolved")


def test_name_lookup_user_folder_first_and_not_found_lists_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MDDPG_CONFIG_PATH", raising=False)
    (tmp_path / "conf" / "task").mkdir(parents=True)
    raw = dual_peg_raw()
    raw["name"] = "mine"
    raw["episode"]["k_max"] = 9
    (tmp_path / "conf" / "task" / "my_task.yaml").write_text(yaml.safe_dump(raw))
    (tmp_path / "conf" / "task" / "dual_peg.yaml").write_text(yaml.safe_dump(raw))
    assert load_task("my_task").k_max == 9
    assert load_task("dual_peg").k_max == 9  # the user's copy shadows the shipped one
    message = error_of("my_tsak")
    assert "task 'my_tsak'" in message and "(did you mean 'my_task'?)" in message
    assert "conf/task" in message and "single_peg" in message  # where it looked, what exists


def test_start_pose_with_random_mode_warns():
    with pytest.warns(TaskConfigWarning, match=r"start\.pose: given, but start\.mode is 'random'"):
        t = load_task("dual_peg", **{"start.pose": [0, 0, 159, 0, 0, 0]})
    assert t.start_pose == (0.0, 0.0, 159.0, 0.0, 0.0, 0.0) and t.start_mode == "random"


@pytest.mark.parametrize(
    ("overrides", "what"),
    [
        ({"holes.depth": 120.0}, r"bounds\.high\[2\] = 165 below 179\.9 \(from episode\.goal"),
        ({"episode.goal_depth": 50.0}, r"bounds\.low\[2\] = 115 above 110 \(from episode\.goal"),
        (
            {"start.xy": 3.0},
            r"bounds\.low\[0\] = -2 above -3 \(from start\.xy\); bounds\.high\[0\]",
        ),
        ({"start.robustness.rotate_z": 5.0}, r"bounds\.high\[5\] = 2 below 5 \(from start\.angles"),
    ],
)
def test_bounds_that_miss_the_episode_warn_once_with_the_consequence(overrides, what):
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        load_task("dual_peg", **overrides)
    assert len(seen) == 1 and seen[0].category is TaskConfigWarning
    message = str(seen[0].message)
    assert ": bounds: the episodes reach values outside the bounds: " in message
    assert re.search(what, message), message
    assert message.endswith("the normalised observation saturates at -1 or +1 there")
    assert seen[0].filename == __file__  # points at the caller of load_task


def test_no_start_pose_in_contact_is_a_task_error_naming_the_start_keys():
    t = load_task("dual_peg", **{"start.min_force": 140.0, "start.max_tries": 3})
    with pytest.raises(TaskConfigError) as info:
        sample_start(t, Geometry.from_task(t), np.random.default_rng(0), 5)
    message = str(info.value)
    assert message.startswith(f"{t.source}: start: no start pose in contact")
    for key in (
        "start.xy",
        "start.depth",
        "start.angles",
        "start.min_force = 140",
        "max_tries = 3",
    ):
        assert key in message
    assert "allowed:" in message and "\n" not in message


def test_reset_options_are_checked():
    t = load_task("dual_peg")
    geom, rng = Geometry.from_task(t), np.random.default_rng(0)
    with pytest.raises(
        EnvArgumentError, match=r"reset options: start: .*'robustnes'.*did you mean"
    ):
        sample_start(t, geom, rng, 1, "robustnes")
    with pytest.raises(EnvArgumentError, match=r"pose: found \[0, 0, nan.*6 finite numbers"):
        sample_start(t, geom, rng, 1, None, [0.0, 0.0, math.nan, 0, 0, 0])
    with pytest.raises(EnvArgumentError, match=r"pose: found \[1, 2\]"):
        sample_start(t, geom, rng, 1, None, np.array([1.0, 2.0]))
    with pytest.raises(EnvArgumentError, match=r"start: .*no start\.pose"):
        sample_start(t, geom, rng, 1, "exact")
    p = sample_start(t, geom, rng, 2, "random", np.array(t.nominal_pose(1.0)))  # a pose wins
    np.testing.assert_array_equal(p, [t.nominal_pose(1.0)] * 2)


def test_not_a_task():
    assert "found the number 3; allowed: a task name" in error_of(3)


def test_start_pose_depth_check_matches_the_simulator():
    """The exact-pose check computes each tip's depth as the contact model does."""
    t = load_task("dual_peg")
    pose = [0.3, -0.2, t.nominal_pose(5.0)[2], 1.5, -2.0, 0.7]
    depths = forces_one(Geometry.from_task(t), pose)[1]
    mine = tip_depths(pose, t.peg_xy, t.tool_point_height, t.hole_depth)
    np.testing.assert_allclose(mine, depths, rtol=0, atol=1e-9)
    # tilted about y: one tip deeper than the other; the shallower one decides (as success does)
    exact = {"start.mode": "exact", "start.pose": pose, "start.depth": [0.1, 0.2]}
    load_task(t, **{"episode.goal_depth": min(depths) + 0.01, **exact})
    message = error_of(t, **{"episode.goal_depth": min(depths) - 0.01, **exact})
    assert ": start.pose: found [0.3, -0.2" in message


def test_check_pose_refuses_an_exact_start_at_or_beyond_the_goal() -> None:
    """eval.pose / mddpg-eval's pose / mddpg-plot-episode's pose get start.pose's check: tips
    5 mm deep pass (goal 40 mm), tips at the goal depth or deeper are one error naming the
    source and key."""
    t = load_task("dual_peg")
    t.check_pose(None, "src")
    t.check_pose(t.nominal_pose(5.0), "src")
    with pytest.raises(ConfigError) as err:
        t.check_pose(t.nominal_pose(40.0), "conf/eval.yaml", "pose")
    assert str(err.value) == (
        "conf/eval.yaml: pose: found [0, 0, 120, 0, 0, 0] (every tip 40 mm or more deep); "
        "allowed: a pose with a tip shallower than task dual_peg's episode.goal_depth = 40 (a "
        "start at or beyond the goal would count as a 1-step success)"
    )
