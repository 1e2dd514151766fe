"""A compliant mount between the commanded flange pose and the pegs (issue 8, item 1)."""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.control import PForceController
from mddpg.control.p_force import DirectActionMap
from mddpg.envs import BatchedPegInHole, TaskConfigError, load_task
from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv

NO_NOISE = {
    "noise.action.translation": 0.0,
    "noise.action.rotation": 0.0,
    "noise.sensor.force": 0.0,
    "noise.sensor.moment": 0.0,
}
STIFF_ROT = 1e9  # Nm/deg: rotations of the mount held (a hand computation of translations)


def mount(x=50.0, y=50.0, z=20.0, r=20.0, **extra) -> dict:
    stiffness = {"x": x, "y": y, "z": z, "rx": r, "ry": r, "rz": r}
    return {"contact.mount": {"stiffness": stiffness, **extra}}


def compliant(name: str, ea: float | None = None, noise: bool = False, **m) -> object:
    over = {**mount(**m), "contact.axial_stiffness": ea}
    return load_task(name, **over, **({} if noise else NO_NOISE))


def one_step(task, start, action):
    """Batched and scalar results of one direct step from an exact start."""
    sim = BatchedPegInHole(task, DirectActionMap(), 1, seed=0)
    sim.reset(pose=start)
    _, _, _, _, info = sim.step(np.array([action], dtype=float))
    env = PegInHoleEnv(task, DirectActionMap())
    env.reset(seed=0, options={"pose": start})
    obs, _, _, _, info_one = env.step(np.array(action, dtype=float))
    np.testing.assert_allclose(obs, sim.obs()[0], rtol=0, atol=1e-9)
    return sim, info, env, info_one


def test_a_peg_pressed_on_a_top_face_settles_where_the_springs_balance() -> None:
    """One peg 1.7 mm off its hole's axis touches the top face; commanded p = 1 mm down, the
    face (E_a = 100 N/mm) and the mount (k_z = 20 N/mm) in series: the pegs stop d = E_a p /
    (k_z + E_a) = 0.8333 mm above the command, the sensor reads k_z d = 16.667 N."""
    ea, kz, p = 100.0, 20.0, 1.0
    task = compliant("single_peg", ea=ea, z=kz, r=STIFF_ROT)
    start = task.nominal_pose(0.0)
    start[0] = 1.7
    sim, info, env, info_one = one_step(task, start, [0.0, 0.0, -p, 0.0, 0.0, 0.0])
    d = ea * p / (kz + ea)
    assert sim.defl[0, 2] == pytest.approx(d, rel=1e-4)
    assert sim.fm[0, 2] == pytest.approx(kz * d, rel=1e-4)
    assert abs(sim.fm[0, 0]) < 1e-6 and abs(sim.fm[0, 1]) < 1e-6
    # the observation reports the commanded pose; the pegs are d higher
    assert sim.pose[0, 2] == pytest.approx(start[2] - p, abs=1e-12)
    assert sim.peg_pose[0, 2] == pytest.approx(start[2] - p + d, rel=1e-9)
    assert info["solve_converged"][0] and info["solve_residual"][0] <= 1.0
    assert info_one["solve_converged"] and info_one["solve_iters"] == info["solve_iters"][0]
    assert env.peg_pose[2] == pytest.approx(sim.peg_pose[0, 2], abs=1e-9)


def test_the_axial_stiffness_is_separate_from_the_walls() -> None:
    """Rigid mount, the same face contact: Fz = E_a * p with E_a = 50 N/mm, not E = 200."""
    task = load_task("single_peg", **{"contact.axial_stiffness": 50.0}, **NO_NOISE)
    start = task.nominal_pose(0.0)
    start[0] = 1.7
    sim = BatchedPegInHole(task, DirectActionMap(), 1, seed=0)
    sim.reset(pose=start)
    sim.step(np.array([[0.0, 0.0, -0.5, 0.0, 0.0, 0.0]]))
    assert sim.fm[0, 2] == pytest.approx(50.0 * 0.5, rel=1e-12)


