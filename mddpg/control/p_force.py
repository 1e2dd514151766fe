"""The P force controller that MDDPG revises (paper Eqs. 6-7) and a direct action map.

``a_e = Kp * (F - F_ref)`` (Eq. 6, elementwise over ``[Fx, Fy, Fz, Mx, My, Mz]``), executed
``a_bar = a_e * a + a_e`` (Eq. 7) with the policy's revision ``a`` in ``[-b, b]^6``, then clamped
per step to ``|translation| <= step_limit.translation`` mm and ``|rotation| <=
step_limit.rotation`` deg. Both classes satisfy :class:`mddpg.envs.ActionMap`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.control.table import ControllerTable, load_controller
from mddpg.schema import is_finite_number

__all__ = ["DirectActionMap", "PForceController"]


class PForceController:
    """Eqs. 6-7: ``a_bar = clamp(a_e * a + a_e)``, ``a_e = Kp * (fm - F_ref)``.

    ``low = -b``, ``high = +b`` (6,): the policy's revision space. The zero revision runs the P
    controller alone.
    """

    def __init__(self, table: str | Path | Mapping[str, Any] | ControllerTable = "paper_sim"):
        self.table = load_controller(table)
        t = self.table
        self.kp = np.array(t.kp)
        self.f_ref = np.array(t.f_ref)
        self.limit = np.array([t.step_translation] * 3 + [t.step_rotation] * 3)
        self.low = np.full(6, -t.b)
        self.high = np.full(6, t.b)
        self._kp, self._fr, self._lim = list(t.kp), list(t.f_ref), self.limit.tolist()

    def expert(self, fm: np.ndarray) -> np.ndarray:
        """``a_e`` (N, 6) from measured ``[F, M]`` (N, 6) (Eq. 6)."""
        return self.kp * (fm - self.f_ref)

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ae = self.kp * (fm - self.f_ref)
        ex = ae * a + ae
        return np.clip(ex, -self.limit, self.limit), ae

    def map_one(self, a: Sequence[float], fm: Sequence[float]) -> tuple[list[float], list[float]]:
        ae = [k * (f - r) for k, f, r in zip(self._kp, fm, self._fr, strict=True)]
        ex = []
        for e, ai, lim in zip(ae, a, self._lim, strict=True):
            v = e * ai + e
            ex.append(lim if v > lim else (-lim if v < -lim else v))
        return ex, ae


class DirectActionMap:
    """The action is the pose increment itself, bounded by ``translation`` mm / ``rotation`` deg."""

    def __init__(self, translation: float = 3.0, rotation: float = 0.5):
        for what, v in (("translation", translation), ("rotation", rotation)):
            if not (is_finite_number(v) and v > 0):
                raise ValueError(f"DirectActionMap {what}: found {v!r}; allowed: a number > 0")
        self.high = np.array([translation] * 3 + [rotation] * 3, dtype=float)
        self.low = -self.high

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a, dtype=float)
        return a.copy(), np.zeros_like(a)

    def map_one(self, a: Sequence[float], fm: Sequence[float]) -> tuple[list[float], list[float]]:
        return [float(x) for x in a], [0.0] * 6
