"""The safety layer on hand-computed cases: clamp, workspace, prediction, limits, retreat."""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.robot.safety import SafetyConfig, SafetyLayer
from mddpg.schema import ConfigError, validate

RAW = {
    "max_force": 80.0,
    "max_moment": 5.0,
    "step_limit": {"x": 0.5, "y": 0.5, "z": 1.0, "rx": 0.2, "ry": 0.2, "rz": 0.2},
    "workspace": {"x": 2.0, "y": 2.0, "z_below": 45.0, "z_above": 5.0, "rx": 1.0, "ry": 1.0,
                  "rz": 2.0},
    "stiffness": {"x": 50.0, "y": 50.0, "z": 30.0, "rx": 20.0, "ry": 20.0, "rz": 20.0},
    "retreat": 3.0,
}  # fmt: skip

START = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
FREE = np.zeros(6)


def layer(**changes) -> SafetyLayer:
    s = SafetyLayer(validate(SafetyConfig, {**RAW, **changes}, "robot.safety"))
    assert s.start(START, FREE) == ""
    return s


def test_motion_is_clamped_per_axis():
    v = layer().vet(START, FREE, np.array([0.9, -0.1, -3.0, 0.5, 0.0, -0.05]))
    np.testing.assert_allclose(v.motion, [0.5, -0.1, -1.0, 0.2, 0.0, -0.05])
    assert v.clamped and v.stop == ""


def test_motion_is_cut_at_the_workspace():
    s = layer()
    pose = START + np.array([1.8, 0.0, -44.5, 0.0, 0.0, 0.0])
    v = s.vet(pose, FREE, np.array([0.5, 0.0, -1.0, 0, 0, 0]))
    np.testing.assert_allclose(v.motion, [0.2, 0.0, -0.5, 0, 0, 0], atol=1e-12)


def test_prediction_refuses_a_push_over_the_limit():
    s = layer()
    fm = np.array([0.0, 0.0, 60.0, 0, 0, 0])
    # F'z = 60 - 30 * (-0.5) = 75 <= 80: allowed; -1.0 mm: 90 > 80: refused
    assert s.vet(START, fm, np.array([0, 0, -0.5, 0, 0, 0])).stop == ""
    v = s.vet(START, fm, np.array([0, 0, -1.0, 0, 0, 0]))
    assert v.motion is None and v.stop == "predicted_force"
    # moving away from the contact is always allowed
    assert s.vet(START, fm, np.array([0, 0, 1.0, 0, 0, 0])).stop == ""


def test_prediction_of_moments():
    s = layer()
    fm = np.array([0, 0, 0, 0, 0, 4.0])  # Mz' = 4 - 20 * (-0.1) = 6 > 5
    assert s.vet(START, fm, np.array([0, 0, 0, 0, 0, -0.1])).stop == "predicted_moment"
    assert s.vet(START, fm, np.array([0, 0, 0, 0, 0, -0.04])).stop == ""


def test_the_stiffness_estimate_learns_a_stiffer_contact():
    s = layer()
    assert s.check(START, FREE) == ""
    pose = START + np.array([0, 0, -0.1, 0, 0, 0])
    assert s.check(pose, np.array([0, 0, 20.0, 0, 0, 0])) == ""  # 200 N/mm seen
    assert s.k[2] == pytest.approx(200.0)
    # now 20 - 200 * (-0.4) = 100 > 80
    assert s.vet(pose, np.array([0, 0, 20.0, 0, 0, 0]), np.array([0, 0, -0.4, 0, 0, 0])).stop
    s.start(START, FREE)
    assert s.k[2] == pytest.approx(30.0)  # each episode starts from the configured estimate


def test_readings_beyond_limits_or_not_finite_stop():
    s = layer()
    assert s.check(START, np.array([0, 0, 80.5, 0, 0, 0])) == "force_limit"
    assert s.check(START, np.array([0, 0, 0, 5.2, 0, 0])) == "moment_limit"
    assert s.check(START, np.array([0, np.nan, 0, 0, 0, 0])) == "sensor_fault"
    assert s.check(START + np.array([3.0, 0, 0, 0, 0, 0]), FREE) == "workspace"
    assert s.vet(START, FREE, np.array([np.inf, 0, 0, 0, 0, 0])).stop == "invalid_action"


def test_a_reading_just_past_a_face_is_the_robots_execution_error():
    """A motion cut to the face lands past it by the robot's execution error (a few um): not
    a workspace stop unless beyond ``workspace_tolerance`` (mm, deg; before: 1e-6)."""
    s = layer()
    face = START + np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert s.check(face + np.array([0.009, 0, 0, 0, 0, 0]), FREE) == ""
    assert s.check(face + np.array([0.031, 0, 0, 0, 0, 0]), FREE) == "workspace"
    turned = START + np.array([0, 0, 0, 0, 0, 2.0])  # rz face, 0.01 deg tolerance
    assert s.check(turned + np.array([0, 0, 0, 0, 0, 0.009]), FREE) == ""
    assert s.check(turned + np.array([0, 0, 0, 0, 0, 0.011]), FREE) == "workspace"
    exact = layer(workspace_tolerance=[0.0, 0.0])
    assert exact.check(face + np.array([1e-9, 0, 0, 0, 0, 0]), FREE) == "workspace"
    with pytest.raises(
        ConfigError, match="workspace_tolerance: found \\[-0.1, 0.01\\]; allowed: two numbers >= 0"
    ):
        layer(workspace_tolerance=[-0.1, 0.01])


def test_retreat_is_split_into_steps_and_stays_in_the_box():
    s = layer()
    deep = START + np.array([0, 0, -10.0, 0, 0, 0])
    steps = s.retreat_motion(deep)
    assert [m[2] for m in steps] == [1.0, 1.0, 1.0]
    near_top = START + np.array([0, 0, 4.5, 0, 0, 0])
    assert [m[2] for m in s.retreat_motion(near_top)] == [pytest.approx(0.5)]


def test_config_mistakes_are_one_line():
    with pytest.raises(ConfigError, match="robot.safety: retreat: found 9.0 mm, more than"):
        validate(SafetyConfig, {**RAW, "retreat": 9.0}, "robot.safety")
    with pytest.raises(ConfigError, match="step_limit.z"):
        validate(SafetyConfig, {**RAW, "step_limit": {**RAW["step_limit"], "z": -1}}, "x")
