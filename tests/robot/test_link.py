"""RobotLink over real sockets on 127.0.0.1: handshake, sequence checks, typed errors,
retries, heartbeat, latency. Faults of the virtual robot are in test_faults.py."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest

from mddpg.robot import (
    FrameError,
    LinkClosed,
    LinkConfig,
    LinkError,
    LinkTimeout,
    ProtocolError,
    RobotError,
    RobotLink,
    VersionMismatch,
)
from mddpg.robot import protocol as P
from mddpg.robot.link import worst_case_seconds
from mddpg.schema import ConfigError

from .conftest import FAST, CloseAfter, state_bytes


def free_port() -> int:
    """A port on 127.0.0.1 with nothing listening (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_handshake_gives_the_robots_limits(make_robot, make_link) -> None:
    robot = make_robot(watchdog=7.5, limits={"translation": 0.8, "rotation": 0.25})
    link = make_link(robot.port)
    hello = link.connect()
    assert (hello.name, hello.version, hello.kind) == ("mddpg", 1, "virtual")
    assert (hello.watchdog, hello.max_translation, hello.max_rotation) == (7.5, 0.8, 0.25)
    assert link.server == hello and link.connected
    assert link.stats.connects == 1 and robot.stats.requests["HELLO"] == 1


def test_version_mismatch_is_not_retried(fake_robot, make_link) -> None:
    hello = lambda f: P.encode_reply(P.HelloReply(f.seq, "mddpg", 2, "fake", 10, 1, 0.5))  # noqa: E731
    fake = fake_robot(lambda f, s: None, hello=hello)
    link = make_link(fake.port)
    with pytest.raises(VersionMismatch, match="speaks mddpg 2; this link speaks mddpg 1"):
        link.get()
    assert fake.verbs() == ["HELLO"] and not link.connected


def test_robot_refusing_our_version(fake_robot, make_link) -> None:
    refuse = lambda f: P.encode_reply(P.ErrorReply(f.seq, "VERSION", "this robot speaks mddpg 3"))  # noqa: E731
    fake = fake_robot(lambda f, s: None, hello=refuse)
    with pytest.raises(
        VersionMismatch, match="refused protocol mddpg 1: this robot speaks mddpg 3"
    ):
        make_link(fake.port).connect()


def test_a_server_that_speaks_something_else(fake_robot, make_link) -> None:
    fake = fake_robot(lambda f, s: None, hello=lambda f: b"SSH-2.0-OpenSSH_9.6\r\n")
    link = make_link(fake.port, retries=1)
    with pytest.raises(FrameError, match=r"damaged reply: no checksum .*\(after 1 retries\)"):
        link.connect()
    assert fake.connections == 2  # each handshake on a fresh connection


def test_connection_refused_is_typed_and_fast(make_link) -> None:
    link = make_link(free_port(), retries=2)
    t0 = time.monotonic()
    with pytest.raises(LinkClosed, match="cannot connect to 127.0.0.1") as exc:
        link.ping()
    assert time.monotonic() - t0 < 1.0
    assert isinstance(exc.value.__cause__, OSError)
    assert not isinstance(exc.value, OSError)
    assert link.stats.closed == 3 and link.stats.retries == 2


def test_a_silent_robot_times_out_within_the_bound(fake_robot, make_link) -> None:
    fake = fake_robot(lambda f, s: None)  # answers HELLO, then nothing
    link = make_link(fake.port, timeout=0.1, retries=2)
    t0 = time.monotonic()
    with pytest.raises(LinkTimeout, match=r"GET \d+: no reply .* within 0.1 s \(after 2 retries\)"):
        link.get()
    elapsed = time.monotonic() - t0
    assert 0.3 <= elapsed < 1.0  # 3 attempts of 0.1 s
    assert fake.verbs() == ["HELLO", "GET", "GET", "GET"]
    seqs = [f.seq for f in fake.frames]
    assert len(set(seqs)) == 4  # every resend has a new sequence number
    assert link.stats.timeouts == 3 and not link.connected


def test_a_stale_reply_is_discarded_and_counted(fake_robot, make_link) -> None:
    def respond(frame: P.Frame, session: dict) -> bytes:
        return state_bytes(frame.seq - 1, z=1.0) + state_bytes(frame.seq, z=2.0)

    link = make_link(fake_robot(respond).port)
    state = link.get()
    assert state.pose[2] == 2.0 and state.seq == 2
    assert link.stats.stale_replies == 1 and link.stats.replies == 2  # HELLO and GET


def test_only_wrong_sequence_numbers_time_out(fake_robot, make_link) -> None:
    fake = fake_robot(lambda f, s: state_bytes(f.seq + 7))
    link = make_link(fake.port, timeout=0.1, retries=1)
    with pytest.raises(LinkTimeout):
        link.get()
    assert link.stats.stale_replies == 2


def test_robot_errors_carry_the_code_and_are_not_retried(fake_robot, make_link) -> None:
    fake = fake_robot(lambda f, s: P.encode_reply(P.ErrorReply(f.seq, "UNSUPPORTED", "no RESET")))
    link = make_link(fake.port)
    with pytest.raises(RobotError) as exc:
        link.reset("random", seed=3)
    err = exc.value
    assert (err.code, err.text, err.seq, err.verb) == ("UNSUPPORTED", "no RESET", 2, "RESET")
    assert str(err) == "the robot refused RESET (seq 2): UNSUPPORTED: no RESET"
    assert fake.verbs() == ["HELLO", "RESET"]


def test_an_unexpected_reply_kind_is_a_protocol_error(fake_robot, make_link) -> None:
    link = make_link(fake_robot(lambda f, s: P.encode_reply(P.Pong(f.seq))).port)
    with pytest.raises(ProtocolError, match="GET 2: the robot answered Pong; allowed: StateReply"):
        link.get()


def _damaged_force(data: bytes) -> bytes:
    """A POSE + FORCE reply whose FORCE line is cut short (its checksum is lost)."""
    pose, force, _ = data.split(b"\n")
    return pose + b"\n" + force[:20] + b"\n"


def test_a_damaged_force_line_costs_one_try_not_the_next_reply(fake_robot, make_link) -> None:
    """The POSE waiting for the damaged FORCE is dropped with it: the resend's good reply is
    taken (before: the stale POSE swallowed it and the GET failed after its one retry)."""

    def respond(frame: P.Frame, session: dict) -> bytes:
        session["n"] = session.get("n", 0) + 1
        data = state_bytes(frame.seq, z=4.0)
        return _damaged_force(data) if session["n"] == 1 else data

    link = make_link(fake_robot(respond).port, retries=1)
    assert link.get().pose[2] == 4.0
    assert link.stats.retries == 1 and link.stats.bad_frames == 1


def test_a_pose_without_its_force_does_not_swallow_the_next_reply(fake_robot, make_link) -> None:
    """An earlier request's POSE whose FORCE never came, then our reply: ours is read."""

    def respond(frame: P.Frame, session: dict) -> bytes:
        stale = state_bytes(frame.seq - 1, z=1.0).split(b"\n")[0] + b"\n"
        return stale + state_bytes(frame.seq, z=5.0)

    link = make_link(fake_robot(respond).port, retries=0)
    assert link.get().pose[2] == 5.0
    assert link.stats.stale_replies == 1 and link.stats.retries == 0


def test_an_unknown_line_of_another_request_is_stale(fake_robot, make_link) -> None:
    """A line with an unknown verb and another seq (here 0) is discarded like any stale reply;
    with our seq it is a damaged reply, resent."""

    def respond(frame: P.Frame, session: dict) -> bytes:
        session["n"] = session.get("n", 0) + 1
        own = P.encode_line("EVENT", frame.seq, ["x"]) if session["n"] == 2 else b""
        return P.encode_line("EVENT", 0, ["x"]) + own + state_bytes(frame.seq, z=6.0)

    fake = fake_robot(respond)
    link = make_link(fake.port, retries=1)
    assert link.get().pose[2] == 6.0
    assert link.stats.stale_replies == 1 and link.stats.retries == 0
    assert link.get().pose[2] == 6.0  # our seq, unknown verb: one resend (its reply: stale)
    assert link.stats.retries == 1
    assert fake.verbs() == ["HELLO", "GET", "GET", "GET"]


def test_a_move_answered_with_the_wrong_kind_is_decided_by_the_state(fake_robot, make_link) -> None:
    """A MOVE answered with a PONG (it was executed): the link reads the state to decide,
    and the next MOVE is judged against the pose after it (before: the stale pose before it
    made a lost reply look unexecuted, and the MOVE was sent twice)."""
    moves: list[float] = []

    def respond(frame: P.Frame, session: dict) -> bytes | None:
        z = 160.0 + sum(moves)
        if frame.verb == "GET":
            return state_bytes(frame.seq, z=z)
        if frame.verb == "MOVE":
            moves.append(float(frame.fields[2]))
            if len(moves) == 1:
                return P.encode_reply(P.Pong(frame.seq))  # executed; the wrong reply
            if len(moves) == 2:
                return None  # executed; the reply lost
            return state_bytes(frame.seq, z=160.0 + sum(moves))
        return None

    fake = fake_robot(respond)
    link = make_link(fake.port, move_timeout=0.3)
    assert link.get().pose[2] == 160.0
    first = link.move([0, 0, -1.0, 0, 0, 0])
    assert first.recovered and first.pose[2] == 159.0
    second = link.move([0, 0, 1.0, 0, 0, 0])
    assert second.recovered and second.pose[2] == 160.0
    assert moves == [-1.0, 1.0]  # each executed once
    assert link.stats.moves_lost == 2 and link.stats.moves_resent == 0


def test_a_refused_move_is_not_taken_as_the_pose_before_the_next(fake_robot, make_link) -> None:
    """After any MOVE that did not return its state, the next MOVE reads the pose first."""

    def respond(frame: P.Frame, session: dict) -> bytes | None:
        if frame.verb == "MOVE":
            return P.encode_reply(P.ErrorReply(frame.seq, "LIMIT", "too far"))
        return state_bytes(frame.seq)

    fake = fake_robot(respond)
    link = make_link(fake.port)
    link.get()
    for _ in range(2):
        with pytest.raises(RobotError, match="LIMIT"):
            link.move([0, 0, -5.0, 0, 0, 0])
    assert fake.verbs() == ["HELLO", "GET", "MOVE", "GET", "MOVE"]


def test_the_documented_worst_case_bounds_a_call(fake_robot, make_link) -> None:
    """Every try reconnecting (a slow handshake, then the robot hangs up late): the call ends
    within :func:`worst_case_seconds`, which counts the handshake's reply and the growing
    pauses; the bound the docstring gave before, ``(retries + 1) * (connect_timeout +
    timeout) + retries * retry_delay``, is exceeded here (1.85 s)."""

    def slow_hello(frame: P.Frame) -> bytes:
        time.sleep(0.3)
        return P.encode_reply(P.HelloReply(frame.seq, "mddpg", 1, "fake", 10.0, 1.0, 0.5))

    def close_late(frame: P.Frame, session: dict) -> bytes:
        time.sleep(0.3)
        return CloseAfter(b"")

    fake = fake_robot(close_late, hello=slow_hello)
    settings = {"connect_timeout": 0.05, "timeout": 0.5, "retries": 2, "retry_delay": 0.1}
    link = make_link(fake.port, **settings)
    t0 = time.monotonic()
    with pytest.raises(LinkError):
        link.get()
    elapsed = time.monotonic() - t0
    bound = worst_case_seconds(LinkConfig(**settings))
    assert bound == pytest.approx(3 * (0.05 + 0.5 + 0.5) + 0.1 * 3)
    old_bound = 3 * (0.05 + 0.5) + 2 * 0.1
    assert old_bound < 3 * 0.6 + 0.3 <= elapsed <= bound  # three tries of 0.3 s + 0.3 s


class _SendTimesOut:
    """A socket whose next ``sendall`` times out (as with a full send buffer)."""

    def __init__(self, sock: socket.socket) -> None:
        self._sock = sock

    def sendall(self, data: bytes) -> None:
        raise TimeoutError

    def __getattr__(self, name: str):
        return getattr(self._sock, name)


def test_a_send_that_times_out_drops_the_connection(make_robot, make_link) -> None:
    """Part of the line may be out: the resend goes on a new connection, not after it."""
    robot = make_robot()
    link = make_link(robot.port)
    link.get()
    link._sock = _SendTimesOut(link._sock)
    state = link.get()
    assert np.isfinite(state.pose).all()
    assert link.stats.timeouts == 1 and link.stats.retries == 1 and link.stats.reconnects == 1


def _heartbeats() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "mddpg-robot-heartbeat"]


