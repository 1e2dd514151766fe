"""The ``env`` group (``conf/env/sim.yaml``, ``conf/env/robot.yaml``) and the ``robot`` block.

``env.kind: sim`` trains in the simulator (the default); ``env.kind: robot`` builds a
:class:`mddpg.robot.env.RobotEnv` over a :class:`mddpg.robot.link.RobotLink` from ``robot``:
the link's settings (:class:`mddpg.robot.link.LinkConfig`: host, port, timeouts, retries,
heartbeat), the episode start (``search`` or ``robustness``) and ``safety``
(:class:`mddpg.robot.safety.SafetyConfig`; ``max_force``/``max_moment`` null: the task's
episode limits).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Literal

from pydantic import Field

from mddpg.robot.link import LinkConfig
from mddpg.robot.safety import Axes6, SafetyConfig, Workspace
from mddpg.schema import Bool, Num, Schema, validate

__all__ = ["EnvGroup", "RobotSchema", "env_factory"]


class EnvGroup(Schema):
    """``env``: where the episodes run."""

    kind: Literal["sim", "robot"]


class RobotSafetySchema(Schema):
    """``robot.safety``: :class:`SafetyConfig` with the limits defaulting to the task's."""

    max_force: Num | None = Field(None, gt=0)
    max_moment: Num | None = Field(None, gt=0)
    step_limit: Axes6
    workspace: Workspace
    stiffness: Axes6
    adapt_stiffness: Bool = True
    adapt_min_motion: Num = Field(0.005, gt=0)
    predict_margin: Num = Field(1.0, gt=0, le=1.0)
    retreat: Num = Field(ge=0)
    workspace_tolerance: tuple[Num, Num] = (0.03, 0.01)


class RobotSchema(LinkConfig):
    """``robot``: the link's settings plus ``start`` and ``safety``."""

    start: Literal["search", "robustness"] = "search"
    safety: RobotSafetySchema


def safety_config(robot: RobotSchema, task: Any, source: str) -> SafetyConfig:
    """The safety layer's settings, the task's limits filling the nulls."""
    s = robot.safety.model_dump()
    s["max_force"] = s["max_force"] if s["max_force"] is not None else task.max_force
    s["max_moment"] = s["max_moment"] if s["max_moment"] is not None else task.max_moment
    return validate(SafetyConfig, s, source, "robot.safety")


def check_step_limits(
    safety: SafetyConfig, table: Any, source: str, table_source: str | None = None
) -> None:
    """The safety layer's per-step clamp must not be tighter than the controller's: it would
    clamp away the policy's revision (the agent could not learn to move faster). ``table``: the
    :class:`~mddpg.control.table.ControllerTable` (None: nothing to check)."""
    from mddpg.schema import ConfigError

    if table is None:
        return
    ours = safety.step_limit.array()
    theirs = [table.step_translation] * 3 + [table.step_rotation] * 3
    for axis, a, b in zip(("x", "y", "z", "rx", "ry", "rz"), ours, theirs, strict=True):
        if a < b - 1e-12:
            unit = "mm" if axis in ("x", "y", "z") else "deg"
            where = f"{table_source}: " if table_source else ""
            robot_table = "paper_robot.yaml" in str(table_source)
            hint = "" if robot_table else (
                ", or a controller table whose step_limit is within it (rules/controller@"
                "controller=paper_robot, as exp=robot_task sets)"
            )  # fmt: skip
            raise ConfigError(
                source,
                f"robot.safety.step_limit.{axis}",
                f"found {a:g} {unit}, less than the controller's step_limit ({where}"
                f"{b:g} {unit}): the revision of the P controller would be clamped away; "
                f"allowed: a number >= {b:g}{hint}",
            )


def check_robot(cfg: Mapping[str, Any], source: str) -> RobotSchema | None:
    """The checked ``robot`` block when ``env.kind`` is robot (None for the simulator)."""
    env = validate(EnvGroup, dict(cfg.get("env") or {"kind": "sim"}), source, "env")
    if env.kind == "sim":
        return None
    return validate(RobotSchema, dict(cfg.get("robot") or {}), source, "robot")


def env_factory(cfg: Mapping[str, Any], source: str) -> Callable[..., Any] | None:
    """``build(..., env=...)``'s factory ``(task, action_map, reward) -> RobotEnv`` for
    ``env.kind: robot``; None for the simulator."""
    robot = check_robot(cfg, source)
    if robot is None:
        return None

    def make(task: Any, action_map: Any, reward: Any) -> Any:
        from mddpg.robot.env import RobotEnv
        from mddpg.robot.link import RobotLink
        from mddpg.robot.safety import SafetyLayer

        link_keys = set(LinkConfig.model_fields)
        link = RobotLink.from_config(
            {k: v for k, v in robot.model_dump().items() if k in link_keys}, source, "robot"
        )
        safety = SafetyLayer(safety_config(robot, task, source))
        check_step_limits(safety.cfg, getattr(action_map, "table", None), source)
        return RobotEnv(task, action_map, reward, link, safety, robot.start)

    return make