def test_two_pegs_share_the_load() -> None:
    """Both pegs of dual_peg on their faces: two springs E_a in parallel, in series with k_z:
    d = 2 E_a p / (k_z + 2 E_a), force k_z d, each peg carries half."""
    ea, kz, p = 100.0, 30.0, 0.6
    task = compliant("dual_peg", ea=ea, z=kz, r=STIFF_ROT)
    start = task.nominal_pose(0.0)
    start[0] = 1.7
    sim, info, _, _ = one_step(task, start, [0.0, 0.0, -p, 0.0, 0.0, 0.0])
    d = 2 * ea * p / (kz + 2 * ea)
    assert sim.defl[0, 2] == pytest.approx(d, rel=1e-4)
    assert sim.fm[0, 2] == pytest.approx(kz * d, rel=1e-4)
    assert info["solve_converged"][0]


def test_a_lateral_wall_contact_settles_where_the_springs_balance() -> None:
    """A peg 5 mm in its hole (clearance c = 0.02 mm) commanded s = 0.1 mm sideways: the wall
    (E = 200 N/mm) and the mount (k_x = 50 N/mm) in series, d_x = -E (s - c) / (k_x + E)."""
    e, kx, s, c = 200.0, 50.0, 0.1, 0.02
    task = compliant("single_peg", x=kx, r=STIFF_ROT)
    start = task.nominal_pose(5.0)
    sim, info, _, _ = one_step(task, start, [s, 0.0, 0.0, 0.0, 0.0, 0.0])
    d = -e * (s - c) / (kx + e)
    assert sim.defl[0, 0] == pytest.approx(d, rel=1e-3)
    assert sim.fm[0, 0] == pytest.approx(kx * d, rel=1e-3)
    assert info["solve_converged"][0]


