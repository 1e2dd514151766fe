"""The training loop's wiring: what reaches replay, the explorer and the updates.

Each test names the planted bug it catches (a sign flip, a truncation stored as terminal, the
feedback of Eq. 12 from the wrong step, ...): the unit maths is pinned elsewhere, these pin how
the loop connects the parts.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from mddpg.runs.compose import build
from mddpg.runs.loop import Schedule, episode_seed, run_episode, train_loop, update_round

from .conftest import TINY, composed


class SpyEnv:
    """Wraps the real env and records every reset and step as the loop saw it."""

    def __init__(self, env: Any) -> None:
        self.env, self.task = env, env.task
        self.resets: list[dict] = []
        self.steps: list[dict] = []

    def reset(self, seed: int | None = None, options: Any = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.resets.append({"obs": obs.copy(), "info": dict(info)})
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self.steps.append(
            {
                "action": np.array(action),
                "obs": obs.copy(),
                "r": float(r),
                "term": term,
                "trunc": trunc,
                "info": dict(info),
            }  # fmt: skip
        )
        return obs, r, term, trunc, info


class SpyExplorer:
    """Wraps the real explorer and records the calls of the loop."""

    def __init__(self, explorer: Any) -> None:
        self.inner = explorer
        self.noise_rule = explorer.noise_rule
        self.calls: list[tuple[str, Any]] = []

    def reset_episode(self) -> None:
        self.calls.append(("reset", None))
        self.inner.reset_episode()

    def act(self, s):
        a = self.inner.act(s)
        self.calls.append(("act", (np.array(s), np.array(a))))
        return a

    def after_step(self, fb) -> None:
        self.calls.append(("after_step", fb))
        self.inner.after_step(fb)

    def end_episode(self, rewards, r1=0.0, obs_batch=None) -> None:
        self.calls.append(("end", (list(rewards), r1, obs_batch)))
        self.inner.end_episode(rewards, r1, obs_batch)

    def stats(self):
        return self.inner.stats()


def spied(overrides: list[str]):
    parts = build(composed(overrides))
    parts.env = SpyEnv(parts.env)
    parts.explorer = SpyExplorer(parts.explorer)
    return parts


def test_replay_holds_what_the_env_returned_normalised() -> None:
    """Catches: the reward stored with its sign flipped (or scaled), raw instead of normalised
    states, next state shifted by one, the action stored before clipping or noise."""
    parts = spied(TINY)
    run_episode(parts, seed=3)
    steps, reset = parts.env.steps, parts.env.resets[0]
    n = len(steps)
    assert len(parts.replay) == n
    norm = parts.normalize
    states = [norm(reset["obs"])] + [norm(s["obs"]) for s in steps]
    acts = [c[1][1] for c in parts.explorer.calls if c[0] == "act"]
    for i, s in enumerate(steps):
        assert parts.replay.reward[i] == pytest.approx(s["r"], rel=1e-6, abs=1e-6)
        np.testing.assert_allclose(parts.replay.obs[i], states[i], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(parts.replay.next_obs[i], states[i + 1], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(parts.replay.action[i], acts[i], rtol=1e-6, atol=1e-7)
    assert any(r < 0 for r in parts.replay.reward[:n])  # per-step rewards are negative here


def test_truncation_at_k_max_is_not_stored_as_terminal() -> None:
    """Catches: ``terminated or truncated`` stored as the done flag (a time limit would then
    cut the bootstrap of Eq. 4). K_max = 3 steps: the episode is truncated, not terminated."""
    parts = spied([*TINY, "task.episode.k_max=3"])
    run_episode(parts, seed=1)
    steps = parts.env.steps
    assert len(steps) == 3 and steps[-1]["trunc"] and not steps[-1]["term"]
    assert parts.replay.terminated[:3].tolist() == [0.0, 0.0, 0.0]


def test_success_is_stored_as_terminal() -> None:
    parts = spied(TINY)
    run_episode(parts, seed=2)
    last = parts.env.steps[-1]
    assert last["info"]["success"] and last["term"]
    n = len(parts.env.steps)
    assert parts.replay.terminated[n - 1] == 1.0 and parts.replay.terminated[: n - 1].sum() == 0


def test_feedback_of_eq12_uses_the_previous_step() -> None:
    """Catches: r_e of Eq. 12 evaluated at the current step's depth and forces instead of the
    previous step's; r_t including r1 or the failure penalty; the feedback disconnected."""
    parts = spied(TINY)  # exploration=feedback: action-space feedback on
    run_episode(parts, seed=5)
    env, reward = parts.env, parts.reward
    fbs = [c[1] for c in parts.explorer.calls if c[0] == "after_step"]
    assert len(fbs) == len(env.steps) > 2
    task = env.task
    before = [env.resets[0]["info"]] + [s["info"] for s in env.steps]
    for t, (fb, step) in enumerate(zip(fbs, env.steps, strict=True)):
        prev = before[t]  # the state the step started from
        a_e = step["info"]["expert_action"]
        dz_e = -float(a_e[2])
        f_prev, m_prev = prev["f_max"], prev["m_max"]
        expected_re = float(reward.at(prev["depth"] + dz_e, dz_e, f_prev, m_prev, task.goal_depth))
        assert fb.expert_reward == pytest.approx(expected_re, rel=1e-9, abs=1e-12), t
        np.testing.assert_array_equal(fb.expert_action, a_e)
        np.testing.assert_array_equal(fb.executed_action, step["info"]["executed_action"])
        r_t_expected = float(
            reward.at(
                step["info"]["depth"],
                step["info"]["dz"],
                step["info"]["f_max"],
                step["info"]["m_max"],
                task.goal_depth,
            )
        )
        assert fb.reward == pytest.approx(r_t_expected, rel=1e-9, abs=1e-9), t


