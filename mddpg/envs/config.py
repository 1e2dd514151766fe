"""Task configuration: the schema of ``conf/task/<name>.yaml`` and the flat :class:`TaskConfig`.

A task file is plain YAML (Hydra composes it as the config group ``task``). :func:`load_task`
accepts a task name (looked up with :func:`mddpg.resources.find_file`, the user's ``conf/task``
folders first), a path, a mapping or a :class:`TaskConfig`, and returns a frozen
:class:`TaskConfig`. The file is checked by :class:`TaskSchema` (pydantic models nested like the
YAML, built on :mod:`mddpg.schema`): every mistake raises one :class:`TaskConfigError` line naming
the file, the key path, what was found and what is allowed. Values that are legal but make the
normalised observation meaningless raise a :class:`TaskConfigWarning` saying so.

Shape (units in brackets)::

    pegs:   {positions: [[x, y], ...] [mm, tool frame], diameter [mm], length [mm]}
    holes:  {diameter [mm], depth [mm], chamfer [mm] = 0, offsets: [[dx, dy], ...] | null}
    tool_point_height: [mm]     # O' above the peg tips along the tool axis
    contact: {stiffness [N/mm], friction [-], axial_stiffness [N/mm] | null (= stiffness),
              mount: {stiffness: {x, y, z [N/mm], rx, ry, rz [Nm/deg]},
                      tol: {force [N], moment [Nm]}, max_iter} | null (rigid mount)}
    noise:  {sensor: {kind: additive|multiplicative|none, force [N or -], moment [Nm or -]},
             action: {translation [mm], rotation [deg]}, force_z_clip: [lo, hi] [N] | null}
    episode: {goal_depth [mm], k_max, max_force [N], max_moment [Nm]}
    start:  {mode: random|robustness|exact|search, xy [mm], depth: [lo, hi] [mm], angles:
             [ax, ay, az] [deg], min_force [N], max_tries, pose: [6] | null,
             robustness: {depth [mm], rotate_z [deg], shift_y [mm], after: coaxial|search,
                          pivot: [x, y] [mm, base frame] | null (the tool point)},
             search: {height [mm], xy [mm], angles: [3] [deg], step [mm], noise: [6]
                      [mm, deg per step], force_range: [lo, hi] [N], max_steps} | null}
    bounds: {low: [12], high: [12]}   # normalisation of [P, O, F, M]

``diameter`` and ``length`` take one number for all pegs or a list with one per peg.
"""

from __future__ import annotations

import math
import typing
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Discriminator, Field, Tag, model_validator

from mddpg.schema import (
    ConfigError,
    Int,
    Invalid,
    Num,
    Schema,
    describe,
    did_you_mean,
    is_finite_number,
    read_yaml,
    validate,
)

__all__ = [
    "START_MODES",
    "EnvArgumentError",
    "TaskConfig",
    "TaskConfigError",
    "TaskConfigWarning",
    "TaskSchema",
    "load_task",
]

StartMode = Literal["random", "robustness", "exact", "search"]
START_MODES: tuple[str, ...] = typing.get_args(StartMode)


class TaskConfigError(ConfigError):
    """A mistake in a task configuration: ``<file>: <key>: found ...; allowed: ...``."""


class TaskConfigWarning(UserWarning):
    """A legal task value with a consequence the user may not intend (the message says which)."""


class EnvArgumentError(ConfigError):
    """A wrong argument to an environment: a ``gymnasium.make`` keyword or a reset option."""


