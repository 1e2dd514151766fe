"""State normalisation to [-1, 1] from fixed bounds (Section II-C, skill 2)."""

from __future__ import annotations

from typing import Any

import numpy as np


class BoundsNormalizer:
    """``x -> clip(2 (x - low) / (high - low) - 1, -1, 1)``, elementwise.

    Args:
        low, high: (obs_dim,) physical bounds of each state component (mm, deg, N, Nm);
            ``high > low`` everywhere. Values outside are clipped to -1 / +1.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray) -> None:
        low = np.asarray(low, np.float64)
        high = np.asarray(high, np.float64)
        if low.shape != high.shape or low.ndim != 1:
            raise ValueError(
                f"low and high must be 1-D of equal shape, got {low.shape}, {high.shape}"
            )
        if not np.all(high > low):
            bad = np.flatnonzero(~(high > low)).tolist()
            raise ValueError(f"normaliser bounds need high > low; violated at indices {bad}")
        self.low, self.high = low, high
        self._scale = 2.0 / (high - low)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(..., obs_dim) physical -> (..., obs_dim) float32 in [-1, 1]."""
        y = (np.asarray(x, np.float64) - self.low) * self._scale - 1.0
        return np.clip(y, -1.0, 1.0).astype(np.float32)

    def state_dict(self) -> dict[str, Any]:
        return {"low": self.low.copy(), "high": self.high.copy()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.__init__(state["low"], state["high"])  # type: ignore[misc]