def test_a_tiny_max_iter_is_flagged_not_hidden() -> None:
    """With max_iter = 1 a step into a wall cannot converge: the flag says so, the residual is
    above 1, and the sensor reads the spring of the iterate kept (K d), in both paths."""
    task = compliant("single_peg", x=50.0, r=STIFF_ROT, max_iter=1)
    start = task.nominal_pose(5.0)
    sim, info, _, info_one = one_step(task, start, [0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert not info["solve_converged"][0] and not info_one["solve_converged"]
    assert info["solve_residual"][0] > 1.0 and info["solve_iters"][0] == 1
    assert info_one["solve_residual"] == pytest.approx(info["solve_residual"][0], rel=1e-9)
    np.testing.assert_allclose(sim.fm[0], sim.defl[0] * sim.mount.k, rtol=1e-12)
    # enough iterations: converged, same step
    ok = compliant("single_peg", x=50.0, r=STIFF_ROT, max_iter=20)
    _, info_ok, _, _ = one_step(ok, start, [0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert info_ok["solve_converged"][0] and info_ok["solve_iters"][0] > 1


def _episode(task, n: int = 1, seed: int = 3) -> list[np.ndarray]:
    sim = BatchedPegInHole(task, PForceController(), n, seed=seed)
    obs = [sim.reset()[0]]
    for _ in range(task.k_max):
        o, _, term, trunc, _ = sim.step(np.zeros((n, 6)))
        obs.append(o)
        if (term | trunc).all():
            break
    return obs


def test_no_mount_is_bit_identical_to_the_rigid_model() -> None:
    """``contact.mount: null`` and ``contact.axial_stiffness`` equal to the wall stiffness (or
    null) give the rigid model's episode bit for bit (the P controller, sensor and action
    noise on)."""
    base = _episode(load_task("dual_peg"), n=16)
    for over in ({"contact.mount": None}, {"contact.axial_stiffness": 200.0}):
        other = _episode(load_task("dual_peg", **over), n=16)
        assert len(other) == len(base)
        for a, b in zip(base, other, strict=True):
            assert np.array_equal(a, b)
    sim = BatchedPegInHole(load_task("dual_peg"), PForceController(), 2, seed=0)
    _, info = sim.reset()
    assert sim.mount is None and "solve_converged" not in info


def test_scalar_and_batched_paths_agree_on_a_compliant_episode() -> None:
    """The P controller with sensor and action noise on a compliant dual_peg: the one-env path
    and a batch of one draw the same numbers and give the same episode to 1e-9."""
    task = compliant("dual_peg", ea=100.0, noise=True)
    sim = BatchedPegInHole(task, PForceController(), 1, seed=7)
    env = PegInHoleEnv(task, PForceController())
    o_b, _ = sim.reset(seed=7)
    o_s, _ = env.reset(seed=7)
    np.testing.assert_allclose(o_s, o_b[0], rtol=0, atol=1e-9)
    for _ in range(task.k_max):
        o_b, _, tb, trb, ib = sim.step(np.zeros((1, 6)))
        o_s, _, ts, trs, is_ = env.step(np.zeros(6))
        np.testing.assert_allclose(o_s, o_b[0], rtol=0, atol=1e-9)
        assert is_["solve_iters"] == ib["solve_iters"][0]
        assert is_["solve_converged"] == ib["solve_converged"][0]
        assert ts == tb[0] and trs == trb[0]
        if ts or trs:
            break


def test_the_p_controller_no_longer_jumps_past_the_limit_on_a_face() -> None:
    """dual_peg with both pegs over their faces: the P controller's free descent (Kp_z F_ref =
    2 mm) breaks the 150 N limit in one step on the rigid model (2 mm * 2 pegs * 200 N/mm).
    With a soft mount (k_z = 20 N/mm, loop gain Kp_z k_eff = 0.02 * 19.05 < 2) it settles
    on F_ref = 100 N without a failure."""
    start = load_task("dual_peg").nominal_pose(-0.01)
    start[0] = 1.7
    rigid = BatchedPegInHole(load_task("dual_peg", **NO_NOISE), PForceController(), 1, seed=0)
    rigid.reset(pose=start)
    _, _, term, _, info = rigid.step(np.zeros((1, 6)))
    assert term[0] and info["reason_code"][0] == 2  # force_limit at the first step
    task = compliant("dual_peg", ea=200.0, z=20.0)
    sim = BatchedPegInHole(task, PForceController(), 1, seed=0)
    sim.reset(pose=start)
    fz = []
    for _ in range(25):
        _, _, term, _, info = sim.step(np.zeros((1, 6)))
        assert not term[0], info["reason_code"]
        assert info["solve_converged"][0]
        fz.append(sim.fm[0, 2])
    assert max(fz) < 150.0
    assert fz[-1] == pytest.approx(100.0, abs=1.0)
    assert all(b >= a - 1e-6 for a, b in zip(fz, fz[1:], strict=False))  # no overshoot


def test_the_vector_env_reports_the_solve_after_an_autoreset() -> None:
    task = compliant("dual_peg", ea=100.0, noise=True)
    venv = PegInHoleVectorEnv(task, PForceController(), num_envs=4)
    venv.reset(seed=0)
    seen_reset = False
    for _ in range(task.k_max + 2):
        done_before = venv._done.copy()
        _, _, _, _, info = venv.step(np.zeros((4, 6)))
        assert info["solve_converged"].dtype == bool
        if done_before.any():
            seen_reset = True
            assert info["solve_converged"][done_before].all()
            assert (info["solve_iters"][done_before] == 0).all()
    assert seen_reset


@pytest.mark.parametrize(
    ("over", "key", "found"),
    [
        ({"contact.mount.stiffness.z": float("nan")}, "contact.mount.stiffness.z", "nan"),
        ({"contact.mount.stiffness.rx": 0}, "contact.mount.stiffness.rx", "0"),
        ({"contact.mount.tol.force": -1.0}, "contact.mount.tol.force", "-1"),
        ({"contact.mount.max_iter": 0}, "contact.mount.max_iter", "0"),
        ({"contact.axial_stiffness": 0.0}, "contact.axial_stiffness", "0"),
    ],
)
def test_mount_values_are_checked(over: dict, key: str, found: str) -> None:
    base = mount()["contact.mount"]
    with pytest.raises(TaskConfigError) as exc:
        load_task("dual_peg", **{"contact.mount": base}, **over)
    msg = str(exc.value)
    assert f"{key}: found" in msg and found in msg and "allowed" in msg and "dual_peg" in msg


def test_unknown_mount_keys_are_named() -> None:
    with pytest.raises(
        TaskConfigError, match=r"contact\.mount\.stifness: unknown key.*'stiffness'"
    ):
        load_task("dual_peg", **{"contact.mount": {"stifness": {}}})
    with pytest.raises(TaskConfigError, match=r"contact\.mount\.stiffness\.rx: missing key"):
        load_task("dual_peg", **{"contact.mount": {"stiffness": {"x": 1, "y": 1, "z": 1}}})