# ---------------------------------------------------------------------- field types
def show(value: Any) -> str:
    """A number or a list of numbers as written in YAML, for messages (``[0.5, 2]``)."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def _exactly(n: int, what: str) -> BeforeValidator:
    """A list of exactly ``n`` items (the items are checked by the annotated type)."""

    def check(value: Any) -> Any:
        if not isinstance(value, list | tuple) or len(value) != n:
            raise Invalid("", f"found {describe(value)}; allowed: a list of {n} numbers {what}")
        return value

    return BeforeValidator(check)


def _per_peg_kind(value: Any) -> str:
    return "per-peg[list]" if isinstance(value, list | tuple) else "per-peg[one]"


def _number_or_list(value: Any) -> Any:
    if isinstance(value, list | tuple | int | float):  # booleans are refused by ``Num``
        return value
    raise Invalid("", f"found {describe(value)}; allowed: a number or a list of one per peg")


Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
PerPeg = Annotated[
    Annotated[Pos, Tag("per-peg[one]")] | Annotated[list[Pos], Tag("per-peg[list]")],
    Discriminator(_per_peg_kind),
    BeforeValidator(_number_or_list),
]
"""One positive number for every peg, or a list of one per peg (mm)."""
Point = Annotated[tuple[Num, Num], _exactly(2, "[x, y] (mm)")]
Pose = Annotated[tuple[Num, Num, Num, Num, Num, Num], _exactly(6, "[Px, Py, Pz, Ox, Oy, Oz]")]
Vec12 = Annotated[tuple[Num, ...], _exactly(12, "[P (mm), O (deg), F (N), M (Nm)]")]


def _each(value: float | list[float], n: int) -> tuple[float, ...]:
    return tuple(float(v) for v in value) if isinstance(value, list) else (float(value),) * n


def _at(key: str, value: Any, i: int) -> str:
    """``key[i]`` for a per-peg list, ``key`` for one number given for all pegs."""
    return f"{key}[{i}]" if isinstance(value, list) else key


# ---------------------------------------------------------------------- models
class PegsSchema(Schema):
    """``pegs``: tip centres in the tool frame (mm), diameters and lengths (mm)."""

    positions: Annotated[list[Point], Field(min_length=1)]
    diameter: PerPeg
    length: PerPeg

    @model_validator(mode="after")
    def _check(self) -> PegsSchema:
        n = len(self.positions)
        for key in ("diameter", "length"):
            value = getattr(self, key)
            if isinstance(value, list) and len(value) != n:
                raise Invalid(
                    key,
                    f"found a list of {len(value)}; allowed: one number for all pegs or a list of"
                    f" {n} (one per peg of pegs.positions)",
                )
        d = _each(self.diameter, n)
        for j in range(n):
            for i in range(j):
                (xi, yi), (xj, yj) = self.positions[i], self.positions[j]
                gap = math.hypot(xj - xi, yj - yi)
                if gap < 0.5 * (d[i] + d[j]):
                    raise Invalid(
                        f"positions[{j}]",
                        f"found {show(self.positions[j])}: peg {j} overlaps peg {i} at "
                        f"{show(self.positions[i])} (axes {gap:g} mm apart, diameters {d[i]:g} "
                        f"and {d[j]:g} mm); allowed: axes at least {0.5 * (d[i] + d[j]):g} mm "
                        "apart",
                    )
        return self


class HolesSchema(Schema):
    """``holes``: diameters (mm), depth (mm), 45-degree chamfer (mm), axis offsets (mm)."""

    diameter: PerPeg
    depth: Pos
    chamfer: NonNeg = 0.0
    offsets: list[Point] | None = None

    @model_validator(mode="after")
    def _check(self) -> HolesSchema:
        if self.chamfer >= self.depth:
            raise Invalid(
                "chamfer",
                f"found {describe(self.chamfer)}; allowed: a number < holes.depth = "
                f"{self.depth:g} (a chamfer cannot be deeper than its hole)",
            )
        return self


class MountStiffnessSchema(Schema):
    """``contact.mount.stiffness``: the pegs' mount spring per axis of the tool point O' (base
    frame): translations x, y, z in N/mm, rotations rx, ry, rz in Nm/deg."""

    x: Pos
    y: Pos
    z: Pos
    rx: Pos
    ry: Pos
    rz: Pos


class MountTolSchema(Schema):
    """``contact.mount.tol``: the equilibrium solve stops when every force component of the
    residual ``K d - W`` is within ``force`` (N) and every moment component within ``moment``
    (Nm). Defaults: a fifth of the default tasks' sensor noise (0.5 N, 0.02 Nm) and below."""

    force: Pos = 0.1
    moment: Pos = 0.005


class MountSchema(Schema):
    """``contact.mount``: a compliant mount between the commanded flange pose and the pegs
    (:mod:`mddpg.envs.compliance`); ``max_iter`` bounds the contact evaluations of one step's
    solve."""

    stiffness: MountStiffnessSchema
    tol: MountTolSchema = MountTolSchema()
    max_iter: Annotated[Int, Field(ge=1)] = 20


