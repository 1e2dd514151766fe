"""The P force controller that MDDPG revises (paper Eqs. 6-7) and a direct action map.

``a_e = Kp * (F - F_ref)`` (Eq. 6, elementwise over ``[Fx, Fy, Fz, Mx, My, Mz]``) and the policy's
output ``a`` in ``[-b, b]^6`` are composed per the table's ``mode``:

- ``multiplicative`` (Eq. 7): ``a_bar = a_e * a + a_e``;
- ``residual`` (ours): ``a_bar = a_e + c * a``, ``c = residual_scale`` (mm, deg per unit of a);
- ``direct`` (ours): ``a_bar = c * a``; ``a_e`` is still returned as the expert estimate;

then clamped per step to ``|translation| <= step_limit.translation`` mm and ``|rotation| <=
step_limit.rotation`` deg. In the first two modes the zero action is the P controller alone.
Both classes satisfy :class:`mddpg.envs.ActionMap`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.control.table import ControllerTable, load_controller
from mddpg.schema import is_finite_number

__all__ = ["DirectActionMap", "PForceController"]


class PForceController:
    """Eqs. 6-7: ``a_bar = clamp(compose(a_e, a))``, ``a_e = Kp * (fm - F_ref)``.

    ``low = -b``, ``high = +b`` (6,): the policy's action space. ``mode`` (from the table) picks
    the composition (module docstring); with ``multiplicative`` or ``residual`` the zero action
    runs the P controller alone. The second output of :meth:`map` is always ``a_e``: in
    ``direct`` mode it is not what the zero action executes but what the P controller would
    (the expert estimate the feedback exploration's Eq. 12 compares against).
    """

    def __init__(self, table: str | Path | Mapping[str, Any] | ControllerTable = "paper_sim"):
        self.table = load_controller(table)
        t = self.table
        self.kp = np.array(t.kp)
        self.f_ref = np.array(t.f_ref)
        self.limit = np.array([t.step_translation] * 3 + [t.step_rotation] * 3)
        self.low = np.full(6, -t.b)
        self.high = np.full(6, t.b)
        self.mode = t.mode
        self.scale = np.array(t.residual_scale or (0.0,) * 6)  # c (6,), unused if multiplicative
        self._kp, self._fr, self._lim = list(t.kp), list(t.f_ref), self.limit.tolist()
        self._c = self.scale.tolist()

    def p_controller(self) -> PForceController:
        """The same table in ``multiplicative`` mode: its zero action is the P controller alone
        (with the same step limit), the baseline to compare a ``direct`` policy with."""
        if self.mode == "multiplicative":
            return self
        return PForceController(replace(self.table, mode="multiplicative"))

    def expert(self, fm: np.ndarray) -> np.ndarray:
        """``a_e`` (N, 6) from measured ``[F, M]`` (N, 6) (Eq. 6)."""
        return self.kp * (fm - self.f_ref)

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a_bar, a_e)``, both (N, 6) mm and deg, from ``a`` (N, 6) and ``fm`` (N, 6) N, Nm."""
        ae = self.kp * (fm - self.f_ref)
        if self.mode == "multiplicative":
            ex = ae * a + ae
        elif self.mode == "residual":
            ex = ae + self.scale * a
        else:  # direct
            ex = self.scale * a
        return np.clip(ex, -self.limit, self.limit), ae

    def map_one(self, a: Sequence[float], fm: Sequence[float]) -> tuple[list[float], list[float]]:
        """:meth:`map` for one environment on floats (the same expressions, the same numbers)."""
        ae = [k * (f - r) for k, f, r in zip(self._kp, fm, self._fr, strict=True)]
        mode, ex = self.mode, []
        for e, ai, c, lim in zip(ae, a, self._c, self._lim, strict=True):
            if mode == "multiplicative":
                v = e * ai + e
            elif mode == "residual":
                v = e + c * ai
            else:
                v = c * ai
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
