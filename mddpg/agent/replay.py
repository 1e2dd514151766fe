"""First-in-first-out replay memory on preallocated numpy arrays (Section II-C, Table I: 1e4).

Only ``terminated`` is stored: a transition cut by the step limit (truncated) bootstraps from its
next state like any other, so the buffer has no ``truncated`` field (see :mod:`mddpg.agent.ddpg`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Batch:
    """A mini-batch of transitions, float32 numpy arrays.

    Shapes: ``obs`` and ``next_obs`` (n, obs_dim), ``action`` (n, act_dim) (the policy-space action
    that was executed, i.e. the perturbed actor output in [-b, b]), ``reward`` (n,),
    ``terminated`` (n,) with 1.0 where the episode ended in a terminal state.
    """

    obs: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray

    def __len__(self) -> int:
        return len(self.reward)


BATCH_FIELDS = ("obs", "action", "reward", "next_obs", "terminated")
"""The fields of a :class:`Batch` (and a replay's arrays), in order."""


class ReplayBuffer:
    """FIFO ring buffer: once full, each new transition overwrites the oldest one."""

    _FIELDS = BATCH_FIELDS

    def __init__(self, obs_dim: int = 12, act_dim: int = 6, capacity: int = 10_000) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.action = np.zeros((capacity, act_dim), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self._pos = 0  # index of the next write
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float | np.ndarray,
        next_obs: np.ndarray,
        terminated: bool | np.ndarray,
    ) -> None:
        """Store one transition (obs of shape (obs_dim,)) or a batch (obs of shape (n, obs_dim))."""
        if np.ndim(obs) == 1:  # one transition: write in place, no index arrays
            i = self._pos
            self.obs[i] = obs
            self.action[i] = action
            self.reward[i] = reward
            self.next_obs[i] = next_obs
            self.terminated[i] = terminated
            self._pos = (i + 1) % self.capacity
            self._size = min(self._size + 1, self.capacity)
            return
        obs = np.asarray(obs, np.float32)
        if obs.ndim == 1:
            obs, next_obs = obs[None], np.asarray(next_obs, np.float32)[None]
            action = np.asarray(action, np.float32)[None]
        n = len(obs)
        reward = np.broadcast_to(np.asarray(reward, np.float32), (n,))
        terminated = np.broadcast_to(np.asarray(terminated, np.float32), (n,))
        if n > self.capacity:  # only the newest `capacity` survive anyway
            obs, action, reward = (
                obs[-self.capacity :],
                action[-self.capacity :],
                reward[-self.capacity :],
            )
            next_obs, terminated = next_obs[-self.capacity :], terminated[-self.capacity :]
            self._pos = (self._pos + n - self.capacity) % self.capacity  # as if added one by one
            n = self.capacity
        idx = (self._pos + np.arange(n)) % self.capacity
        self.obs[idx] = obs
        self.action[idx] = action
        self.reward[idx] = reward
        self.next_obs[idx] = next_obs
        self.terminated[idx] = terminated
        self._pos = (self._pos + n) % self.capacity
        self._size = min(self._size + n, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """Uniformly sample ``batch_size`` stored transitions (with replacement) using ``rng``."""
        idx = self._indices(batch_size, rng)
        # take(axis=0) gathers rows ~3x faster than fancy indexing here; same values
        return Batch(
            self.obs.take(idx, axis=0),
            self.action.take(idx, axis=0),
            self.reward.take(idx),
            self.next_obs.take(idx, axis=0),
            self.terminated.take(idx),
        )

    def sample_into(self, batch_size: int, rng: np.random.Generator, out: Batch) -> None:
        """:meth:`sample` (the same draw from ``rng``, the same values) written into ``out``:
        float32 arrays (batch_size, obs_dim), (batch_size, act_dim), (batch_size,),
        (batch_size, obs_dim), (batch_size,), e.g. one seed's rows of a stacked batch."""
        idx = self._indices(batch_size, rng)
        for field in self._FIELDS:  # mode="clip": unbuffered; every index is in range
            getattr(self, field).take(idx, axis=0, out=getattr(out, field), mode="clip")

    def _indices(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return rng.integers(0, self._size, size=batch_size)

    def state_dict(self) -> dict[str, Any]:
        """Copies of the stored transitions plus the write position (for checkpoints)."""
        state: dict[str, Any] = {f: getattr(self, f)[: self._size].copy() for f in self._FIELDS}
        state.update(pos=self._pos, size=self._size, capacity=self.capacity)
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(
                f"replay capacity mismatch: checkpoint {state['capacity']}, buffer {self.capacity}"
            )
        size = int(state["size"])
        for f in self._FIELDS:
            getattr(self, f)[:size] = state[f]
        self._pos, self._size = int(state["pos"]), size