class ContactSchema(Schema):
    """``contact``: stiffness E of walls and rims (N/mm, Eq. 21), friction coefficient mu (Eq.
    22), ``axial_stiffness`` of the top face, chamfer and bottom (N/mm; null: ``stiffness``) and
    an optional compliant ``mount`` (null: the pegs follow the commanded pose rigidly)."""

    stiffness: Pos
    friction: NonNeg
    axial_stiffness: Pos | None = None
    mount: MountSchema | None = None


class SensorNoiseSchema(Schema):
    """``noise.sensor``: Eq. 24 additive sigma (N, Nm), or relative sigma when multiplicative."""

    kind: Literal["additive", "multiplicative", "none"]
    force: NonNeg
    moment: NonNeg


class ActionNoiseSchema(Schema):
    """``noise.action``: std of the executed motion per step (mm, deg)."""

    translation: NonNeg
    rotation: NonNeg


class NoiseSchema(Schema):
    """``noise``: sensor and action noise, optional clip of the measured Fz (N)."""

    sensor: SensorNoiseSchema
    action: ActionNoiseSchema
    force_z_clip: Annotated[tuple[Num, Num], _exactly(2, "[lo, hi] (N)")] | None = None

    @model_validator(mode="after")
    def _check(self) -> NoiseSchema:
        clip = self.force_z_clip
        if clip is not None and not clip[0] < clip[1]:
            raise Invalid("force_z_clip", f"found {show(clip)}; allowed: [lo, hi] with lo < hi")
        if clip is not None and not clip[0] <= 0.0 <= clip[1]:
            raise Invalid(
                "force_z_clip",
                f"found {show(clip)}; allowed: a range holding 0 (a sensor's saturation; "
                "otherwise a free peg reads a force it does not feel)",
            )
        return self


class EpisodeSchema(Schema):
    """``episode``: goal depth (mm), K_max steps, safety limits (N, Nm)."""

    goal_depth: Pos
    k_max: Annotated[Int, Field(ge=1)]
    max_force: Pos
    max_moment: Pos


class RobustnessSchema(Schema):
    """``start.robustness`` (Section VI-B): from a coaxial pose ``depth`` mm in (``after:
    coaxial``, default) or from a search-phase start (``after: search``, the paper's literal
    protocol), rotate ``rotate_z`` deg about base Z through ``pivot`` (base-frame [x, y] mm;
    null: the tool point O') and shift ``shift_y`` mm along base Y."""

    depth: NonNeg
    rotate_z: Num
    shift_y: Num
    after: Literal["coaxial", "search"] = "coaxial"
    pivot: Annotated[tuple[Num, Num], _exactly(2, "[x, y] (mm)")] | None = None


class SearchSchema(Schema):
    """``start.search`` (Section VI-A): the search phase before an episode. From an approach pose
    with the tips ``height`` mm above the top faces, positional error ``U(-xy, xy)`` mm and
    orientation error ``U(-angles, angles)`` deg, the pegs descend ``step`` mm per step plus a
    constant noise drawn once per search, ``U(-noise, noise)`` per action component (mm, deg per
    step), until the noise-free max |F| reaches ``force_range[0]``; the start is kept when it is
    at most ``force_range[1]`` (and the moments below the limit), else the search is redrawn.
    ``max_steps`` bounds one search."""

    height: NonNeg
    xy: NonNeg
    angles: Annotated[tuple[NonNeg, NonNeg, NonNeg], _exactly(3, "[ax, ay, az] (deg)")]
    step: Annotated[Num, Field(gt=0)]
    noise: Annotated[
        tuple[NonNeg, NonNeg, NonNeg, NonNeg, NonNeg, NonNeg], _exactly(6, "[x, y, z, rx, ry, rz]")
    ]
    force_range: Annotated[tuple[Annotated[Num, Field(gt=0)], Num], _exactly(2, "[lo, hi] (N)")]
    max_steps: Annotated[Int, Field(ge=1)]

    @model_validator(mode="after")
    def _check(self) -> SearchSchema:
        lo, hi = self.force_range
        if not lo < hi:
            raise Invalid("force_range", f"found {show(self.force_range)}; allowed: lo < hi (N)")
        if self.noise[2] >= self.step:
            raise Invalid(
                "noise[2]",
                f"found {describe(self.noise[2])}; allowed: a number < step = {self.step:g} (else "
                "a search can move up instead of down)",
            )
        return self