def test_a_heartbeat_thread_close_did_not_see_end_never_runs_beside_the_next(
    make_robot, make_link, monkeypatch
) -> None:
    """The first heartbeat thread is held (as a descheduled thread) while ``close`` gives up
    its join and a reconnect starts a second: released, the first ends (before: the second's
    start cleared the shared stop event and both ran)."""
    robot = make_robot()
    link = make_link(robot.port, heartbeat=0.05)
    link.get()
    (first,) = _heartbeats()
    gate, held = threading.Event(), threading.Event()
    period = link._heartbeat_period

    def held_period() -> float:
        if threading.current_thread() is first:
            held.set()
            gate.wait(timeout=5)
        return period()

    monkeypatch.setattr(link, "_heartbeat_period", held_period)
    assert held.wait(timeout=5)
    with monkeypatch.context() as m:
        m.setattr(threading.Thread, "join", lambda self, timeout=None: None)
        link.close()  # its join "times out": the first thread is still running
    link.get()  # reconnects: a second heartbeat thread
    gate.set()
    first.join(timeout=2)
    assert not first.is_alive()
    assert len(_heartbeats()) == 1


def test_robot_closing_mid_reply_is_reconnected(fake_robot, make_link) -> None:
    def respond(frame: P.Frame, session: dict) -> bytes:
        if fake.connections == 1:
            return CloseAfter(state_bytes(frame.seq)[:20])  # half a line, then hang up
        return state_bytes(frame.seq, z=3.0)

    fake = fake_robot(respond)
    link = make_link(fake.port)
    assert link.get().pose[2] == 3.0
    assert link.stats.reconnects == 1 and link.stats.closed == 1
    assert fake.verbs() == ["HELLO", "GET", "HELLO", "GET"]


