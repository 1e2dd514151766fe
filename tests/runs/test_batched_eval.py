"""Batched test episodes against run_test_episode one by one: the same traces, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.runs.batched_eval import batched_test_episodes, stacked_actor
from mddpg.runs.compose import build
from mddpg.runs.evaluation import EpisodeTrace, p_controller_env, run_test_episode, zero_policy
from mddpg.runs.parallel import seed_config

from .conftest import composed


def _assert_traces_equal(a: EpisodeTrace, b: EpisodeTrace) -> None:
    assert (a.seed, a.success, a.reason, a.steps, a.ret) == (
        b.seed,
        b.success,
        b.reason,
        b.steps,
        b.ret,
    )
    for field in ("depth", "force", "moment"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def _trained_parts(overrides: list[str], seeds: list[int]):
    """Parts whose actors are not the initial ones (a few updates on random transitions), so
    the policies differ from each other and from the P controller."""
    cfg = composed(overrides)
    parts = [build(seed_config(cfg, s)) for s in seeds]
    rng = np.random.default_rng(0)
    for p in parts:
        n, b = 200, p.agent.cfg.net.action_bound
        p.replay.add(
            rng.uniform(-1, 1, (n, 12)), rng.uniform(-b, b, (n, 6)), rng.uniform(-1, 0, n),
            rng.uniform(-1, 1, (n, 12)), rng.random(n) < 0.1,
        )  # fmt: skip
        for _ in range(3):
            p.agent.update(p.replay.sample(32, rng))
    return parts


@pytest.mark.parametrize(
    ("overrides", "start", "pose"),
    [
        ([], None, None),
        ([], "robustness", None),
        (["exp=robot_task"], None, None),  # compliant mount, sensor noise
        (["exp=robot_task"], "robustness", None),
        ([], "exact", [0.3, -0.2, 158.0, 0.4, -0.3, 0.2]),
    ],
    ids=["random", "robustness", "robot", "robot_robustness", "exact_pose"],
)
def test_batched_traces_equal_one_by_one(overrides, start, pose) -> None:
    parts = _trained_parts(overrides, [0, 1, 2])
    envs = [p.env for p in parts]
    singles = [lambda o, p=p: p.agent.act(p.normalize(o)) for p in parts]
    act = stacked_actor([p.agent.policy for p in parts], parts[0].normalize, 4)
    got = batched_test_episodes(envs, act, singles, 4, 100, start, pose)
    for k, p in enumerate(parts):
        for i in range(4):
            want = run_test_episode(p.env, singles[k], 100 + i, start, pose)
            _assert_traces_equal(got[k][i], want)
    assert got[0][0].steps != got[1][0].steps or got[0][0].ret != got[1][0].ret


def test_the_p_controller_batched_equals_one_by_one() -> None:
    parts = _trained_parts([], [0])
    p_env = p_controller_env(parts[0].env)
    got = batched_test_episodes(
        [p_env], lambda o: np.zeros((len(o), 6), np.float32), [zero_policy], 5, 7
    )
    for i in range(5):
        _assert_traces_equal(got[0][i], run_test_episode(p_env, zero_policy, 7 + i))


def test_the_numpy_mount_solve_runs_one_by_one(monkeypatch) -> None:
    monkeypatch.setenv("MDDPG_MOUNT_SOLVER", "numpy")
    parts = _trained_parts(["exp=robot_task"], [0])
    single = [lambda o, p=parts[0]: p.agent.act(p.normalize(o))]

    def never(obs):
        raise AssertionError("the batched path was taken")

    got = batched_test_episodes([parts[0].env], never, single, 2, 3)
    for i in range(2):
        _assert_traces_equal(got[0][i], run_test_episode(parts[0].env, single[0], 3 + i))