class StartSchema(Schema):
    """``start``: how a reset picks the start pose."""

    mode: StartMode
    xy: NonNeg
    depth: Annotated[tuple[NonNeg, NonNeg], _exactly(2, "[lo, hi] (mm)")]
    angles: Annotated[tuple[NonNeg, NonNeg, NonNeg], _exactly(3, "[ax, ay, az] (deg)")]
    min_force: NonNeg
    max_tries: Annotated[Int, Field(ge=1)]
    pose: Pose | None = None
    robustness: RobustnessSchema
    search: SearchSchema | None = None

    @model_validator(mode="after")
    def _check(self) -> StartSchema:
        if self.search is None and (self.mode == "search" or self.robustness.after == "search"):
            key = "mode" if self.mode == "search" else "robustness.after"
            raise Invalid(
                "search",
                f"found nothing (null), but start.{key} is 'search'; allowed: a mapping "
                "{height, xy, angles, step, noise, force_range, max_steps}",
            )
        if self.depth[0] > self.depth[1]:
            raise Invalid("depth", f"found {show(self.depth)}; allowed: [lo, hi] with lo <= hi")
        if self.mode == "exact" and self.pose is None:
            raise Invalid(
                "pose",
                "found nothing (null); allowed: a list of 6 numbers [Px, Py, Pz, Ox, Oy, Oz] "
                "when start.mode is 'exact'",
            )
        return self


class BoundsSchema(Schema):
    """``bounds``: raw values mapped to -1 and +1 by the normalisation of ``[P, O, F, M]``."""

    low: Vec12
    high: Vec12

    @model_validator(mode="after")
    def _check(self) -> BoundsSchema:
        for i, (lo, hi) in enumerate(zip(self.low, self.high, strict=True)):
            if not lo < hi:
                raise Invalid(
                    f"high[{i}]",
                    f"found {describe(hi)}; allowed: a number > bounds.low[{i}] = {lo:g}",
                )
        return self


class TaskSchema(Schema):
    """A whole task file; the checks that span sections are here."""

    name: str | None = None
    description: str | None = None
    pegs: PegsSchema
    holes: HolesSchema
    tool_point_height: NonNeg
    contact: ContactSchema
    noise: NoiseSchema
    episode: EpisodeSchema
    start: StartSchema
    bounds: BoundsSchema

    @property
    def n_pegs(self) -> int:
        return len(self.pegs.positions)

    @model_validator(mode="after")
    def _check(self) -> TaskSchema:
        n, pegs, holes, ep, st = self.n_pegs, self.pegs, self.holes, self.episode, self.start
        if isinstance(holes.diameter, list) and len(holes.diameter) != n:
            raise Invalid(
                "holes.diameter",
                f"found a list of {len(holes.diameter)}; allowed: one number for all holes or a "
                f"list of {n} (one per peg of pegs.positions)",
            )
        if holes.offsets is not None and len(holes.offsets) != n:
            raise Invalid(
                "holes.offsets",
                f"found a list of {len(holes.offsets)}; allowed: null or a list of {n} [dx, dy] "
                "pairs (one per peg of pegs.positions)",
            )
        d, dh = _each(pegs.diameter, n), _each(holes.diameter, n)
        for i in range(n):
            if d[i] >= dh[i]:
                raise Invalid(
                    _at("pegs.diameter", pegs.diameter, i),
                    f"found {describe(d[i])}; allowed: a number < "
                    f"{_at('holes.diameter', holes.diameter, i)} = {dh[i]:g} (a peg as wide as its "
                    "hole cannot enter it)",
                )
        self._check_holes_apart(dh)
        depth, goal, length = holes.depth, ep.goal_depth, min(_each(pegs.length, n))
        if goal >= depth:
            raise Invalid(
                "episode.goal_depth",
                f"found {describe(goal)}; allowed: a number < holes.depth = {depth:g} (the goal "
                "must lie above the hole bottom)",
            )
        if goal > length:
            raise Invalid(
                "episode.goal_depth",
                f"found {describe(goal)}; allowed: a number <= the shortest peg's pegs.length = "
                f"{length:g} (a peg cannot go deeper than it is long)",
            )
        if st.depth[1] >= goal:
            raise Invalid(
                "start.depth",
                f"found {show(st.depth)}; allowed: depths < episode.goal_depth = {goal:g} (a "
                "start at or beyond the goal would count as a 1-step success)",
            )
        if st.robustness.depth >= goal:
            raise Invalid(
                "start.robustness.depth",
                f"found {describe(st.robustness.depth)}; allowed: a number < "
                f"episode.goal_depth = {goal:g} (a start at or beyond the goal would count as a "
                "1-step success)",
            )
        if st.pose is not None:
            problem = start_pose_problem(
                st.pose, self.pegs.positions, self.tool_point_height, self.holes.depth, goal
            )
            if problem is not None:
                raise Invalid("start.pose", problem)
        if st.min_force >= ep.max_force:
            raise Invalid(
                "start.min_force",
                f"found {describe(st.min_force)}; allowed: a number < episode.max_force = "
                f"{ep.max_force:g} (a start must be in contact and within the force limit)",
            )
        if st.search is not None and st.search.force_range[1] >= ep.max_force:
            raise Invalid(
                "start.search.force_range",
                f"found {show(st.search.force_range)}; allowed: hi < episode.max_force = "
                f"{ep.max_force:g} (a search must stop within the force limit)",
            )
        return self

    def _check_holes_apart(self, dh: tuple[float, ...]) -> None:
        """Hole circles at the top face (radius + chamfer) must not intersect."""
        holes, c = self.holes, self.holes.chamfer
        off = holes.offsets or [(0.0, 0.0)] * self.n_pegs
        pegs = self.pegs.positions
        centres = [(q[0] + o[0], q[1] + o[1]) for q, o in zip(pegs, off, strict=True)]
        for j in range(self.n_pegs):
            for i in range(j):
                gap = math.hypot(centres[j][0] - centres[i][0], centres[j][1] - centres[i][1])
                need = 0.5 * (dh[i] + dh[j]) + 2.0 * c
                if gap < need:
                    key = f"holes.offsets[{j}]" if holes.offsets else "holes.diameter"
                    found = holes.offsets[j] if holes.offsets else holes.diameter
                    raise Invalid(
                        key,
                        f"found {show(found)}: hole {j} overlaps hole {i} (axes at "
                        f"{show(centres[j])} and {show(centres[i])}, {gap:g} mm apart; top-face "
                        f"diameters with chamfer {dh[j] + 2 * c:g} and {dh[i] + 2 * c:g} mm); "
                        f"allowed: hole axes at least {need:g} mm apart",
                    )


