"""Contact continuity: surfaces are met in the order the tip reaches them (issue 8, item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.envs import load_task
from mddpg.envs.sim import BatchedPegInHole, Geometry, forces_batch_state, forces_one_state
from mddpg.registration import make_env

NO_NOISE = {
    "noise.action.translation": 0.0,
    "noise.action.rotation": 0.0,
    "noise.sensor.force": 0.0,
    "noise.sensor.moment": 0.0,
}


def test_a_tip_commanded_through_a_top_face_meets_the_face() -> None:
    """Hand-computed: one peg (r = 14.98 mm) 1.7 mm off the axis of its hole (R = 15 mm) stands
    0.0 mm above the face; commanded 2 mm down it is 2 mm into the face: Fz = E * 2 = 400 N up,
    no lateral force. Without continuity the least penetration (1.68 mm into the wall) would
    push it sideways into the hole."""
    task = load_task("single_peg", **NO_NOISE)
    geom = Geometry.from_task(task)
    start = np.array([task.nominal_pose(0.0)])
    start[0, 0] = 1.7
    _, _, was_in = forces_batch_state(geom, start)  # a start: no history, inferred
    assert was_in[0, 0] == 0.0  # over the face, not in the hole
    down = start.copy()
    down[0, 2] -= 2.0
    fm, depths, now_in = forces_batch_state(geom, down, np.array([[0.0, 0.0, -2.0]]), was_in)
    assert fm[0, 2] == pytest.approx(200.0 * 2.0, rel=1e-9)
    assert abs(fm[0, 0]) < 1e-9 and abs(fm[0, 1]) < 1e-9
    assert now_in[0, 0] == 0.0
    # without the history (a start pose there), the least penetration is the wall's
    fm_inferred, _, _ = forces_batch_state(geom, down)
    assert abs(fm_inferred[0, 0]) > 100.0 and abs(fm_inferred[0, 2]) < 50.0


def test_a_peg_in_its_hole_cannot_leave_through_a_wall() -> None:
    """A peg 0.3 mm into its hole pushed 0.5 mm sideways: 0.48 mm into the wall (lateral force
    E * 0.48 = 96 N back towards the axis); without continuity the top face (0.3 mm) would win
    and push the peg up and out."""
    task = load_task("single_peg", **NO_NOISE)
    geom = Geometry.from_task(task)
    inside = np.array([task.nominal_pose(0.3)])
    _, _, was_in = forces_batch_state(geom, inside)
    assert was_in[0, 0] == 1.0
    pushed = inside.copy()
    pushed[0, 0] += 0.5
    fm, _, now_in = forces_batch_state(geom, pushed, np.array([[0.5, 0.0, 0.0]]), was_in)
    assert fm[0, 0] == pytest.approx(-200.0 * 0.48, rel=1e-6)
    assert now_in[0, 0] == 1.0
    fm_inferred, _, _ = forces_batch_state(geom, pushed)
    assert fm_inferred[0, 2] == pytest.approx(200.0 * 0.3, rel=1e-6)  # the old rule: out the top


def test_scalar_and_batched_paths_carry_the_same_state() -> None:
    task = load_task("dual_peg", **NO_NOISE)
    geom = Geometry.from_task(task)
    rng = np.random.default_rng(0)
    poses = np.array(task.nominal_pose(0.2)) + rng.uniform(-0.3, 0.3, size=(64, 6)) * [
        1, 1, 1, 0.05, 0.05, 0.05
    ]  # fmt: skip
    was = rng.choice([-1.0, 0.0, 1.0], size=(64, task.n_pegs))
    fm, depths, now = forces_batch_state(geom, poses, np.zeros((64, 3)), was)
    for i in range(64):
        f1, d1, n1 = forces_one_state(geom, poses[i].tolist(), (0.0, 0.0, 0.0), was[i].tolist())
        np.testing.assert_allclose(fm[i], f1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(depths[i], d1, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(now[i], n1)


def test_the_envs_keep_the_state_across_steps_and_resets() -> None:
    task = load_task("single_peg", **NO_NOISE)
    sim = BatchedPegInHole(task, make_env(task=task).unwrapped.action_map, num_envs=2, seed=0)
    pose = task.nominal_pose(0.0)
    pose[0] = 1.7  # on the face
    sim.reset(pose=pose)
    assert sim.in_hole.tolist() == [[0.0], [0.0]]
    sim.step(np.zeros((2, 6)))  # the P controller presses into the face: it stays out
    assert sim.in_hole.tolist() == [[0.0], [0.0]]
    sim.reset(mask=np.array([True, False]), pose=task.nominal_pose(1.0))
    assert sim.in_hole.tolist() == [[1.0], [0.0]]
    env = make_env(task=task)
    env.reset(seed=0, options={"pose": pose})
    assert env.unwrapped.in_hole == [0.0]
