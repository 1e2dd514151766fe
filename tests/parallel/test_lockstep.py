"""Lockstep seeds against single runs: each seed's episodes, metrics and weights, bit for bit.

Where the arithmetic is the same (it is, on the rigid tasks, on the compliant one with the
compiled mount solve in one batched simulator, and with the numpy solve through
:class:`~mddpg.runs.lockstep.LoopGroup`), a seed trained in lockstep must equal its single run
exactly: start poses and noise from its own generators, the rewards evaluated per environment
on the one-point path, the stacked update per seed as the single agent's (tests in
``test_stacked.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.runs.compose import build
from mddpg.runs.files import checkpoint_state
from mddpg.runs.lockstep import Lockstep, LoopGroup, SimGroup, lockstep_train_loop
from mddpg.runs.loop import episode_seed
from mddpg.runs.parallel import seed_config

from .conftest import (
    ListSink,
    assert_nested_equal,
    assert_replays_equal,
    assert_rows_equal,
    composed,
    lockstep_runs,
    schedule,
    single_runs,
)


def test_start_poses_and_first_episodes_equal_the_single_env() -> None:
    """(a) Before any update: start poses, actions, rewards and steps of every seed are its
    single run's, exactly (not only to rounding)."""
    cfg = composed(["train.updates_every=100"])
    seeds = [3, 4, 5]
    parts = [build(seed_config(cfg, s)) for s in seeds]
    group = SimGroup([p.env for p in parts])
    obs, depth = group.reset([episode_seed(s, 0) for s in seeds], np.ones(3, dtype=bool))
    for k, s in enumerate(seeds):
        ref_obs, ref_info = build(seed_config(cfg, s)).env.reset(seed=episode_seed(s, 0))
        np.testing.assert_array_equal(obs[k], ref_obs)  # start pose and measured F, M
        assert depth[k] == ref_info["depth"]
    single, single_rows = single_runs(cfg, seeds, 3)
    _, lock, lock_rows = lockstep_runs(cfg, seeds, 3)
    for k in range(3):
        assert_replays_equal(single[k].replay, lock[k].replay)  # states, actions, rewards
        assert_rows_equal(single_rows[k], lock_rows[k], f"seed {seeds[k]}")
        assert_nested_equal(single[k].explorer.state_dict(), lock[k].explorer.state_dict())
    assert [r["steps"] for r in lock_rows[0]] == [r["steps"] for r in single_rows[0]]


@pytest.mark.parametrize(
    "overrides",
    [
        [],  # feedback: OU + feedback and parameter noise + its sigma rule
        ["exploration=ou", "reward=time"],
        ["exploration=param", "reward=time_force"],
        ["exploration=feedback_ou", "agent.critic_l2=0.01"],
        ["exploration=none", "task=triple_peg"],
    ],
    ids=lambda o: " ".join(o) or "default",
)
def test_training_equals_single_runs_bit_for_bit(overrides: list[str]) -> None:
    """Whole training loops with update rounds: rows, replays, explorers and checkpoints."""
    cfg = composed(overrides)
    seeds = [0, 1]
    single, single_rows = single_runs(cfg, seeds, 7)
    _, lock, lock_rows = lockstep_runs(cfg, seeds, 7)
    assert sum(r["updates"] for r in lock_rows[0]) == 8  # two rounds happened
    for k, s in enumerate(seeds):
        assert_rows_equal(single_rows[k], lock_rows[k], f"seed {s}")
        a = checkpoint_state(single[k], 7, cfg, 0.0)
        b = checkpoint_state(lock[k], 7, cfg, 0.0)
        assert_nested_equal(a, b, f"seed {s}")


def test_seeds_that_start_updating_at_different_rounds() -> None:
    """The replay of one seed reaches ``train.warmup`` before the other's: the stacked update
    leaves a seed that is not ready untouched (and its Adam step count behind)."""
    cfg = composed(["train.updates_every=1", "train.updates=2", "train.warmup=61"])
    seeds = [0, 2]  # replays after 3 episodes: 60 and 61 transitions
    single, single_rows = single_runs(cfg, seeds, 5)
    _, lock, lock_rows = lockstep_runs(cfg, seeds, 5)
    first = [next(r["episode"] for r in rows if r["updates"]) for rows in single_rows]
    assert first[0] != first[1]  # the case this test is about
    for k in range(2):
        assert_rows_equal(single_rows[k], lock_rows[k])
        assert_nested_equal(single[k].agent.state_dict(), lock[k].agent.state_dict())


def test_seeds_resumed_at_different_episodes_catch_up() -> None:
    """Seed 1 starts 2 episodes ahead (its folder resumed alone): episodes 0-1 run seed 0
    only, then both; each equals its single run."""
    cfg = composed([])
    seeds = [0, 1]
    single, single_rows = single_runs(cfg, seeds, 6)
    parts = [build(seed_config(cfg, s)) for s in seeds]
    from mddpg.runs.loop import train_loop

    ahead = ListSink()
    train_loop(parts[1], schedule(cfg, 2, 1), ahead)
    ls = Lockstep(parts, seeds)
    sinks = [ListSink(), ahead]
    calls = []
    lockstep_train_loop(
        ls,
        schedule(cfg, 6),
        sinks,
        [0, 2],
        [0.0, 0.0],
        on_checkpoint=lambda done, wall, members: calls.append((done, members.tolist())),
    )
    ls.export()
    for k in range(2):
        assert_rows_equal(single_rows[k], sinks[k].rows)
        assert_nested_equal(single[k].agent.state_dict(), parts[k].agent.state_dict())
    assert calls == []  # checkpoint_every is larger than the run here


@pytest.mark.parametrize(
    ("solver", "group"), [("compiled", SimGroup), ("numpy", LoopGroup)], ids=["compiled", "numpy"]
)
def test_compliant_task_equals_single_runs(solver, group, monkeypatch) -> None:
    """The compiled mount solve batches exactly (one batched simulator, the mount's deflection
    and stiffness copied at each reset); the numpy reference steps the single envs."""
    monkeypatch.setenv("MDDPG_MOUNT_SOLVER", solver)
    cfg = composed(["exp=robot_task", "train.updates_every=2", "train.updates=1"])
    seeds = [0, 1, 2]
    single, single_rows = single_runs(cfg, seeds, 4)
    ls, lock, lock_rows = lockstep_runs(cfg, seeds, 4)
    assert type(ls.group) is group
    for k in range(3):
        assert_rows_equal(single_rows[k], lock_rows[k])
        assert_replays_equal(single[k].replay, lock[k].replay)


def test_checkpoints_are_called_for_the_seeds_that_trained() -> None:
    cfg = composed(["exploration=ou"])
    parts = [build(seed_config(cfg, s)) for s in (0, 1)]
    ls = Lockstep(parts, [0, 1])
    calls = []
    sch = schedule(cfg, 4)
    sch = type(sch)(4, sch.updates_every, sch.updates, sch.warmup, 2, 0)
    walls = lockstep_train_loop(
        ls,
        sch,
        [ListSink(), ListSink()],
        [0, 0],
        [10.0, 20.0],
        on_checkpoint=lambda done, wall, members: calls.append((done, members.tolist())),
    )
    assert calls == [(2, [True, True])]  # every 2 episodes, not at the end
    assert walls[1] - walls[0] == pytest.approx(10.0)  # each seed keeps its own clock


def test_lockstep_refuses_mismatched_arguments() -> None:
    cfg = composed([])
    parts = [build(seed_config(cfg, 0))]
    with pytest.raises(ValueError, match="1 parts for 2 seeds"):
        Lockstep(parts, [0, 1])