def tip_depths(
    pose: Sequence[float],
    positions: Sequence[Sequence[float]],
    tool_point_height: float,
    hole_depth: float,
) -> list[float]:
    """Depth of every peg tip (mm below the top face) at ``pose`` [Px, Py, Pz, Ox, Oy, Oz]
    (mm, deg), pegs at ``positions`` (mm) in the tool frame."""
    _, _, pz, ox, oy, _ = pose
    a, b = math.radians(ox), math.radians(oy)
    # third row of R = Rz Ry Rx: tip height = Pz + r20 qx + r21 qy - r22 h
    r20, r21, r22 = -math.sin(b), math.cos(b) * math.sin(a), math.cos(b) * math.cos(a)
    h = tool_point_height
    return [hole_depth - (pz + r20 * x + r21 * y - r22 * h) for x, y in positions]


def start_pose_problem(
    pose: Sequence[float],
    positions: Sequence[Sequence[float]],
    tool_point_height: float,
    hole_depth: float,
    goal_depth: float,
    task: str = "",
) -> str | None:
    """What is wrong with an exact start ``pose`` (see :func:`tip_depths`), as the "found ...;
    allowed: ..." part of an error, or None: every tip at or beyond ``goal_depth`` (mm below the
    top face) would count as a 1-step success."""
    shallowest = min(tip_depths(pose, positions, tool_point_height, hole_depth))
    if shallowest < goal_depth:
        return None
    owner = f"task {task}'s " if task else ""
    return (
        f"found {show(list(pose))} (every tip {shallowest:g} mm or more deep); allowed: a pose "
        f"with a tip shallower than {owner}episode.goal_depth = {goal_depth:g} (a start at or "
        "beyond the goal would count as a 1-step success)"
    )


