"""Ornstein-Uhlenbeck action noise (Section IV-A), in actor-output units."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class OUNoise:
    """Temporally correlated noise ``mu + x`` with ``x`` a zero-mean OU process.

    ``x <- x - theta * x * dt + sigma * sqrt(dt) * N(0, I)``; each call advances one step and
    returns ``mu + x`` of shape (size,). For a constant ``mu`` this is exactly the OU process
    reverting to ``mu`` (started at ``mu``). Writing the mean as an offset lets the feedback rule
    (Eq. 14) move the noise mean at once: with theta = 0.15 and dt = 0.01 a process reverting to a
    new mean would need ~1/(theta dt) = 667 steps, far longer than an episode (50 steps).

    Args:
        size: action dimension (6).
        sigma: noise scale (authors' code: 0.2); mutable attribute.
        theta, dt: reversion rate and time step (authors' code: 0.15, 0.01).
        rng: source of all randomness.
    """

    def __init__(
        self,
        size: int = 6,
        sigma: float = 0.2,
        theta: float = 0.15,
        dt: float = 0.01,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.size = size
        self.sigma = float(sigma)
        self.theta = float(theta)
        self.dt = float(dt)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.mu = np.zeros(size)  # mutable mean, (size,)
        self._x = np.zeros(size)
        self._sqrt_dt = math.sqrt(dt)

    def __call__(self) -> np.ndarray:
        self._x += -self.theta * self.dt * self._x + (
            self.sigma * self._sqrt_dt * self.rng.standard_normal(self.size)
        )
        return self.mu + self._x

    def reset(self) -> None:
        """Restart the correlated part at zero (start of an episode); mu and sigma are kept."""
        self._x[:] = 0.0

    def state_dict(self) -> dict[str, Any]:
        return {
            "x": self._x.copy(),
            "mu": self.mu.copy(),
            "sigma": self.sigma,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._x[:] = state["x"]
        self.mu[:] = state["mu"]
        self.sigma = float(state["sigma"])
        self.rng.bit_generator.state = state["rng"]
