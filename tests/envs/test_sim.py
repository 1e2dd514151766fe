"""Episodes: terminations, seeds, batched vs one-by-one, task variants."""

import numpy as np
import pytest

from mddpg.control import DirectActionMap, PForceController
from mddpg.envs import (
    REASONS,
    BatchedPegInHole,
    Geometry,
    StepData,
    forces_batch,
    load_task,
)
from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv

QUIET = {"noise.sensor.kind": "none", "noise.action.translation": 0.0, "noise.action.rotation": 0.0}
VARIANTS = ["dual_peg", "dual_peg_authors", "single_peg", "triple_peg", "quad_peg"]


def run(env, action=None, **reset):
    action = np.zeros(6) if action is None else action
    env.reset(**reset)
    while True:
        obs, r, term, trunc, info = env.step(action)
        if term or trunc:
            return info


def test_success_with_p_controller():
    env = PegInHoleEnv(load_task("dual_peg"), PForceController())
    info = run(env, seed=0)
    assert info["reason"] == "success" and info["success"]
    assert info["depth"] >= 40.0 and info["steps"] < 25


def test_force_limit_failure():
    t = load_task("dual_peg", **QUIET)
    env = PegInHoleEnv(t, DirectActionMap())
    info = run(env, np.array([1.0, 0, 0, 0, 0, 0]), options={"pose": t.nominal_pose(5.0)})
    assert info["reason"] == "force_limit" and info["failed"] and not info["success"]
    assert info["f_max"] > t.max_force and info["steps"] == 1


def test_moment_limit_failure():
    t = load_task("dual_peg", **QUIET)
    env = PegInHoleEnv(t, DirectActionMap())
    info = run(env, np.array([0, 0, 0, 0, 0, 0.25]), options={"pose": t.nominal_pose(5.0)})
    assert info["reason"] == "moment_limit" and info["m_max"] > t.max_moment


def test_truncation_at_k_max():
    t = load_task("dual_peg", **QUIET, **{"episode.k_max": 7})
    env = PegInHoleEnv(t, DirectActionMap())
    info = run(env, options={"pose": t.nominal_pose(5.0)})
    assert info["reason"] == "max_steps" and info["steps"] == 7 and not info["failed"]


def test_robustness_start_pose():
    t = load_task("dual_peg", **QUIET)
    env = PegInHoleEnv(t, PForceController())
    obs, _ = env.reset(options={"start": "robustness"})
    d = t.robust_depth
    np.testing.assert_allclose(obs[:6], [0, 0.1, t.nominal_pose(d)[2], 0, 0, 1.0])
    # the tips (d mm in) are 1.7 mm off their axes: the smaller penetration is axial, so both
    # pegs stand on the top face: Fz = 2 * E * d, no moment about Z
    assert obs[8] == pytest.approx(2 * t.stiffness * d, rel=1e-6)
    assert abs(obs[11]) < 1e-9
    # the P controller pushes on towards F_ref = 100 N; on the stiff top face its loop gain
    # Kp_z * E * 2 pegs = 8 overshoots far past the 150 N safety limit in one step
    info = run(env, options={"start": "robustness"})
    assert info["reason"] == "force_limit" and info["steps"] == 1


def test_random_start_is_in_contact_and_in_range():
    t = load_task("dual_peg", **QUIET)
    sim = BatchedPegInHole(t, PForceController(), 500, seed=3)
    obs, info = sim.reset()
    f = np.abs(obs[:, 6:9]).max(axis=1)
    assert np.all(f >= t.start_min_force) and np.all(f < t.max_force)
    assert np.all(np.abs(obs[:, :2]) <= t.start_xy)
    assert np.all((info["depth"] >= 0.5 - 0.2) & (info["depth"] <= 2.0 + 0.2))


def test_seeds_repeat_and_differ():
    def traj(seed):
        env = PegInHoleEnv(load_task("dual_peg"), PForceController())
        obs = [env.reset(seed=seed)[0]]
        for _ in range(10):
            obs.append(env.step(np.full(6, 0.1))[0])
        return np.array(obs)

    np.testing.assert_array_equal(traj(4), traj(4))
    assert np.abs(traj(4) - traj(5)).max() > 1e-6


def test_scalar_env_equals_batched_n1_with_noise():
    t = load_task("dual_peg")
    env = PegInHoleEnv(t, PForceController())
    sim = BatchedPegInHole(t, PForceController(), 1)
    a_rng = np.random.default_rng(1)
    o1, _ = env.reset(seed=9)
    o2, _ = sim.reset(seed=9)
    np.testing.assert_array_equal(o1, o2[0])
    for _ in range(30):
        a = a_rng.uniform(-0.2, 0.2, 6)
        o1, _, _, _, i1 = env.step(a)
        o2, _, _, _, i2 = sim.step(a[None])
        np.testing.assert_allclose(o1, o2[0], rtol=1e-12, atol=1e-12)
        assert i1["reason"] == REASONS[i2["reason_code"][0]]
        assert i1["reason_code"] == i2["reason_code"][0]


