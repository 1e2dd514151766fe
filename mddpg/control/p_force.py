"""The P force controller that MDDPG revises (paper Eqs. 6-7) and a direct action map.

``a_e = Kp * (F - F_ref)`` (Eq. 6, elementwise over ``[Fx, Fy, Fz, Mx, My, Mz]``), executed
``a_bar = a_e * a + a_e`` (Eq. 7) with the policy's revision ``a`` in ``[-b, b]^6``, then clamped
per step to ``|translation| <= step_limit.translation`` mm and ``|rotation| <=
step_limit.rotation`` deg. Both classes satisfy :class:`mddpg.envs.ActionMap`.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mddpg.envs.config import find_yaml

__all__ = [
    "AXES",
    "ControllerConfigError",
    "ControllerTable",
    "load_controller",
    "PForceController",
    "DirectActionMap",
]

AXES = ("x", "y", "z", "rx", "ry", "rz")


class ControllerConfigError(ValueError):
    """A mistake in a controller table (file, key path, found value, what is allowed)."""


@dataclass(frozen=True)
class ControllerTable:
    """Parsed ``rules/controller/<name>.yaml``; tuples in Eq. 2 order (x, y, z, rx, ry, rz)."""

    name: str
    kp: tuple[float, ...]  # mm/N for x, y, z; deg/Nm for rx, ry, rz
    f_ref: tuple[float, ...]  # N, Nm; on the pegs (Fz > 0 pushes into the hole)
    b: float
    step_translation: float  # mm
    step_rotation: float  # deg


def controller_dir() -> Path:
    import mddpg

    return Path(mddpg.__file__).resolve().parents[1] / "rules" / "controller"


def _check_keys(node: Any, path: str, keys: Sequence[str], src: str) -> None:
    if not isinstance(node, Mapping):
        raise ControllerConfigError(
            f"{src}: key '{path or '<root>'}': found {node!r}; allowed: a mapping"
        )
    for k in node:
        if k not in keys:
            hint = difflib.get_close_matches(str(k), keys, n=1)
            tip = f" (did you mean '{hint[0]}'?)" if hint else ""
            where = f"{path}.{k}" if path else str(k)
            raise ControllerConfigError(
                f"{src}: unknown key '{where}'{tip}; allowed keys: {', '.join(keys)}"
            )
    for k in keys:
        if k not in node:
            where = f"{path}.{k}" if path else k
            raise ControllerConfigError(f"{src}: missing key '{where}'")


def _num(v: Any, path: str, src: str, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or (positive and v <= 0):
        raise ControllerConfigError(
            f"{src}: key '{path}': found {v!r}; allowed: a {'positive ' if positive else ''}number"
        )
    return float(v)


def load_controller(
    table: str | Path | Mapping[str, Any] | ControllerTable, source: str | None = None
) -> ControllerTable:
    """Load ``rules/controller/<name>.yaml`` (a name), a YAML path, or a mapping.

    ``source`` labels a mapping in error messages (e.g. the file Hydra composed it from).
    """
    if isinstance(table, ControllerTable):
        return table
    if isinstance(table, Mapping):
        try:
            from omegaconf import DictConfig, OmegaConf

            if isinstance(table, DictConfig):
                table = OmegaConf.to_container(table, resolve=True)
        except ImportError:  # pragma: no cover
            pass
        src = source or "<mapping>"
        raw, name = dict(table), str(table.get("name", source or "<mapping>"))
        raw.pop("name", None)
    else:
        path = find_yaml(table, controller_dir(), "controller table", ControllerConfigError)
        raw, src, name = yaml.safe_load(path.read_text()) or {}, str(path), path.stem
    _check_keys(raw, "", ("kp", "f_ref", "b", "step_limit"), src)
    _check_keys(raw["kp"], "kp", AXES, src)
    _check_keys(raw["f_ref"], "f_ref", AXES, src)
    _check_keys(raw["step_limit"], "step_limit", ("translation", "rotation"), src)
    return ControllerTable(
        name=name,
        kp=tuple(_num(raw["kp"][a], f"kp.{a}", src) for a in AXES),
        f_ref=tuple(_num(raw["f_ref"][a], f"f_ref.{a}", src) for a in AXES),
        b=_num(raw["b"], "b", src, positive=True),
        step_translation=_num(
            raw["step_limit"]["translation"], "step_limit.translation", src, positive=True
        ),
        step_rotation=_num(
            raw["step_limit"]["rotation"], "step_limit.rotation", src, positive=True
        ),
    )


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
        self.high = np.array([translation] * 3 + [rotation] * 3, dtype=float)
        self.low = -self.high

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a, dtype=float)
        return a.copy(), np.zeros_like(a)

    def map_one(self, a: Sequence[float], fm: Sequence[float]) -> tuple[list[float], list[float]]:
        return [float(x) for x in a], [0.0] * 6
