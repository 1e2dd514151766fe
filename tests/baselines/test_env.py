"""The wrappers that give SB3 mddpg-train's episodes: seeds, observations, metrics, actions."""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.baselines.config import without_sb3
from mddpg.baselines.env import training_env
from mddpg.runs.compose import build
from mddpg.runs.loop import episode_seed, run_episode

from .conftest import TINY, composed


def test_reset_k_starts_mddpg_trains_episode_k() -> None:
    """A wrapper that passed SB3's seed through, or counted from 1, starts other poses."""
    cfg = without_sb3(composed([*TINY, "seed=7"]))
    ref = build(cfg)
    env = training_env(build(cfg).env, ref.normalize, seed=7)
    for k in range(3):
        obs, info = env.reset(seed=123)  # the seed SB3 passes is ignored
        raw, ref_info = ref.env.reset(seed=episode_seed(7, k))
        np.testing.assert_array_equal(obs, ref.normalize(raw))
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        assert info["depth"] == ref_info["depth"]
    assert len(env.starts) == 3


def test_recorded_row_equals_mddpg_trains_row_for_the_same_actions() -> None:
    """The episode columns of metrics.csv mean the same in both apps (peaks over the states
    after each step, the summed return, the last depth)."""
    cfg = without_sb3(composed([*TINY, "exploration=ou", "seed=2"]))
    ours = build(cfg)
    row = run_episode(ours, episode_seed(2, 0))
    actions = ours.replay.action[: row["steps"]]
    env = training_env(build(cfg).env, ours.normalize, seed=2)
    env.reset()
    for a in actions:
        *_, terminated, truncated, _ = env.step(a)
    assert terminated or truncated
    (got,) = env.rows
    assert got["episode"] == 0
    assert (got["steps"], got["success"], got["reason"]) == (
        row["steps"],
        row["success"],
        row["reason"],
    )
    for key in ("return", "peak_force", "peak_moment", "final_depth"):
        assert got[key] == pytest.approx(row[key], rel=1e-12), key


@pytest.mark.parametrize("mode", ["residual", "multiplicative"])
def test_the_action_composition_reaches_the_env(mode: str) -> None:
    """controller.mode composes the revision a with the P controller's a_e as mddpg-train's."""
    noise_free = ["task.noise.action.translation=0", "task.noise.action.rotation=0"]
    cfg = without_sb3(composed([*TINY, *noise_free, f"controller.mode={mode}"]))
    parts = build(cfg)
    env = training_env(parts.env, parts.normalize, seed=0)
    env.reset()
    a = np.array([0.1, -0.1, 0.2, 0.05, -0.05, 0.1])
    info = env.step(a)[-1]
    a_e = np.asarray(info["expert_action"])
    c = np.array([0.25, 0.25, 10.0, 0.5, 0.5, 0.5])  # rules/controller/paper_sim.yaml
    expected = a_e + c * a if mode == "residual" else a_e * a + a_e
    limit = np.array([3.0] * 3 + [0.5] * 3)
    np.testing.assert_allclose(info["executed_action"], np.clip(expected, -limit, limit))
    assert env.unwrapped.action_map.mode == mode