# ---------------------------------------------------------------------- flat config
@dataclass(frozen=True)
class TaskConfig:
    """Parsed task for the simulator. Per-peg tuples have one entry per peg (length ``n_pegs``).

    ``source`` names the file (and overrides) it came from, for error messages; ``spec`` is the
    validated :class:`TaskSchema` (``load_task(config, **overrides)`` starts from it).
    """

    name: str
    peg_xy: tuple[tuple[float, float], ...]
    peg_diameter: tuple[float, ...]
    peg_length: tuple[float, ...]
    hole_diameter: tuple[float, ...]
    hole_depth: float
    chamfer: float
    hole_offsets: tuple[tuple[float, float], ...]
    tool_point_height: float
    stiffness: float
    friction: float
    sensor_noise_kind: str
    sensor_noise_force: float
    sensor_noise_moment: float
    action_noise_translation: float
    action_noise_rotation: float
    force_z_clip: tuple[float, float] | None
    goal_depth: float
    k_max: int
    max_force: float
    max_moment: float
    start_mode: str
    start_xy: float
    start_depth: tuple[float, float]
    start_angles: tuple[float, float, float]
    start_min_force: float
    start_max_tries: int
    start_pose: tuple[float, ...] | None
    robust_depth: float
    robust_rotate_z: float
    robust_shift_y: float
    obs_low: tuple[float, ...]
    obs_high: tuple[float, ...]
    source: str = field(default="<task>", compare=False)
    spec: TaskSchema | None = field(default=None, compare=False, repr=False)
    start_search: SearchSchema | None = None
    robust_after: str = "coaxial"
    robust_pivot: tuple[float, float] | None = None
    axial_stiffness: float | None = None
    mount_stiffness: tuple[float, float, float, float, float, float] | None = None
    mount_tol: tuple[float, float] = (0.1, 0.005)
    mount_max_iter: int = 20

    @property
    def n_pegs(self) -> int:
        return len(self.peg_xy)

    def check_pose(self, pose: Sequence[float] | None, source: str, key: str = "pose") -> None:
        """An exact start ``pose`` given outside the task file (eval.pose, mddpg-eval's and
        mddpg-plot-episode's pose) checked as ``start.pose`` is: a :class:`TaskConfigError`
        naming ``source`` and ``key``. None passes."""
        if pose is None:
            return
        problem = start_pose_problem(
            pose, self.peg_xy, self.tool_point_height, self.hole_depth, self.goal_depth, self.name
        )
        if problem is not None:
            raise TaskConfigError(source, key, problem)

    def nominal_pose(self, depth: float = 0.0) -> list[float]:
        """Pose [Px, Py, Pz, Ox, Oy, Oz] with pegs coaxial and tips ``depth`` mm below the top."""
        return [0.0, 0.0, self.hole_depth - depth + self.tool_point_height, 0.0, 0.0, 0.0]

    @classmethod
    def from_schema(cls, s: TaskSchema, name: str, source: str) -> TaskConfig:
        n, st, noise = s.n_pegs, s.start, s.noise
        offsets = s.holes.offsets or [(0.0, 0.0)] * n
        return cls(
            name=s.name or name,
            peg_xy=tuple((float(x), float(y)) for x, y in s.pegs.positions),
            peg_diameter=_each(s.pegs.diameter, n),
            peg_length=_each(s.pegs.length, n),
            hole_diameter=_each(s.holes.diameter, n),
            hole_depth=s.holes.depth,
            chamfer=s.holes.chamfer,
            hole_offsets=tuple((float(x), float(y)) for x, y in offsets),
            tool_point_height=s.tool_point_height,
            stiffness=s.contact.stiffness,
            friction=s.contact.friction,
            sensor_noise_kind=noise.sensor.kind,
            sensor_noise_force=noise.sensor.force,
            sensor_noise_moment=noise.sensor.moment,
            action_noise_translation=noise.action.translation,
            action_noise_rotation=noise.action.rotation,
            force_z_clip=noise.force_z_clip,
            goal_depth=s.episode.goal_depth,
            k_max=s.episode.k_max,
            max_force=s.episode.max_force,
            max_moment=s.episode.max_moment,
            start_mode=st.mode,
            start_xy=st.xy,
            start_depth=st.depth,
            start_angles=st.angles,
            start_min_force=st.min_force,
            start_max_tries=st.max_tries,
            start_pose=st.pose,
            robust_depth=st.robustness.depth,
            robust_rotate_z=st.robustness.rotate_z,
            robust_shift_y=st.robustness.shift_y,
            obs_low=s.bounds.low,
            obs_high=s.bounds.high,
            source=source,
            spec=s,
            start_search=st.search,
            robust_after=st.robustness.after,
            robust_pivot=st.robustness.pivot,
            **_mount_fields(s.contact),
        )