def test_feedback_moves_the_ou_scale_during_an_episode() -> None:
    """Catches: the action-space feedback disconnected (sigma would stay at sigma_init)."""
    parts = build(composed([*TINY, "exploration=feedback_ou"]))
    sigma0 = parts.explorer.noise.sigma
    run_episode(parts, seed=5)
    assert parts.explorer.noise.sigma != pytest.approx(sigma0)


def test_no_feedback_kind_gets_no_step_feedback() -> None:
    parts = spied([*TINY, "exploration=ou"])
    run_episode(parts, seed=5)
    assert not [c for c in parts.explorer.calls if c[0] == "after_step"]


def test_every_episode_resets_the_explorer_first_and_ends_it_with_r1() -> None:
    """Catches: the OU/perturbation reset skipped at episode starts; r1 dropped from the end of
    episode call (Eq. 16 adds it); the replay batch for d_p (Eq. 18) missing or raw."""
    parts = spied([*TINY, "exploration=feedback_param"])
    for ep in range(3):
        run_episode(parts, seed=ep)
    calls = parts.explorer.calls
    starts = [i for i, c in enumerate(calls) if c[0] == "reset"]
    ends = [c[1] for c in calls if c[0] == "end"]
    assert len(starts) == 3 and len(ends) == 3
    for i in starts:
        assert i == 0 or calls[i - 1][0] == "end"  # a reset right after every end
    k_max = parts.env.task.k_max
    episodes = _split_steps(parts.env.steps)
    for (rewards, r1, batch), steps in zip(ends, episodes, strict=True):
        assert rewards == pytest.approx([s["r"] for s in steps])
        info = steps[-1]["info"]
        assert r1 == pytest.approx(1.0 - info["steps"] / k_max if info["success"] else 0.0)
        assert r1 > 0
        if batch is not None:
            assert batch.shape == (parts.agent.cfg.batch_size, 12)
            assert np.abs(batch).max() <= 1.0  # normalised states from replay
    assert ends[-1][2] is not None  # by the third episode replay holds a batch (32)


def _split_steps(steps: list[dict]) -> list[list[dict]]:
    out, cur = [], []
    for s in steps:
        cur.append(s)
        if s["term"] or s["trunc"]:
            out.append(cur)
            cur = []
    return out


def test_parameter_noise_scale_adapts_during_training() -> None:
    """Catches: the parameter-noise scale never adapted (param_sigma constant in metrics)."""
    rows: list[dict] = []

    class Sink:
        def write(self, row):
            rows.append(dict(row))

    parts = build(composed([*TINY, "exploration=feedback_param", "train.episodes=8"]))
    sched = Schedule(episodes=8, updates_every=2, updates=3, warmup=32, checkpoint_every=100,
                     seed=0)  # fmt: skip
    train_loop(parts, sched, Sink())
    sigmas = [r["param_sigma"] for r in rows]
    assert all(math.isfinite(s) for s in sigmas)
    assert len(set(np.round(sigmas, 12))) > 2
    assert all(math.isfinite(r["d_p"]) for r in rows[2:])


def test_update_round_uses_the_schedule_and_waits_for_warmup() -> None:
    parts = build(composed(TINY))
    assert update_round(parts, updates=3, warmup=10_000) == (0, {})
    run_episode(parts, seed=0)
    run_episode(parts, seed=1)
    n, losses = update_round(parts, updates=3, warmup=32)
    assert n == 3 and {"critic_loss", "actor_loss"} <= set(losses)


def test_train_loop_rows_checkpoints_and_seeds() -> None:
    rows: list[dict] = []
    checkpoints: list[tuple[int, float]] = []

    class Sink:
        def write(self, row):
            rows.append(dict(row))

    parts = build(composed(TINY))
    spy = SpyEnv(parts.env)
    parts.env = spy
    sched = Schedule(episodes=6, updates_every=2, updates=3, warmup=32, checkpoint_every=2, seed=4)
    wall = train_loop(parts, sched, Sink(), on_checkpoint=lambda e, w: checkpoints.append((e, w)))
    assert [r["episode"] for r in rows] == list(range(6))
    assert [e for e, _ in checkpoints] == [2, 4]  # the final one is the caller's
    assert wall >= checkpoints[-1][1] >= checkpoints[0][1] >= 0
    assert [r["updates"] for r in rows] == [0, 3, 0, 3, 0, 3]
    # each episode starts from its own seed, independent of how the run is split
    fresh = build(composed(TINY)).env
    for ep, reset in enumerate(spy.resets):
        obs, _ = fresh.reset(seed=episode_seed(4, ep))
        np.testing.assert_array_equal(obs, reset["obs"])
    # a resumed loop continues the clock
    rows.clear()
    more = Schedule(episodes=7, updates_every=2, updates=3, warmup=32, checkpoint_every=2, seed=4)
    train_loop(parts, more, Sink(), start=6, wall_offset=100.0)
    assert rows[0]["episode"] == 6 and rows[0]["wall_time"] >= 100.0