def test_batched_equals_one_by_one():
    t = load_task("dual_peg", **QUIET)
    sim = BatchedPegInHole(t, PForceController(), 6, seed=2)
    obs, _ = sim.reset()
    starts = obs[:, :6].copy()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (15, 6, 6))
    batched = [sim.step(a)[0] for a in actions]
    for i in range(6):
        env = PegInHoleEnv(t, PForceController())
        env.reset(options={"pose": starts[i]})
        for k in range(15):
            o = env.step(actions[k, i])[0]
            np.testing.assert_allclose(o, batched[k][i], rtol=1e-12, atol=1e-12)


def test_vector_env_autoreset_next_step():
    t = load_task("dual_peg", **QUIET, **{"episode.k_max": 3})
    v = PegInHoleVectorEnv(t, PForceController(), num_envs=4)
    v.reset(seed=0)
    for _ in range(3):
        _, _, term, trunc, _ = v.step(np.zeros((4, 6)))
    assert np.all(trunc)
    obs, rew, term, trunc, info = v.step(np.zeros((4, 6)))
    assert not trunc.any() and not term.any() and np.all(rew == 0)
    assert np.all(v.sim.steps == 0)  # restarted
    obs, *_ = v.step(np.zeros((4, 6)))
    assert np.all(v.sim.steps == 1)


def test_reward_fn_receives_step_data():
    seen = {}

    def reward(d: StepData):
        seen["d"] = d
        return d.depth / d.goal_depth

    t = load_task("dual_peg", **QUIET)
    env = PegInHoleEnv(t, PForceController(), reward_fn=reward)
    env.reset(options={"pose": t.nominal_pose(1.0)})
    _, r, _, _, info = env.step(np.zeros(6))
    d = seen["d"]
    assert d.dz[0] == pytest.approx(2.0) and info["dz"] == pytest.approx(2.0)  # Kp_z * 100 N
    assert r == pytest.approx(3.0 / 40.0) and d.k_max == 50
    assert info["prev_f_max"] == 0.0


@pytest.mark.parametrize("name", VARIANTS)
def test_variant_loads_and_p_controller_succeeds_from_coaxial(name):
    t = load_task(name)
    assert t.name == name
    env = PegInHoleEnv(t, PForceController())
    info = run(env, seed=0, options={"pose": t.nominal_pose(1.0)})
    assert info["reason"] == "success"
    assert len(info["peg_depth"]) == {"single_peg": 1, "triple_peg": 3, "quad_peg": 4}.get(name, 2)


def test_authors_variant_stalls_on_the_robustness_start_as_in_the_paper():
    """The code's Fz clip at 100 N = F_ref makes a_e_z = 0 on the top face: the P controller
    cannot reduce Fz and runs out of steps (the paper's Section VI-B failure)."""
    from mddpg.registration import make_env

    env = make_env(task="dual_peg_authors", controller="authors_code")
    info = run(env, options={"start": "robustness"})
    assert info["reason"] == "max_steps" and info["steps"] == env.task.k_max
    assert info["depth"] < 2.0


def test_vector_env_info_after_autoreset_describes_the_fresh_start():
    t = load_task("dual_peg", **QUIET, **{"episode.goal_depth": 5.0})
    v = PegInHoleVectorEnv(t, PForceController(), num_envs=3)
    v.reset(seed=1)
    ended = None
    for _ in range(10):
        _, _, term, trunc, info = v.step(np.zeros((3, 6)))
        if (term | trunc).any():
            ended = term | trunc
            break
    assert ended is not None and info["success"][ended].all()
    obs, rew, term, trunc, info = v.step(np.zeros((3, 6)))
    fresh = obs[ended]
    assert not info["success"][ended].any() and not info["failed"][ended].any()
    assert (info["reason"][ended] == "").all() and (info["steps"][ended] == 0).all()
    assert (info["reason_code"][ended] == 0).all()
    np.testing.assert_allclose(info["depth"][ended], v.sim.peg_depth[ended].min(axis=1))
    assert (info["depth"][ended] < 5.0).all()  # a start pose, not the finished insertion
    np.testing.assert_allclose(info["f_max"][ended], np.abs(fresh[:, 6:9]).max(axis=1))
    assert (info["executed_action"][ended] == 0).all() and (info["dz"][ended] == 0).all()


def test_batched_reset_depth_is_the_smallest_peg_depth():
    t = load_task("dual_peg", **QUIET)
    sim = BatchedPegInHole(t, PForceController(), 50, seed=0)
    _, info = sim.reset()
    _, depths = forces_batch(Geometry.from_task(t), sim.pose)
    np.testing.assert_allclose(info["depth"], depths.min(axis=1))
