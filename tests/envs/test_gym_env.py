"""gymnasium registration, env checker, vector entry point."""

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import mddpg  # noqa: F401  (registers the environment)
from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv
from mddpg.registration import make_env


def test_env_checker_passes():
    check_env(make_env(), skip_render_check=True)
    check_env(make_env(controller=None), skip_render_check=True)


def test_make_and_spaces():
    env = gym.make("mddpg/PegInHole-v0", task="single_peg", controller="paper_robot")
    assert isinstance(env.unwrapped, PegInHoleEnv)
    np.testing.assert_allclose(env.action_space.high, 0.2)
    obs, info = env.reset(seed=0)
    assert obs.shape == (12,) and {"depth", "f_max", "m_max"} <= set(info)
    u = env.unwrapped
    n = u.normalize(np.array(u.task.obs_high))
    np.testing.assert_allclose(n, 1.0)


def test_make_vec_entry_point():
    v = gym.make_vec(
        "mddpg/PegInHole-v0", num_envs=8, vectorization_mode="vector_entry_point", task="dual_peg"
    )
    assert isinstance(v, PegInHoleVectorEnv)
    obs, info = v.reset(seed=1)
    assert obs.shape == (8, 12)
    obs, rew, term, trunc, info = v.step(np.zeros((8, 6)))
    assert rew.shape == (8,) and info["depth"].shape == (8,)
    np.testing.assert_allclose(info["dz"], 2.0, atol=0.05)  # free-ish descent at Kp_z * 100 N
