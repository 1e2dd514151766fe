"""Every failure of the robot link, as one hierarchy the training loop can catch.

::

    LinkError                  base: catch this to handle any link fault
    +-- LinkTimeout            no complete reply (or no connection) within the timeout
    +-- LinkClosed             the connection is refused, reset or closed by the robot
    +-- ProtocolError          a reply that breaks the protocol (wrong verb, bad handshake, ...)
    |   +-- FrameError         a damaged line: checksum, cut short, too long, garbage bytes
    |   +-- VersionMismatch    the robot speaks another protocol version
    +-- RobotError             the robot answered ``ERR <seq> <code> <text>`` (``.code``)
    +-- MoveUncertain          a MOVE's reply was lost and the state read afterwards cannot tell
    |                          whether the motion was executed (``.state``, ``.motion``)
    +-- SensorFault            a reply with a non-finite reading (``.state``: what was read)

No socket error (``OSError``, ``socket.timeout``) reaches the caller of :mod:`mddpg.robot.link`:
each becomes one of these, with the original as ``__cause__``. These are runtime faults, not
config mistakes: none is a :class:`mddpg.schema.ConfigError`.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "FrameError",
    "LinkClosed",
    "LinkError",
    "LinkTimeout",
    "MoveUncertain",
    "ProtocolError",
    "RobotError",
    "SensorFault",
    "VersionMismatch",
]


class LinkError(RuntimeError):
    """Any failure of the link to the robot (base class)."""


class LinkTimeout(LinkError):
    """No complete reply within ``timeout`` seconds (after the retries allowed), or no
    connection within the connect timeout."""

    def __init__(self, message: str, timeout: float | None = None) -> None:
        self.timeout = timeout
        super().__init__(message)


class LinkClosed(LinkError):
    """The connection was refused, reset or closed by the other side."""


class ProtocolError(LinkError):
    """A reply that breaks the protocol (docs/robot_protocol.md)."""


class FrameError(ProtocolError):
    """A damaged line: bad checksum, cut short, over-long, non-ASCII or malformed bytes.
    ``seq`` is the sequence number the damaged reply carried, when it could be read."""

    def __init__(self, message: str, seq: int | None = None) -> None:
        self.seq = seq
        self.unread = False  # the frame that revealed the damage is still to be read
        super().__init__(message)


class VersionMismatch(ProtocolError):
    """The handshake found another protocol name or version than ours."""


class RobotError(LinkError):
    """The robot refused a request: ``ERR <seq> <code> <text>``.

    ``code`` is one of :data:`mddpg.robot.protocol.ERROR_CODES` (``LIMIT``, ``MOTION``,
    ``UNSUPPORTED``, ...), ``text`` the robot's explanation, ``seq`` the request's number.
    """

    def __init__(self, code: str, text: str, seq: int | None = None, verb: str = "") -> None:
        self.code = code
        self.text = text
        self.seq = seq
        self.verb = verb
        what = f"{verb} (seq {seq})" if verb else f"seq {seq}"
        super().__init__(f"the robot refused {what}: {code}: {text}")


class MoveUncertain(LinkError):
    """A MOVE whose reply was lost, where the state read afterwards matches neither "executed"
    nor "not executed" within the link's tolerance. ``state`` is that state (a
    :class:`mddpg.robot.link.State`), ``motion`` the MOVE's motion (6,)."""

    def __init__(self, message: str, state: Any, motion: Any) -> None:
        self.state = state
        self.motion = motion
        super().__init__(message)


class SensorFault(LinkError):
    """A reply whose pose or force/moment holds a non-finite number (``nan``). The request
    itself succeeded (a MOVE was executed): ``state`` holds everything that was read."""

    def __init__(self, message: str, state: Any) -> None:
        self.state = state
        super().__init__(message)
