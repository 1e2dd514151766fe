"""RobotEnv over the virtual robot (127.0.0.1, latency 0): search phase, the simulator's info,
safety stops with retreat, link faults, training and evaluation through the apps' code."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from mddpg.config import compose_plain
from mddpg.envs import load_task
from mddpg.envs.gym_env import PegInHoleEnv
from mddpg.robot.config import env_factory
from mddpg.runs.compose import build, make_action_map
from mddpg.schema import ConfigError

from .conftest import FAST

TASK = "dual_peg_robot"


def robot_cfg(port: int, *more: str) -> dict:
    fast = [f"robot.{k}={v}" for k, v in FAST.items()]
    overrides = ["env=robot", "exp=robot_task", f"robot.port={port}", "train.progress=false",
                 "train.tensorboard=false", *fast, *more]  # fmt: skip
    return compose_plain("train", overrides)


def make_env(port: int, *more: str):
    cfg = robot_cfg(port, *more)
    parts = build(cfg, env=env_factory(cfg, "test"))
    return parts.env, parts


def run_p_controller(env, seed: int):
    obs, info = env.reset(seed=seed)
    infos = [info]
    while True:
        obs, r, term, trunc, info = env.step(np.zeros(6))
        infos.append(info)
        if term or trunc:
            return infos


def test_the_search_phase_starts_in_contact(make_robot):
    robot = make_robot(TASK)
    env, _ = make_env(robot.port)
    task = env.task
    lo, hi = task.start_search.force_range
    obs, info = env.reset(seed=3)
    assert lo <= np.abs(obs[6:9]).max() <= hi
    assert info["search_steps"] >= 1
    # the search descended from HOME by steps of 0.06 mm (plus the constant noise)
    requests = robot.stats.requests
    assert requests["HOME"] >= 1 and requests["MOVE"] >= info["search_steps"]
    env.close()


def test_info_has_every_key_of_the_simulated_env(make_robot):
    robot = make_robot(TASK)
    env, parts = make_env(robot.port)
    sim = PegInHoleEnv(load_task(TASK), make_action_map(parts.env.action_map.table))
    sim.reset(seed=0)
    _, _, _, _, sim_info = sim.step(np.zeros(6))
    infos = run_p_controller(env, seed=0)
    assert set(sim_info) - {"solve_converged", "solve_residual", "solve_iters"} <= set(infos[-1])
    assert infos[-1]["success"] and infos[-1]["reason"] == "success"  # the P controller inserts
    assert 20 <= infos[-1]["steps"] <= 65
    assert all(np.isfinite(i["link_latency"]) for i in infos[1:])
    env.close()


def test_a_force_spike_stops_retreats_and_keeps_the_episode(make_robot):
    robot = make_robot(TASK, faults={"spike_force": {"at": [30], "verbs": ["MOVE"]}})
    env, _ = make_env(robot.port)
    infos = run_p_controller(env, seed=1)
    last = infos[-1]
    assert last["failed"] and last["reason"] == "force_limit"
    assert len(infos) >= 2  # the steps before it were returned (and stored by the loop)
    retreat = env.safety.cfg.retreat  # 3 mm back up along +Z, in steps of at most 1 mm
    assert robot.stats.requests["STOP"] >= 1
    lifted = robot.sim.pose[0][2] - env.stop_pose[2]
    assert lifted == pytest.approx(retreat, abs=0.05)  # the task's action noise
    env.close()


def test_a_safety_force_stop_below_the_tasks_limit_keeps_its_reason(make_robot):
    """robot.safety.max_force (50 N) below the task's (80 N): the stop is a force_limit with
    its code (before: reason '' and code 0, "still running")."""
    robot = make_robot(TASK, faults={"spike_force": {"at": [30], "verbs": ["MOVE"],
                                                     "newtons": 60.0}})  # fmt: skip
    env, _ = make_env(robot.port, "robot.safety.max_force=50")
    last = run_p_controller(env, seed=1)[-1]
    assert last["failed"] and (last["reason"], last["reason_code"]) == ("force_limit", 2)
    env.close()


def test_the_robustness_start_checks_every_reading(make_robot):
    """A reading over the limit while the start is perturbed: STOP, pull back, search again
    (before: 200 moves at 100 N went unchecked and the episode started at 100 N)."""
    dry = make_robot(TASK)
    env, _ = make_env(dry.port, "robot.start=robustness")
    _, info = env.reset(seed=0)
    first_search = info["search_steps"]  # the same draws on a fresh robot
    env.close()
    spike = {"at": [first_search + 1], "verbs": ["MOVE"], "newtons": 100.0}
    robot = make_robot(TASK, faults={"spike_force": spike})  # the perturbation's first move
    env, _ = make_env(robot.port, "robot.start=robustness")
    obs, info = env.reset(seed=0)
    assert robot.stats.faults["spike_force"] == 1
    assert robot.stats.requests["STOP"] == 1
    assert info["search_steps"] > first_search  # a second search
    lo, hi = env.task.start_search.force_range
    assert info["f_max"] <= hi and np.abs(obs[6:9]).max() <= hi
    env.close()


def test_a_robot_whose_move_limit_is_below_the_step_limit_is_refused(make_robot):
    """The shipped RAPID module once refused 1.5 mm (MAX_MM 1): the handshake's limits are
    checked against robot.safety.step_limit before the first motion."""
    robot = make_robot(TASK, limits={"translation": 1.0, "rotation": 0.5})
    env, _ = make_env(robot.port)
    with pytest.raises(ConfigError) as exc:
        env.reset(seed=0)
    assert str(exc.value) == (
        "robot: robot.safety.step_limit.x: found 1.5 mm, more than the robot's per-MOVE limit "
        f"of 1 mm (max_translation in its handshake, virtual at 127.0.0.1:{robot.port}): full "
        "steps and the retreat would be refused; allowed: a number <= 1, or a robot whose "
        "limit covers it (MAX_MM, MAX_DEG in MddpgServer.mod; limits of mddpg-virtual-robot)"
    )
    assert robot.stats.requests["MOVE"] == 0 and robot.stats.requests["HOME"] == 0
    env.close()


def test_a_nan_reading_ends_the_episode_unstored(make_robot):
    robot = make_robot(TASK, faults={"nan_force": {"at": [25], "verbs": ["MOVE"]}})
    env, _ = make_env(robot.port)
    infos = run_p_controller(env, seed=2)
    last = infos[-1]
    assert last["reason"] == "sensor_fault" and last["discard"] and not last["failed"]
    assert robot.stats.requests["STOP"] >= 1  # stopped and retreated
    env.close()


def test_no_nan_reaches_the_replay_in_training(make_robot, tmp_path):
    from mddpg.train import train

    robot = make_robot(TASK, faults={"nan_force": {"p": 0.05, "verbs": ["MOVE"]}})
    cfg = robot_cfg(robot.port, "train.episodes=3", "train.updates=5", "train.warmup=8",
                    "agent.batch_size=8", "eval.episodes=1")  # fmt: skip
    train(cfg, tmp_path)  # finite losses (a NaN in the replay would stop it)
    import torch

    replay = torch.load(tmp_path / "checkpoint.pt", weights_only=False)["replay"]
    assert np.isfinite(replay["obs"]).all() and np.isfinite(replay["next_obs"]).all()


def test_a_dead_link_mid_episode_ends_it_as_a_link_fault(make_robot):
    robot = make_robot(TASK)
    env, _ = make_env(robot.port)
    env.reset(seed=0)
    env.step(np.zeros(6))
    robot.stop()  # the robot goes away
    obs, r, term, trunc, info = env.step(np.zeros(6))
    assert info["reason"] == "link_fault" and info["discard"] and trunc and not term
    env.close()


def test_training_and_evaluation_over_the_link(make_robot, tmp_path):
    from mddpg.train import train

    robot = make_robot(TASK)
    cfg = robot_cfg(robot.port, "train.episodes=3", "train.updates=5", "eval.episodes=2",
                    "eval.extra_starts=[robustness]")  # fmt: skip
    summary = train(cfg, tmp_path)
    assert set(summary) == {"mddpg", "p_controller"}
    with (tmp_path / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["episode"]) for r in rows] == [0, 1, 2]
    assert (tmp_path / "eval_robustness_summary.csv").is_file()


def test_a_safety_clamp_tighter_than_the_controller_is_refused(make_robot):
    from mddpg.schema import ConfigError

    robot = make_robot(TASK)
    with pytest.raises(ConfigError, match=r"robot.safety.step_limit.z: found 1 mm, less than"):
        make_env(robot.port, "robot.safety.step_limit.z=1.0")


def test_a_direct_policys_p_controller_row_runs_on_the_same_robot(make_robot, tmp_path):
    """Catches: the P controller row of a ``controller.mode=direct`` evaluation rebuilding the
    env as ``type(env)(task, map, reward)``, which a RobotEnv (link, safety layer) cannot be;
    the row using the direct map or another link."""
    from mddpg.runs.evaluation import compare_with_p_controller, p_controller_env

    robot = make_robot(TASK)
    env, parts = make_env(robot.port, "controller.mode=direct")
    p_env = p_controller_env(env)
    assert p_env is not env and type(p_env) is type(env)
    assert p_env.link is env.link and p_env.safety is env.safety and p_env.task is env.task
    assert env.action_map.mode == "direct" and p_env.action_map.mode != "direct"
    summary = compare_with_p_controller(parts, 1, 5, "search", tmp_path)
    assert set(summary) == {"mddpg", "p_controller"}
    assert summary["p_controller"]["success_rate"] == 1.0  # the P controller inserts
    sim = PegInHoleEnv(load_task(TASK), env.action_map, env.reward_fn, mount_solver="numpy")
    p_sim = p_controller_env(sim)
    assert type(p_sim) is PegInHoleEnv and p_sim.action_map.mode != "direct"
    assert p_sim.task is sim.task and p_sim.reward_fn is sim.reward_fn
    assert p_sim.solver.kind == sim.solver.kind == "numpy"  # the mount solver kept