def _mount_fields(c: ContactSchema) -> dict[str, Any]:
    """The :class:`TaskConfig` fields of ``contact.axial_stiffness`` and ``contact.mount``."""
    out: dict[str, Any] = {"axial_stiffness": c.axial_stiffness}
    if c.mount is not None:
        k = c.mount.stiffness
        out["mount_stiffness"] = (k.x, k.y, k.z, k.rx, k.ry, k.rz)
        out["mount_tol"] = (c.mount.tol.force, c.mount.tol.moment)
        out["mount_max_iter"] = c.mount.max_iter
    return out


# ---------------------------------------------------------------------- warnings
def _warn(source: str, key: str, message: str) -> None:
    warnings.warn(f"{source}: {key}: {message}", TaskConfigWarning, stacklevel=4)


def _check_bounds(t: TaskConfig) -> None:
    """One warning if the poses an episode starts from or aims at lie outside the observation
    bounds (the normalised observation saturates at -1 or +1 there, so the policy cannot tell
    those states apart)."""
    top = t.hole_depth + t.tool_point_height  # Pz with the tips at the top face
    xy, az = max(t.start_xy, abs(t.robust_shift_y)), max(t.start_angles[2], abs(t.robust_rotate_z))
    spans = [  # (lowest, highest) reached, and the keys that set them
        [-t.start_xy, t.start_xy, "start.xy"],
        [-xy, xy, "start.xy, start.robustness.shift_y"],
        [
            top - t.goal_depth,
            top - min(t.start_depth[0], t.robust_depth),
            "episode.goal_depth, "
            "start.depth, start.robustness.depth, holes.depth, tool_point_height",
        ],
        [-t.start_angles[0], t.start_angles[0], "start.angles"],
        [-t.start_angles[1], t.start_angles[1], "start.angles"],
        [-az, az, "start.angles, start.robustness.rotate_z"],
    ]
    for i, v in enumerate(t.start_pose or ()):
        spans[i][:2] = [min(spans[i][0], v), max(spans[i][1], v)]
        spans[i][2] += ", start.pose"
    issues = []
    for i, (lo, hi, why) in enumerate(spans):
        if lo < t.obs_low[i]:
            issues.append(f"bounds.low[{i}] = {t.obs_low[i]:g} above {lo:g} (from {why})")
        if hi > t.obs_high[i]:
            issues.append(f"bounds.high[{i}] = {t.obs_high[i]:g} below {hi:g} (from {why})")
    if issues:
        _warn(
            t.source,
            "bounds",
            f"the episodes reach values outside the bounds: {'; '.join(issues)}; the normalised "
            "observation saturates at -1 or +1 there",
        )


def _check_unused(t: TaskConfig) -> None:
    if t.start_pose is not None and t.start_mode != "exact":
        _warn(
            t.source,
            "start.pose",
            f"given, but start.mode is '{t.start_mode}': the pose is used only by a reset that "
            "asks for start 'exact' (set start.mode: exact to start every episode there)",
        )