def test_settings_are_validated() -> None:
    with pytest.raises(ConfigError, match="RobotLink: timeout: found the number -1; allowed: a "
                       "number > 0"):  # fmt: skip
        RobotLink("127.0.0.1", 50007, timeout=-1)
    with pytest.raises(ConfigError, match=r"conf/env/robot.yaml: robot.retrys: unknown key.*"
                       r"\(did you mean 'retries'\?\)"):  # fmt: skip
        RobotLink.from_config({"retrys": 3}, "conf/env/robot.yaml", "robot")
    cfg = LinkConfig(port=50010, timeout=0.5)
    assert RobotLink.from_config(cfg).address == ("127.0.0.1", 50010)


def test_every_failure_is_a_link_error() -> None:
    from mddpg.robot import errors

    for name in errors.__all__:
        kind = getattr(errors, name)
        assert issubclass(kind, LinkError), name
        assert not issubclass(kind, OSError | ConfigError), name


def test_state_latency_and_stats(make_robot, make_link) -> None:
    robot = make_robot(latency=0.05)
    link = make_link(robot.port)
    state = link.move([0, 0, -0.06, 0, 0, 0])
    assert state.verb == "MOVE" and not state.recovered
    assert 0.05 <= state.latency < 0.4
    lat = link.stats.latency["MOVE"]
    assert lat.count == 1 and lat.last == state.latency == lat.max
    assert link.stats.latency["GET"].count == 1  # the pose before the first MOVE
    assert link.stats.as_dict()["latency_move_mean"] == state.latency
    assert state.obs.shape == (12,) and not state.pose.flags.writeable


