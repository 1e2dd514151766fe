"""The success rule: every peg at least ``goal_depth`` deep (the shallowest peg decides).

Catches: depth taken over the deepest instead of the shallowest peg (success with one peg home),
a goal shifted by a millimetre, success counted at a pose that breaks a limit.
"""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.registration import make_env

# 0.5 mm radial clearance so a tilted pair of pegs stays free of the walls; no noise
LOOSE = {
    "holes.diameter": 31.0,
    "noise.action.translation": 0.0,
    "noise.action.rotation": 0.0,
    "noise.sensor.force": 0.0,
    "noise.sensor.moment": 0.0,
}


def step_at(pose: list[float]):
    """One zero-motion step (direct pose increments) from an exact pose; returns info."""
    env = make_env(task="dual_peg", controller=None, reward_fn="zero", task_overrides=LOOSE)
    env.reset(seed=0, options={"pose": pose})
    _, _, terminated, _, info = env.step(np.zeros(6))
    return env, info, terminated


def pose_with_depths(env_goal: float, mean_depth: float, tilt_deg: float) -> list[float]:
    task = make_env(task="dual_peg", controller=None, reward_fn="zero", task_overrides=LOOSE).task
    p = task.nominal_pose(mean_depth)
    p[4] = tilt_deg  # about Y: the peg at x = +100 mm rises, the one at x = -100 mm sinks
    return p


def test_one_peg_home_is_not_a_success() -> None:
    env, info, terminated = step_at(pose_with_depths(40.0, 40.05, 0.2))  # depths ~40.4 / ~39.7
    depths = np.asarray(info["peg_depth"], dtype=float)
    goal = env.task.goal_depth
    assert depths.max() > goal > depths.min()  # one peg home, the other short of the goal
    assert info["depth"] == pytest.approx(depths.min())
    assert not info["success"] and not terminated
    assert info["f_max"] < env.task.max_force  # not a limit either: simply not there yet


def test_every_peg_home_is_a_success_at_the_goal_not_a_millimetre_deeper() -> None:
    env, info, terminated = step_at(pose_with_depths(40.0, 40.3, 0.0))  # both 0.3 mm past
    depths = np.asarray(info["peg_depth"], dtype=float)
    goal = env.task.goal_depth
    assert goal <= depths.min() < goal + 1.0
    assert info["success"] and terminated and info["reason"] == "success"


def test_just_short_of_the_goal_is_not_a_success() -> None:
    env, info, terminated = step_at(pose_with_depths(40.0, 39.99, 0.0))
    assert np.asarray(info["peg_depth"], dtype=float).max() < env.task.goal_depth
    assert not info["success"] and not terminated


def test_the_batched_core_uses_the_same_rule() -> None:
    """The vector env (batched core) decides success with the same shallowest-peg rule."""
    import gymnasium

    vec = gymnasium.make_vec(
        "mddpg/PegInHole-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        controller=None,
        reward_fn="zero",
        task_overrides=LOOSE,
    )
    poses = [
        pose_with_depths(40.0, 40.05, 0.2),  # one peg home
        pose_with_depths(40.0, 40.3, 0.0),  # both home
        pose_with_depths(40.0, 39.99, 0.0),  # both just short
    ]
    results = []
    for p in poses:
        vec.reset(seed=0, options={"pose": p})
        _, _, terminated, _, info = vec.step(np.zeros((3, 6)))
        results.append(bool(info["success"][0]))
    assert results == [False, True, False]
