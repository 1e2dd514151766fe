"""gymnasium registration, env checker, vector entry point."""

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

import mddpg  # noqa: F401  (registers the environment)
from mddpg.envs import REASONS, EnvArgumentError, TaskConfigError
from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv
from mddpg.registration import DEFAULT_REWARD_TABLE, ENV_ID, make_env, make_vec_env
from mddpg.resources import find_file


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


# ---------------------------------------------------------------------- keyword arguments
@pytest.mark.parametrize("vector", [False, True])
def test_unknown_keyword_raises_in_make_and_make_vec(vector):
    with pytest.raises(EnvArgumentError) as info:
        if vector:
            gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", taks="x")
        else:
            gym.make(ENV_ID, taks="single_peg")
    message = str(info.value)
    call, first = ("gymnasium.make_vec", "num_envs") if vector else ("gymnasium.make", "task")
    assert message.startswith(
        f"{call}('{ENV_ID}'): taks: unknown keyword argument; allowed: {first}"
    )
    assert message.endswith("(did you mean 'task'?)") and "\n" not in message


def test_render_mode_max_episode_steps_and_num_envs_are_checked():
    with pytest.raises(EnvArgumentError, match=r"render_mode: found the text 'rgb_array'"):
        make_env(render_mode="rgb_array")
    make_env(render_mode=None)
    with pytest.raises(EnvArgumentError, match=r"render_mode: found the text 'human'"):
        make_vec_env(2, render_mode="human")
    with pytest.raises(EnvArgumentError, match=r"max_episode_steps: found the number 5.*k_max"):
        gym.make_vec(
            ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=5
        )
    for bad in (0, 2.0, True):
        with pytest.raises(EnvArgumentError, match=r"num_envs: found .*a whole number >= 1"):
            make_vec_env(bad)
    with pytest.raises(EnvArgumentError, match=r"controller: found the number 3"):
        make_env(controller=3)
    with pytest.raises(EnvArgumentError, match=r"task_overrides: found a list of 1"):
        make_env(task_overrides=["episode.k_max=3"])


def test_task_errors_pass_through_make_as_one_line():
    with pytest.raises(TaskConfigError) as info:
        gym.make(ENV_ID, task="dual_peg", task_overrides={"start.xy": float("nan")})
    assert str(info.value).endswith("start.xy: found the number nan; allowed: a finite number")
    with pytest.raises(TaskConfigError, match=r"start\.mode: found the text 'randm'.*'random'"):
        gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", start="randm")


def test_task_name_resolves_in_the_user_folder_first(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MDDPG_CONFIG_PATH", raising=False)
    (tmp_path / "conf" / "task").mkdir(parents=True)
    raw = yaml.safe_load(find_file("task", "single_peg").read_text())
    raw["episode"]["k_max"] = 11
    (tmp_path / "conf" / "task" / "my_task.yaml").write_text(yaml.safe_dump(raw))
    env = gym.make(ENV_ID, task="my_task", reward_fn="zero")
    assert env.unwrapped.task.k_max == 11 and env.unwrapped.task.n_pegs == 1
    vec = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", task="my_task")
    assert vec.task.k_max == 11
    with pytest.raises(TaskConfigError, match=r"task 'my_tsak'.*did you mean 'my_task'"):
        gym.make(ENV_ID, task="my_tsak")


# ---------------------------------------------------------------------- reward
def first_rewards(env, seed=3, steps=4):
    env.reset(seed=seed)
    return [
        float(np.asarray(env.step(np.full(env.action_space.shape, 0.05))[1]).reshape(-1)[0])
        for _ in range(steps)
    ]


def test_default_reward_is_the_papers_fuzzy_reward():
    from mddpg.rewards import FuzzyReward

    table = find_file("rules", DEFAULT_REWARD_TABLE)
    default = first_rewards(gym.make(ENV_ID, task="dual_peg").unwrapped)
    explicit = first_rewards(make_env(task="dual_peg", reward_fn=FuzzyReward(table)))
    assert default == explicit
    assert all(-1.0 <= r < 0.0 for r in default)  # r2 in [-1, 0): not the zero of before
    vec = gym.make_vec(ENV_ID, num_envs=1, vectorization_mode="vector_entry_point")
    vec.reset(seed=3)
    vec_rewards = [float(vec.step(np.full((1, 6), 0.05))[1][0]) for _ in range(4)]
    np.testing.assert_allclose(vec_rewards, default, rtol=1e-12)


def test_other_rewards_by_name_and_zero_on_request():
    from mddpg.rewards import TimeReward

    assert first_rewards(make_env(reward_fn="zero")) == [0.0] * 4
    vec = make_vec_env(3, reward_fn="zero")
    vec.reset(seed=0)
    assert (vec.step(np.zeros((3, 6)))[1] == 0.0).all()
    assert first_rewards(make_env(reward_fn="time")) == first_rewards(
        make_env(reward_fn=TimeReward())
    )
    with pytest.raises(EnvArgumentError, match=r"reward_fn: found the text 'fuzy'.*'fuzzy'"):
        make_env(reward_fn="fuzy")
    with pytest.raises(EnvArgumentError, match=r"reward_fn: found the number 0"):
        make_env(reward_fn=0)


# ---------------------------------------------------------------------- info and options
def test_reason_is_text_in_both_front_ends():
    over = {"episode.k_max": 2}
    env = make_env(task_overrides=over, reward_fn="zero", controller=None)
    vec = make_vec_env(3, task_overrides=over, reward_fn="zero", controller=None)
    env.reset(seed=0)
    vec.reset(seed=0)
    i1 = env.step(np.zeros(6))[-1]
    i2 = vec.step(np.zeros((3, 6)))[-1]
    assert i1["reason"] == "" and i1["reason_code"] == 0
    assert i2["reason"].dtype.kind == "U" and list(i2["reason"]) == ["", "", ""]
    i1 = env.step(np.zeros(6))[-1]
    i2 = vec.step(np.zeros((3, 6)))[-1]
    assert i1["reason"] == "max_steps" and i1["reason_code"] == REASONS.index("max_steps")
    assert list(i2["reason"]) == ["max_steps"] * 3 and (i2["reason_code"] == 4).all()
    assert type(i1["reason"]) is str and isinstance(i2["reason"][0], str)
    i2 = vec.step(np.zeros((3, 6)))[-1]  # autoreset step: a fresh start, no reason
    assert list(i2["reason"]) == ["", "", ""]


@pytest.mark.parametrize("vector", [False, True])
def test_reset_options_are_checked(vector):
    env = make_vec_env(2, reward_fn="zero") if vector else make_env(reward_fn="zero")
    with pytest.raises(EnvArgumentError, match=r"reset options: strat: unknown option.*'start'"):
        env.reset(options={"strat": "robustness"})
    with pytest.raises(EnvArgumentError, match=r"start: found the text 'robust'.*'robustness'"):
        env.reset(options={"start": "robust"})
    with pytest.raises(EnvArgumentError, match=r"pose: found \[0, 0, 159\]"):
        env.reset(options={"pose": [0, 0, 159]})
