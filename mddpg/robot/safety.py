"""The safety layer between the policy and the robot (issue 10, item 5), without any I/O.

Every motion the policy asks for passes :meth:`SafetyLayer.vet` before it reaches the link, and
every state the link returns passes :meth:`SafetyLayer.check`:

1. **clamp**: each component of the motion to ``step_limit`` ``[mm, deg]`` (per step);
2. **workspace**: the pose after the motion must stay in a box around the episode's start
   pose (``workspace``: ``x, y`` and ``rx, ry, rz`` symmetric, ``z`` from ``z_below`` under the
   start to ``z_above`` over it); a motion that would leave it is cut to the box's face (a
   reading past the face by less than ``workspace_tolerance``, the robot's execution error,
   is still inside);
3. **prediction**: the contact force after the motion is predicted from the reading and a
   stiffness estimate, ``F' = F - K dX`` per axis (a motion into the contact raises the
   reaction against it; ``K`` in N/mm and Nm/deg): where ``|F'|`` would exceed
   ``predict_margin`` times the limit, the move is refused (the episode ends, reason
   ``predicted_force`` or ``predicted_moment``, before anything exceeds a limit);
4. **limits**: every reading: a force or moment component beyond ``max_force``/``max_moment``
   (or a non-finite one) ends the episode (``force_limit``, ``moment_limit``, ``sensor_fault``).

The estimate starts from ``stiffness`` and, with ``adapt_stiffness``, follows the largest
``|dF / dX|`` seen on each axis in this episode (motions smaller than ``adapt_min_motion``
are not used), so a stiff contact learnt at one step is predicted at the next. On any stop
the caller moves the pegs back along +Z by ``retreat`` mm (:meth:`retreat_motion`, clamped
per step like any motion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from mddpg.schema import Bool, Invalid, Num, Schema

__all__ = ["SafetyConfig", "SafetyLayer", "Verdict"]

AXES = ("x", "y", "z", "rx", "ry", "rz")


class Axes6(Schema):
    """One number per axis: translations (mm, N/mm) and rotations (deg, Nm/deg)."""

    x: Num = Field(gt=0)
    y: Num = Field(gt=0)
    z: Num = Field(gt=0)
    rx: Num = Field(gt=0)
    ry: Num = Field(gt=0)
    rz: Num = Field(gt=0)

    def array(self) -> np.ndarray:
        return np.array([getattr(self, a) for a in AXES], dtype=float)


class Workspace(Schema):
    """The box around the start pose: ``x, y`` (mm) and ``rx, ry, rz`` (deg) half widths;
    ``z_below``/``z_above`` (mm) under and over the start."""

    x: Num = Field(gt=0)
    y: Num = Field(gt=0)
    z_below: Num = Field(gt=0)
    z_above: Num = Field(gt=0)
    rx: Num = Field(gt=0)
    ry: Num = Field(gt=0)
    rz: Num = Field(gt=0)


class SafetyConfig(Schema):
    """``robot.safety``: see the module docstring. Units N, Nm, mm, deg."""

    max_force: Num = Field(gt=0)
    max_moment: Num = Field(gt=0)
    step_limit: Axes6
    workspace: Workspace
    stiffness: Axes6
    adapt_stiffness: Bool = True
    adapt_min_motion: Num = Field(0.005, gt=0)
    predict_margin: Num = Field(1.0, gt=0, le=1.0)
    retreat: Num = Field(ge=0)
    workspace_tolerance: tuple[Num, Num] = (0.03, 0.01)  # mm, deg past a face: still inside

    @model_validator(mode="after")
    def _tolerance_not_negative(self) -> SafetyConfig:
        if min(self.workspace_tolerance) < 0:
            raise Invalid(
                "workspace_tolerance",
                f"found {list(self.workspace_tolerance)}; allowed: two numbers >= 0 (mm, deg)",
            )
        return self

    @model_validator(mode="after")
    def _depth_reachable(self) -> SafetyConfig:
        if self.retreat > self.workspace.z_above:
            raise Invalid(
                "retreat",
                f"found {self.retreat} mm, more than workspace.z_above = "
                f"{self.workspace.z_above} mm; allowed: a retreat that stays in the workspace",
            )
        return self


@dataclass(frozen=True)
class Verdict:
    """What :meth:`SafetyLayer.vet` decided: the motion to send (``motion``, (6,)) or a stop
    (``stop`` a reason, ``motion`` None); ``clamped`` where the motion was changed."""

    motion: np.ndarray | None
    stop: str = ""
    clamped: bool = False


class SafetyLayer:
    """Vets motions and readings for one episode at a time (:meth:`start` at each episode)."""

    def __init__(self, cfg: SafetyConfig) -> None:
        self.cfg = cfg
        self._step = cfg.step_limit.array()
        self._k0 = cfg.stiffness.array()
        self._limit = np.array([cfg.max_force] * 3 + [cfg.max_moment] * 3)
        w = cfg.workspace
        self._half = np.array([w.x, w.y, math.inf, w.rx, w.ry, w.rz])
        tol = cfg.workspace_tolerance
        self._tol = np.array([tol[0]] * 3 + [tol[1]] * 3, dtype=float)
        self.k = self._k0.copy()
        self.origin = np.zeros(6)
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (pose, force) of the last reading

    def start(self, pose: np.ndarray, fm: np.ndarray) -> str:
        """A new episode from ``pose`` (6,) with reading ``fm`` (6,): the workspace is centred
        here and the stiffness estimate restarts. Returns a stop reason if the reading already
        violates a limit (else "")."""
        self.origin = np.asarray(pose, dtype=float).copy()
        self.k = self._k0.copy()
        self._last = None
        return self.check(pose, fm)

    def check(self, pose: np.ndarray, fm: np.ndarray) -> str:
        """Every reading: "" when safe, else the reason (``sensor_fault``, ``force_limit``,
        ``moment_limit``, ``workspace``). Updates the stiffness estimate."""
        pose, fm = np.asarray(pose, dtype=float), np.asarray(fm, dtype=float)
        if not (np.all(np.isfinite(fm)) and np.all(np.isfinite(pose))):
            return "sensor_fault"
        if self._last is not None and self.cfg.adapt_stiffness:
            dx, df = pose - self._last[0], fm - self._last[1]
            moved = np.abs(dx) >= self.cfg.adapt_min_motion
            if moved.any():
                seen = np.abs(df[moved] / dx[moved])
                self.k[moved] = np.maximum(self.k[moved], seen)
        self._last = (pose.copy(), fm.copy())
        over = np.abs(fm) > self._limit
        if over[:3].any():
            return "force_limit"
        if over[3:].any():
            return "moment_limit"
        if not self._inside(pose, tol=self._tol):
            return "workspace"
        return ""

    def vet(self, pose: np.ndarray, fm: np.ndarray, motion: np.ndarray) -> Verdict:
        """The motion to send from ``pose`` with reading ``fm`` for the policy's ``motion``
        (all (6,), mm and deg): clamped, cut to the workspace, refused where the prediction
        exceeds a limit."""
        pose, fm = np.asarray(pose, dtype=float), np.asarray(fm, dtype=float)
        asked = np.asarray(motion, dtype=float)
        if not np.all(np.isfinite(asked)):
            return Verdict(None, "invalid_action")
        m = np.clip(asked, -self._step, self._step)
        lo, hi = self._box()
        m = np.clip(pose + m, lo, hi) - pose
        clamped = bool(np.any(np.abs(m - asked) > 1e-12))
        predicted = fm - self.k * m
        bound = self.cfg.predict_margin * self._limit
        grows = np.abs(predicted) > np.maximum(bound, np.abs(fm))  # only motions that push on
        if grows[:3].any():
            return Verdict(None, "predicted_force", clamped)
        if grows[3:].any():
            return Verdict(None, "predicted_moment", clamped)
        return Verdict(m, "", clamped)

    def retreat_motion(self, pose: np.ndarray) -> list[np.ndarray]:
        """The motions that pull the pegs ``retreat`` mm back along +Z from ``pose`` (each at
        most ``step_limit.z``; cut at the workspace's top)."""
        top = self.origin[2] + self.cfg.workspace.z_above
        left = max(0.0, min(self.cfg.retreat, top - float(pose[2])))
        steps = []
        while left > 1e-9:
            dz = min(left, self._step[2])
            steps.append(np.array([0.0, 0.0, dz, 0.0, 0.0, 0.0]))
            left -= dz
        return steps

    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        w = self.cfg.workspace
        lo, hi = self.origin - self._half, self.origin + self._half
        lo[2], hi[2] = self.origin[2] - w.z_below, self.origin[2] + w.z_above
        return lo, hi

    def _inside(self, pose: np.ndarray, tol: float | np.ndarray = 0.0) -> bool:
        lo, hi = self._box()
        return bool(np.all(pose >= lo - tol) and np.all(pose <= hi + tol))
