"""Task configuration: parsing and validation of ``conf/task/<name>.yaml``.

A task file is plain YAML (Hydra composes it as the config group ``task``). :func:`load_task`
accepts a task name, a path or a mapping and returns a frozen :class:`TaskConfig`. Every mistake
in a file raises :class:`TaskConfigError` (a ``ValueError``) naming the file, the key path, what
was found and what is allowed.

Expected shape (units in brackets)::

    pegs:   {positions: [[x, y], ...] [mm, tool frame], diameter [mm], length [mm]}
    holes:  {diameter [mm], depth [mm], chamfer [mm], offsets: [[dx, dy], ...] | null}
    tool_point_height: [mm]     # O' above the peg tips along the tool axis
    contact: {stiffness [N/mm], friction [-]}
    noise:  {sensor: {kind: additive|multiplicative|none, force [N or -], moment [Nm or -]},
             action: {translation [mm], rotation [deg]}, force_z_clip: [lo, hi] | null}
    episode: {goal_depth [mm], k_max, max_force [N], max_moment [Nm]}
    start:  {mode: random|robustness|exact, xy [mm], depth: [lo, hi] [mm], angles: [ax, ay, az]
             [deg], min_force [N], max_tries, pose: [6] | null,
             robustness: {depth [mm], rotate_z [deg], shift_y [mm]}}
    bounds: {low: [12], high: [12]}   # normalisation of [P, O, F, M]
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = ["TaskConfig", "TaskConfigError", "load_task", "task_dir", "START_MODES"]

START_MODES = ("random", "robustness", "exact")
SENSOR_NOISE_KINDS = ("additive", "multiplicative", "none")


class TaskConfigError(ValueError):
    """A mistake in a task configuration (file, key path, found value, what is allowed)."""


def task_dir() -> Path:
    """``<repo>/conf/task``."""
    import mddpg

    return Path(mddpg.__file__).resolve().parents[1] / "conf" / "task"


@dataclass(frozen=True)
class TaskConfig:
    """Parsed task. Per-peg tuples have one entry per peg (length ``n_pegs``)."""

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

    @property
    def n_pegs(self) -> int:
        return len(self.peg_xy)

    def nominal_pose(self, depth: float = 0.0) -> list[float]:
        """Pose [Px, Py, Pz, Ox, Oy, Oz] with pegs coaxial and tips ``depth`` mm below the top."""
        return [0.0, 0.0, self.hole_depth - depth + self.tool_point_height, 0.0, 0.0, 0.0]


# ------------------------------------------------------------------ validation helpers
class _Ctx:
    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, found: Any, allowed: str) -> None:
        raise TaskConfigError(f"{self.source}: key '{path}': found {found!r}; allowed: {allowed}")

    def keys(self, node: Any, path: str, required: set[str], optional: set[str]) -> None:
        if not isinstance(node, Mapping):
            self.fail(path or "<root>", node, "a mapping")
        allowed = required | optional
        for k in node:
            if k not in allowed:
                hint = difflib.get_close_matches(str(k), sorted(allowed), n=1)
                tip = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise TaskConfigError(
                    f"{self.source}: unknown key '{_join(path, k)}'{tip}; "
                    f"allowed keys: {', '.join(sorted(allowed))}"
                )
        for k in sorted(required):
            if k not in node:
                raise TaskConfigError(f"{self.source}: missing key '{_join(path, k)}'")

    def num(self, v: Any, path: str, lo: float | None = None, lo_open: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            self.fail(path, v, "a number")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            self.fail(path, v, f"a number {'>' if lo_open else '>='} {lo}")
        return v

    def int_(self, v: Any, path: str, lo: int) -> int:
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            self.fail(path, v, f"an integer >= {lo}")
        return int(v)

    def nums(self, v: Any, path: str, n: int | None, lo: float | None = None) -> tuple:
        if not isinstance(v, list | tuple) or (n is not None and len(v) != n):
            self.fail(path, v, f"a list of {n if n is not None else 'some'} numbers")
        return tuple(self.num(x, f"{path}[{i}]", lo) for i, x in enumerate(v))

    def per_peg(self, v: Any, path: str, n: int) -> tuple[float, ...]:
        if isinstance(v, list | tuple):
            return self.nums(v, path, n, lo=0.0)
        x = self.num(v, path, 0.0, lo_open=True)
        return (x,) * n

    def points(self, v: Any, path: str, n: int | None) -> tuple[tuple[float, float], ...]:
        if not isinstance(v, list | tuple) or not v or (n is not None and len(v) != n):
            self.fail(path, v, f"a list of {n if n else 'one or more'} [x, y] pairs (mm)")
        return tuple(self.nums(p, f"{path}[{i}]", 2) for i, p in enumerate(v))


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _parse(raw: Any, ctx: _Ctx, name: str) -> TaskConfig:
    top = {"pegs", "holes", "tool_point_height", "contact", "noise", "episode", "start", "bounds"}
    ctx.keys(raw, "", top, {"name", "description"})
    pegs, holes = raw["pegs"], raw["holes"]
    ctx.keys(pegs, "pegs", {"positions", "diameter", "length"}, set())
    xy = ctx.points(pegs["positions"], "pegs.positions", None)
    n = len(xy)
    ctx.keys(holes, "holes", {"diameter", "depth"}, {"chamfer", "offsets"})
    peg_d = ctx.per_peg(pegs["diameter"], "pegs.diameter", n)
    hole_d = ctx.per_peg(holes["diameter"], "holes.diameter", n)
    for i, (dp, dh) in enumerate(zip(peg_d, hole_d, strict=True)):
        if dp >= dh:
            ctx.fail(f"pegs.diameter[{i}]", dp, f"a peg diameter smaller than its hole's {dh}")
    offsets = holes.get("offsets")
    offsets = ((0.0, 0.0),) * n if offsets is None else ctx.points(offsets, "holes.offsets", n)
    contact = raw["contact"]
    ctx.keys(contact, "contact", {"stiffness", "friction"}, set())
    noise = raw["noise"]
    ctx.keys(noise, "noise", {"sensor", "action"}, {"force_z_clip"})
    sensor, action = noise["sensor"], noise["action"]
    ctx.keys(sensor, "noise.sensor", {"kind", "force", "moment"}, set())
    if sensor["kind"] not in SENSOR_NOISE_KINDS:
        hint = difflib.get_close_matches(str(sensor["kind"]), SENSOR_NOISE_KINDS, n=1)
        tip = f" (did you mean '{hint[0]}'?)" if hint else ""
        ctx.fail("noise.sensor.kind", sensor["kind"], " | ".join(SENSOR_NOISE_KINDS) + tip)
    ctx.keys(action, "noise.action", {"translation", "rotation"}, set())
    clip = noise.get("force_z_clip")
    if clip is not None:
        clip = ctx.nums(clip, "noise.force_z_clip", 2)
        if clip[0] >= clip[1]:
            ctx.fail("noise.force_z_clip", list(clip), "[lo, hi] with lo < hi")
    ep = raw["episode"]
    ctx.keys(ep, "episode", {"goal_depth", "k_max", "max_force", "max_moment"}, set())
    st = raw["start"]
    ctx.keys(
        st,
        "start",
        {"mode", "xy", "depth", "angles", "min_force", "max_tries", "robustness"},
        {"pose"},
    )
    if st["mode"] not in START_MODES:
        hint = difflib.get_close_matches(str(st["mode"]), START_MODES, n=1)
        tip = f" (did you mean '{hint[0]}'?)" if hint else ""
        ctx.fail("start.mode", st["mode"], " | ".join(START_MODES) + tip)
    depth_rng = ctx.nums(st["depth"], "start.depth", 2, lo=0.0)
    if depth_rng[0] > depth_rng[1]:
        ctx.fail("start.depth", list(depth_rng), "[lo, hi] with lo <= hi")
    pose = st.get("pose")
    pose = None if pose is None else ctx.nums(pose, "start.pose", 6)
    if st["mode"] == "exact" and pose is None:
        ctx.fail("start.pose", None, "a list of 6 numbers when start.mode is 'exact'")
    rob = st["robustness"]
    ctx.keys(rob, "start.robustness", {"depth", "rotate_z", "shift_y"}, set())
    bounds = raw["bounds"]
    ctx.keys(bounds, "bounds", {"low", "high"}, set())
    low = ctx.nums(bounds["low"], "bounds.low", 12)
    high = ctx.nums(bounds["high"], "bounds.high", 12)
    for i, (lo, hi) in enumerate(zip(low, high, strict=True)):
        if lo >= hi:
            ctx.fail(f"bounds.high[{i}]", hi, f"a number > bounds.low[{i}] = {lo}")
    hole_depth = ctx.num(holes["depth"], "holes.depth", 0.0, lo_open=True)
    goal = ctx.num(ep["goal_depth"], "episode.goal_depth", 0.0, lo_open=True)
    if goal >= hole_depth:
        ctx.fail("episode.goal_depth", goal, f"a depth below the hole depth {hole_depth}")
    return TaskConfig(
        name=str(raw.get("name", name)),
        peg_xy=xy,
        peg_diameter=peg_d,
        peg_length=ctx.per_peg(pegs["length"], "pegs.length", n),
        hole_diameter=hole_d,
        hole_depth=hole_depth,
        chamfer=ctx.num(holes.get("chamfer", 0.0), "holes.chamfer", 0.0),
        hole_offsets=offsets,
        tool_point_height=ctx.num(raw["tool_point_height"], "tool_point_height"),
        stiffness=ctx.num(contact["stiffness"], "contact.stiffness", 0.0, lo_open=True),
        friction=ctx.num(contact["friction"], "contact.friction", 0.0),
        sensor_noise_kind=sensor["kind"],
        sensor_noise_force=ctx.num(sensor["force"], "noise.sensor.force", 0.0),
        sensor_noise_moment=ctx.num(sensor["moment"], "noise.sensor.moment", 0.0),
        action_noise_translation=ctx.num(action["translation"], "noise.action.translation", 0.0),
        action_noise_rotation=ctx.num(action["rotation"], "noise.action.rotation", 0.0),
        force_z_clip=clip,
        goal_depth=goal,
        k_max=ctx.int_(ep["k_max"], "episode.k_max", 1),
        max_force=ctx.num(ep["max_force"], "episode.max_force", 0.0, lo_open=True),
        max_moment=ctx.num(ep["max_moment"], "episode.max_moment", 0.0, lo_open=True),
        start_mode=st["mode"],
        start_xy=ctx.num(st["xy"], "start.xy", 0.0),
        start_depth=depth_rng,
        start_angles=ctx.nums(st["angles"], "start.angles", 3, lo=0.0),
        start_min_force=ctx.num(st["min_force"], "start.min_force", 0.0),
        start_max_tries=ctx.int_(st["max_tries"], "start.max_tries", 1),
        start_pose=pose,
        robust_depth=ctx.num(rob["depth"], "start.robustness.depth", 0.0),
        robust_rotate_z=ctx.num(rob["rotate_z"], "start.robustness.rotate_z"),
        robust_shift_y=ctx.num(rob["shift_y"], "start.robustness.shift_y"),
        obs_low=low,
        obs_high=high,
    )


def _set_path(raw: dict, dotted: str, value: Any, ctx: _Ctx) -> None:
    node = raw
    parts = dotted.split(".")
    for p in parts[:-1]:
        if not isinstance(node, dict) or p not in node:
            raise TaskConfigError(f"{ctx.source}: override '{dotted}': no key '{p}'")
        node = node[p]
    node[parts[-1]] = value


def find_yaml(name: str | Path, folder: Path, what: str, error: type[Exception]) -> Path:
    """``name`` as a YAML path, or ``<folder>/<name>.yaml``; ``error`` (with the known names and
    the nearest one) if there is no such file."""
    path = Path(name)
    if path.suffix not in (".yaml", ".yml"):
        path = folder / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.yaml"))
        hint = difflib.get_close_matches(str(name), known, n=1)
        tip = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise error(f"{what} '{name}' not found at {path}{tip}; known: {known}")
    return path


def load_task(
    task: str | Path | Mapping[str, Any] | TaskConfig, source: str | None = None, **overrides: Any
) -> TaskConfig:
    """Load a task by name (``conf/task/<name>.yaml``), path or mapping.

    ``source`` labels a mapping in error messages (e.g. the file Hydra composed it from).

    ``overrides`` are dotted key paths with ``__`` or ``.`` separators, e.g.
    ``load_task("dual_peg", **{"start.mode": "robustness"})``; they are validated like the file.
    """
    if isinstance(task, TaskConfig) and not overrides:
        return task
    if isinstance(task, TaskConfig):
        raise TaskConfigError("overrides need a task name, path or mapping, not a TaskConfig")
    if isinstance(task, Mapping):
        raw, name = _to_plain(task), str(task.get("name", "<mapping>"))
        source = source or "<mapping>"
    else:
        path = find_yaml(task, task_dir(), "task", TaskConfigError)
        raw = yaml.safe_load(path.read_text()) or {}
        name, source = path.stem, str(path)
    ctx = _Ctx(source)
    for k, v in overrides.items():
        _set_path(raw, k.replace("__", "."), v, ctx)
    return _parse(raw, ctx, name)


def _to_plain(node: Any) -> Any:
    try:  # OmegaConf DictConfig from Hydra
        from omegaconf import DictConfig, ListConfig, OmegaConf

        if isinstance(node, DictConfig | ListConfig):
            return OmegaConf.to_container(node, resolve=True)
    except ImportError:  # pragma: no cover
        pass
    if isinstance(node, Mapping):
        return {k: _to_plain(v) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [_to_plain(v) for v in node]
    return node
