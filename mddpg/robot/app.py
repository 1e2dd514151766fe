"""``mddpg-virtual-robot``: serve the robot protocol on 127.0.0.1 over the simulator.

    mddpg-virtual-robot                                   # dual_peg, port 50007, 1.1 s per step
    mddpg-virtual-robot task=dual_peg_robot port=50010 latency=0
    mddpg-virtual-robot latency=1.1 time_scale=0.01       # the paper's step time, 100x faster
    mddpg-virtual-robot faults.drop_reply.p=0.05 faults.delay.at=[3] faults.delay.seconds=5

Listens on 127.0.0.1 only (``host`` cannot be changed) until Ctrl-C (or ``duration`` seconds).
The first line on stdout names the address; ``port=0`` picks a free port.
"""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig
from pydantic import Field

from mddpg.cli import hydra_app
from mddpg.config import app_source, group_source, to_plain
from mddpg.robot.protocol import PROTOCOL, VERSION
from mddpg.robot.virtual import VirtualRobot, VirtualRobotSettings
from mddpg.schema import Bool, ConfigError, Num, validate

__all__ = ["VirtualRobotAppSchema", "main", "run"]


class VirtualRobotAppSchema(VirtualRobotSettings):
    """The composed config of ``mddpg-virtual-robot`` (``conf/virtual_robot.yaml``): the
    :class:`VirtualRobotSettings`, the ``task`` group, ``duration`` (s, null: until Ctrl-C)
    and ``log_requests`` (one line per request and reply on stdout)."""

    task: dict[str, Any]
    duration: Num | None = Field(None, gt=0)
    log_requests: Bool = False


def run(plain: dict[str, Any], source: str, task_source: str) -> None:
    """Check the composed config, then serve (blocking)."""
    from mddpg.envs import load_task

    app = validate(VirtualRobotAppSchema, plain, source)
    task = load_task(plain["task"], source=task_source)
    fields = set(VirtualRobotSettings.model_fields)
    settings = VirtualRobotSettings(**{k: getattr(app, k) for k in fields})
    echo = (lambda line: print(line, flush=True)) if app.log_requests else None
    robot = VirtualRobot(task, settings=settings, source=source, echo=echo).listen()
    host, port = robot.address
    faults = ", ".join(settings.faults.active()) or "none"
    print(
        f"virtual robot on {host}:{port} (protocol {PROTOCOL} {VERSION}): task {task.name}, "
        f"latency {settings.latency:g} s x time_scale {settings.time_scale:g}, watchdog "
        f"{settings.watchdog:g} s, faults: {faults}; Ctrl-C to stop",
        flush=True,
    )
    robot.serve(app.duration)
    print(f"virtual robot stopped: {robot.stats.connections} connection(s), "
          f"{sum(robot.stats.requests.values())} request(s)", flush=True)  # fmt: skip


@hydra_app("virtual_robot", schema=VirtualRobotAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-virtual-robot``."""
    try:
        run(to_plain(cfg), app_source("virtual_robot"), group_source("task"))
    except ConfigError as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
