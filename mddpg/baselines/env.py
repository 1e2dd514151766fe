"""gymnasium wrappers that give another learner exactly mddpg-train's episodes.

:func:`training_env` wraps the env of :func:`mddpg.runs.compose.build` (the task, the P
controller and its composition ``controller.mode``, the reward, all as mddpg-train builds them)::

    EpisodeRecorder(NormalizedObservation(EpisodeSeeds(PegInHoleEnv)))

* :class:`EpisodeSeeds`: reset ``k`` (from 0) uses ``episode_seed(seed, k)``, the seed of
  mddpg-train's episode ``k`` (any seed the caller passes is ignored);
* :class:`NormalizedObservation`: the raw ``[P, O, F, M]`` (12,) mapped by ``Parts.normalize``
  to float32 in [-1, 1], as mddpg-train's agent sees it;
* :class:`EpisodeRecorder`: one row per finished episode with metrics.csv's episode columns,
  computed as :func:`mddpg.runs.loop.run_episode` computes them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from mddpg.runs.loop import episode_seed

__all__ = ["EpisodeRecorder", "EpisodeSeeds", "NormalizedObservation", "training_env"]


class EpisodeSeeds(gym.Wrapper):
    """Reset ``k`` of the wrapped env is ``reset(seed=episode_seed(seed, first + k))``."""

    def __init__(self, env: gym.Env, seed: int, first_episode: int = 0) -> None:
        super().__init__(env)
        self.run_seed = int(seed)
        self.episode = int(first_episode)  # the episode the next reset starts

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        s = episode_seed(self.run_seed, self.episode)
        self.episode += 1
        return self.env.reset(seed=s, options=options)


class NormalizedObservation(gym.ObservationWrapper):
    """Observations through ``normalize`` ((12,) raw -> (12,) float32 in [-1, 1])."""

    def __init__(self, env: gym.Env, normalize: Callable[[np.ndarray], np.ndarray]) -> None:
        super().__init__(env)
        self.normalize = normalize
        shape = env.observation_space.shape
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape, np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.normalize(observation)


class EpisodeRecorder(gym.Wrapper):
    """Collects each finished episode's row: ``steps, success, reason, return, peak_force,
    peak_moment, final_depth`` (peaks over the states after each step, N and Nm; depth mm), and
    the episode's first (normalised) observation in :attr:`starts`."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.rows: list[dict[str, Any]] = []  # finished episodes, in order
        self.starts: list[np.ndarray] = []  # first observation of every episode begun
        self._ret = self._peak_f = self._peak_m = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.starts.append(np.array(obs))
        self._ret = self._peak_f = self._peak_m = 0.0
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._ret += float(reward)
        self._peak_f = max(self._peak_f, info["f_max"])
        self._peak_m = max(self._peak_m, info["m_max"])
        if terminated or truncated:
            self.rows.append(
                {
                    "episode": len(self.rows),
                    "steps": info["steps"],
                    "success": bool(info["success"]),
                    "reason": str(info["reason"]),
                    "return": self._ret,
                    "peak_force": self._peak_f,
                    "peak_moment": self._peak_m,
                    "final_depth": info["depth"],
                }
            )
        return obs, reward, terminated, truncated, info


def training_env(env: gym.Env, normalize: Callable, seed: int) -> EpisodeRecorder:
    """``env`` (mddpg-train's, from ``build``) with mddpg-train's episode seeds and
    observations, recording each episode's metrics."""
    return EpisodeRecorder(NormalizedObservation(EpisodeSeeds(env, seed), normalize))