# ---------------------------------------------------------------------- loading
def plain(node: Any, source: str, error: type[ConfigError]) -> Any:
    """A mapping or a Hydra ``DictConfig`` (interpolations resolved) as plain dicts and lists;
    an interpolation that cannot be resolved raises ``error`` naming its key."""
    if type(node).__module__.startswith("omegaconf"):  # imported only for an OmegaConf node
        from omegaconf import OmegaConf
        from omegaconf.errors import OmegaConfBaseException

        try:
            return OmegaConf.to_container(node, resolve=True)
        except OmegaConfBaseException as exc:
            key = str(getattr(exc, "full_key", "") or "")
            raise error(
                source, key, f"cannot be resolved: {str(exc.msg).splitlines()[0]}"
            ) from None
    if isinstance(node, Mapping):
        return {k: plain(v, source, error) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [plain(v, source, error) for v in node]
    return node


def _override(raw: Any, dotted: str, value: Any, source: str) -> None:
    """Set ``dotted`` in ``raw``; missing sections are created (the schema names them)."""
    node, parts = raw, dotted.split(".")
    for i, part in enumerate(parts[:-1]):
        child = node.get(part) if isinstance(node, dict) else None
        if child is None:
            child = node.setdefault(part, {}) if isinstance(node, dict) else None
        if not isinstance(child, dict):
            where = ".".join(parts[: i + 1])
            raise TaskConfigError(
                source,
                where,
                f"found {describe(child)}; allowed: a mapping (the override '{dotted}' sets a "
                "key inside it)",
            )
        node = child
    node[parts[-1]] = value


def _label(value: Any) -> str:
    return show(value) if isinstance(value, list | tuple | float) else str(value)


def load_task(
    task: str | Path | Mapping[str, Any] | TaskConfig, source: str | None = None, **overrides: Any
) -> TaskConfig:
    """Load a task by name (``conf/task/<name>.yaml``, the user's folders first), path, mapping
    or :class:`TaskConfig`.

    ``source`` labels a mapping in error messages (e.g. the file Hydra composed it from).
    ``overrides`` are dotted key paths with ``__`` or ``.`` separators, e.g.
    ``load_task("dual_peg", **{"start.mode": "robustness"})``; they are validated like the file.
    Raises :class:`TaskConfigError` (a :class:`mddpg.schema.ConfigError`) on any mistake.
    """
    from mddpg.resources import find_file

    if isinstance(task, TaskConfig):
        if not overrides:
            return task
        if task.spec is None:
            raise TaskConfigError(
                task.source, "", "overrides need a task name, path, mapping or a loaded task"
            )
        raw: Any = task.spec.model_dump()
        name, source = task.name, source or task.source
    elif isinstance(task, Mapping):
        source = source or "<mapping>"
        raw = plain(task, source, TaskConfigError)
        name = str(raw.get("name") or source)
    elif isinstance(task, str | Path):
        try:
            path = find_file("task", task, "task")
        except ConfigError as exc:
            raise TaskConfigError(exc.source, exc.key, exc.detail) from None
        name, source = path.stem, str(path)
        try:
            raw = read_yaml(path)
        except ConfigError as exc:
            raise TaskConfigError(exc.source, exc.key, exc.detail) from None
    else:
        raise TaskConfigError(
            source or "load_task",
            "",
            f"found {describe(task)}; allowed: a task name, a YAML path, a mapping or a TaskConfig",
        )
    if raw is None:
        raw = {}
    if overrides:
        given = ", ".join(f"{k.replace('__', '.')}={_label(v)}" for k, v in overrides.items())
        source = f"{source} with overrides {given}"
        if not isinstance(raw, dict):
            raise TaskConfigError(source, "", f"found {describe(raw)}; allowed: a mapping")
        for key, value in overrides.items():
            _override(raw, key.replace("__", "."), value, source)
    try:
        spec = validate(TaskSchema, raw, source)
    except ConfigError as exc:
        raise TaskConfigError(exc.source, exc.key, exc.detail) from None
    config = TaskConfig.from_schema(spec, name, source)
    _check_bounds(config)
    _check_unused(config)
    return config


def check_start_option(task: TaskConfig, start: Any, pose: Any) -> tuple[str, Any]:
    """A reset's ``start`` and ``pose`` options checked: ``(mode, pose or None)``.

    ``pose`` (6 finite numbers) wins over ``start``; ``start`` is a mode of :data:`START_MODES`
    (``None``: the task's ``start.mode``). Raises :class:`EnvArgumentError`.
    """
    where = f"{task.source}: reset options"
    if pose is not None:
        values = pose.tolist() if hasattr(pose, "tolist") else pose  # a numpy array
        if not (
            isinstance(values, list | tuple)
            and len(values) == 6
            and all(is_finite_number(v) for v in values)
        ):
            found = show(values) if isinstance(values, list | tuple) else describe(values)
            raise EnvArgumentError(
                where,
                "pose",
                f"found {found}; allowed: a list of 6 finite numbers [Px, Py, Pz, Ox, Oy, Oz] "
                "(mm, deg)",
            )
        return "exact", [float(v) for v in values]
    mode = task.start_mode if start is None else start
    if mode not in START_MODES:
        raise EnvArgumentError(
            where,
            "start",
            f"found {describe(mode)}; allowed: {' | '.join(START_MODES)}"
            f"{did_you_mean(mode, START_MODES)}",
        )
    if mode == "exact" and task.start_pose is None:
        raise EnvArgumentError(
            where,
            "start",
            "found the text 'exact', but the task has no start.pose; allowed: random | "
            "robustness, or give options={'pose': [Px, Py, Pz, Ox, Oy, Oz]}",
        )
    return mode, (list(task.start_pose) if mode == "exact" else None)