def test_bad_motions_are_refused_before_sending(make_robot, make_link) -> None:
    robot = make_robot()
    link = make_link(robot.port)
    with pytest.raises(ValueError, match="found nan"):
        link.move([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="found 3 numbers"):
        link.move([0, 0, 0])
    with pytest.raises(ValueError, match="found mode 'No Mode'"):
        link.reset("No Mode")
    assert robot.stats.requests["MOVE"] == 0 and robot.stats.requests["RESET"] == 0


def test_limit_is_the_robots_error_and_nothing_moves(make_robot, make_link) -> None:
    robot = make_robot(limits={"translation": 0.5, "rotation": 0.1})
    link = make_link(robot.port)
    before = link.get()
    with pytest.raises(RobotError, match="LIMIT: dz -0.6 mm beyond 0.5 mm") as exc:
        link.move([0, 0, -0.6, 0, 0, 0])
    assert exc.value.code == "LIMIT"
    with pytest.raises(RobotError, match="LIMIT: ay 0.2 deg beyond 0.1 deg"):
        link.move([0, 0, 0, 0, 0.2, 0])
    assert int(robot.sim.steps[0]) == 0
    np.testing.assert_array_equal(link.get().pose, before.pose)


def test_heartbeat_keeps_the_watchdog_quiet(make_robot, make_link) -> None:
    robot = make_robot(watchdog=0.3)
    link = make_link(robot.port, heartbeat=0.05)
    link.connect()
    time.sleep(0.6)
    assert robot.stats.watchdog_stops == 0
    assert link.stats.heartbeats >= 4 and robot.stats.requests["PING"] == link.stats.heartbeats
    link.get()
    assert link.stats.reconnects == 0


def test_heartbeat_is_capped_by_the_watchdog(make_robot, make_link) -> None:
    robot = make_robot(watchdog=0.15)  # a third: a PING every 0.05 s at least
    link = make_link(robot.port, heartbeat=10.0)
    link.connect()
    time.sleep(0.5)
    assert robot.stats.watchdog_stops == 0 and link.stats.heartbeats >= 3


def _hello(watchdog: float, mm: float = 1.0):
    return lambda f: P.encode_reply(P.HelloReply(f.seq, "mddpg", 1, "fake", watchdog, mm, 0.5))


def test_a_tiny_watchdog_does_not_flood_the_robot_with_pings(fake_robot, make_link) -> None:
    """A robot announcing a 1 ms watchdog: a PING every 0.05 s at most (before: every 5 ms)."""
    fake = fake_robot(lambda f, s: P.encode_reply(P.Pong(f.seq)), hello=_hello(0.001))
    link = make_link(fake.port, heartbeat=1.0)
    link.connect()
    time.sleep(0.5)
    assert 3 <= link.stats.heartbeats <= 11


@pytest.mark.parametrize(("watchdog", "mm"), [(-1.0, 1.0), (10.0, 0.0)])
def test_a_handshake_with_impossible_values_is_a_damaged_reply(
    fake_robot, make_link, watchdog: float, mm: float
) -> None:
    fake = fake_robot(lambda f, s: None, hello=_hello(watchdog, mm))
    link = make_link(fake.port, retries=1)
    with pytest.raises(FrameError, match="allowed: a watchdog >= 0 \\(0: none\\) and limits > 0"):
        link.connect()
    assert not link.connected


def test_without_heartbeat_the_watchdog_drops_us_and_we_reconnect(make_robot, make_link) -> None:
    robot = make_robot(watchdog=0.2)
    link = make_link(robot.port, heartbeat=0)
    link.connect()
    time.sleep(0.45)
    assert robot.stats.watchdog_stops == 1 and robot.controller.stops == 1
    state = link.get()  # the first try finds the connection closed: reconnect, handshake
    assert state.finite
    assert link.stats.reconnects == 1 and link.stats.closed == 1


def test_one_outstanding_request_across_threads(make_robot, make_link) -> None:
    robot = make_robot(latency=0.01)
    link = make_link(robot.port, heartbeat=0.01)
    errors: list[BaseException] = []

    def work() -> None:
        try:
            for _ in range(10):
                link.move([0, 0, 0.001, 0, 0, 0])
                link.get()
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=10)
    assert not errors
    assert int(robot.sim.steps[0]) == 30  # every MOVE executed exactly once
    assert link.stats.stale_replies == 0 and link.stats.retries == 0


def test_close_is_idempotent_and_a_closed_link_reconnects(make_robot, make_link) -> None:
    robot = make_robot()
    link = make_link(robot.port, heartbeat=0.05)
    link.get()
    link.close()
    link.close()
    assert not link.connected
    link.get()
    assert link.stats.connects == 2 and robot.stats.connections == 2


def test_fast_defaults_are_what_the_tests_assume() -> None:
    assert LinkConfig(**FAST).retries == 3
