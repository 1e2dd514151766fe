"""Fixtures of the robot tests: a virtual robot and a link with short timeouts, a scripted fake
robot, and a per-test time guard (pytest-timeout is not a dependency).

Every socket here is on 127.0.0.1: the virtual robot refuses any other address and the fake
robot binds 127.0.0.1 explicitly (both asserted).
"""

from __future__ import annotations

import signal
import socket
import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from mddpg.robot import RobotLink, VirtualRobot
from mddpg.robot import protocol as P

GUARD = 30.0  # s: no robot test may run longer (each is designed to take well under 5 s)

# short timeouts: every injected fault resolves in well under a second
FAST = {
    "connect_timeout": 0.5,
    "timeout": 0.25,
    "move_timeout": 0.4,
    "retries": 3,
    "retry_delay": 0.01,
    "heartbeat": 0.0,
}


class TestTimeLimit(BaseException):
    """Raised in a test that runs past :data:`GUARD` (a BaseException: no ``except
    Exception`` or ``except TimeoutError`` in the code under test can swallow it)."""


@pytest.fixture(scope="session", autouse=True)
def _compiled_mount_solver() -> None:
    """Compile (or load from numba's cache) the compliant mount's solver once, before any
    test's time guard starts: the first compile takes ~10-25 s on a loaded machine."""
    from mddpg.envs.compliance import warm_up

    warm_up()


@pytest.fixture(autouse=True)
def _time_guard(request: pytest.FixtureRequest) -> Iterator[None]:
    marker = request.node.get_closest_marker("timeout")  # a longer test says how long
    limit = float(marker.args[0]) if marker is not None else GUARD

    def fire(signum: int, frame: Any) -> None:
        raise TestTimeLimit(f"the test ran longer than {limit:g} s (tests/robot/conftest.py)")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture
def make_robot() -> Iterator[Callable[..., VirtualRobot]]:
    """``make_robot(task="dual_peg", **settings)``: a started virtual robot (latency 0 unless
    given), stopped at teardown; its bind address is checked."""
    robots: list[VirtualRobot] = []

    def make(task: str = "dual_peg", **settings: Any) -> VirtualRobot:
        settings.setdefault("latency", 0.0)
        robot = VirtualRobot(task, **settings).start()
        robots.append(robot)
        assert robot.address[0] == "127.0.0.1"
        return robot

    yield make
    for robot in robots:
        robot.stop()
        assert not robot.stats.errors, robot.stats.errors  # no internal error in any session


@pytest.fixture
def make_link() -> Iterator[Callable[..., RobotLink]]:
    """``make_link(port, **settings)``: a link to 127.0.0.1 with :data:`FAST` timeouts."""
    links: list[RobotLink] = []

    def make(port: int, **settings: Any) -> RobotLink:
        link = RobotLink("127.0.0.1", port, **{**FAST, **settings})
        links.append(link)
        return link

    yield make
    for link in links:
        link.close()


class CloseAfter(bytes):
    """What a :class:`FakeRobot` sends before it closes the connection."""


class FakeRobot:
    """A scripted robot on 127.0.0.1: ``respond(frame, session)`` returns the bytes to send
    for each line received (``None``: nothing; :class:`CloseAfter`: then hang up); by default
    HELLO is answered like the virtual robot. ``frames`` records every line received."""

    def __init__(
        self,
        respond: Callable[[P.Frame, dict], bytes | None],
        hello: Callable[[P.Frame], bytes | None] | None = None,
    ) -> None:
        self.respond = respond
        self.hello = hello or (
            lambda f: P.encode_reply(P.HelloReply(f.seq, "mddpg", 1, "fake", 10.0, 1.0, 0.5))
        )
        self.frames: list[P.Frame] = []
        self.connections = 0
        self._stop = threading.Event()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.bind(("127.0.0.1", 0))
        assert self._sock.getsockname()[0] == "127.0.0.1"
        self._sock.listen(4)
        self._sock.settimeout(0.02)
        self.port = self._sock.getsockname()[1]
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except (TimeoutError, OSError):
                continue
            self.connections += 1
            conn.settimeout(0.02)
            reader = P.FrameReader()
            session: dict = {}
            with conn:
                while not self._stop.is_set():
                    try:
                        data = conn.recv(4096)
                    except TimeoutError:
                        continue
                    except OSError:
                        break
                    if not data:
                        break
                    for item in reader.feed(data):
                        if isinstance(item, P.BadFrame):
                            continue
                        self.frames.append(item)
                        out = self.hello(item) if item.verb == "HELLO" else None
                        if item.verb != "HELLO":
                            out = self.respond(item, session)
                        try:
                            if out:
                                conn.sendall(out)
                        except OSError:
                            break
                        if isinstance(out, CloseAfter):
                            break
                    else:
                        continue
                    break

    def verbs(self) -> list[str]:
        return [f.verb for f in self.frames]

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self._sock.close()


@pytest.fixture
def fake_robot() -> Iterator[Callable[..., FakeRobot]]:
    fakes: list[FakeRobot] = []

    def make(respond: Callable[[P.Frame, dict], bytes | None], **kw: Any) -> FakeRobot:
        fake = FakeRobot(respond, **kw)
        fakes.append(fake)
        return fake

    yield make
    for fake in fakes:
        fake.close()


def state_bytes(seq: int, z: float = 160.0) -> bytes:
    """A POSE + FORCE reply for ``seq``."""
    return P.encode_reply(P.StateReply(seq, (0.0, 0.0, z, 0.0, 0.0, 0.0), (0.0,) * 6))
