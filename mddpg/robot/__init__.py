"""Training on a robot: the line protocol, the PC-side link, the virtual robot controller.

* :mod:`mddpg.robot.protocol`: the ASCII line protocol (docs/robot_protocol.md), sans-IO;
* :mod:`mddpg.robot.link`: :class:`RobotLink`, the PC side (timeouts, retries, reconnect,
  heartbeat, sequence checks; every failure a :class:`LinkError`);
* :mod:`mddpg.robot.virtual`: :class:`VirtualRobot`, the same protocol on 127.0.0.1 over the
  simulator, with fault injection (``mddpg-virtual-robot``, :mod:`mddpg.robot.app`);
* ``rapid/MddpgServer.mod``: the server for an ABB controller (not tested on hardware).
"""

from mddpg.robot.errors import (
    FrameError,
    LinkClosed,
    LinkError,
    LinkTimeout,
    MoveUncertain,
    ProtocolError,
    RobotError,
    SensorFault,
    VersionMismatch,
)
from mddpg.robot.link import LinkConfig, LinkStats, RobotLink, State
from mddpg.robot.virtual import FaultsConfig, VirtualRobot, VirtualRobotSettings

__all__ = [
    "FaultsConfig",
    "FrameError",
    "LinkClosed",
    "LinkConfig",
    "LinkError",
    "LinkStats",
    "LinkTimeout",
    "MoveUncertain",
    "ProtocolError",
    "RobotError",
    "RobotLink",
    "SensorFault",
    "State",
    "VersionMismatch",
    "VirtualRobot",
    "VirtualRobotSettings",
    "rapid_module",
]


def rapid_module() -> str:
    """The path of the shipped RAPID server module ``MddpgServer.mod``."""
    from importlib.resources import files

    return str(files("mddpg.robot") / "rapid" / "MddpgServer.mod")
