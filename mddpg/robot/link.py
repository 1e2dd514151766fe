"""``RobotLink``: the PC side of the robot protocol (docs/robot_protocol.md) over TCP.

One request is outstanding at a time (a lock; the heartbeat thread takes it too). Every
receive, send and connect has a timeout; every failure is a typed
:class:`mddpg.robot.errors.LinkError`, never a hang or a bare socket error:

* PING, GET, STOP, HOME, RESET and the handshake are resent with a new sequence number, at
  most ``retries`` times, after a timeout (on the same connection), a damaged reply (same
  connection) or a closed connection (after reconnecting and a new handshake);
* a MOVE is never resent blindly: when its reply is lost (timeout or closed: reconnect first;
  damaged: same connection) the link reads the state (GET, with the retries above) and
  compares the pose with the pose before the MOVE: moved by the motion (within
  ``move_tolerance``) -> the MOVE was executed, its state is returned (``recovered=True``);
  not moved -> resent once (``resend_unexecuted``); anything else -> :class:`MoveUncertain`;
* a reply with another sequence number is stale (the answer to an earlier, timed-out
  request): it is discarded and counted (``stats.stale_replies``);
* when idle for ``heartbeat`` seconds (at most a third of the robot's watchdog) a background
  thread sends PING, so the robot's watchdog stays quiet between episodes;
* each request's round trip is measured (``State.latency``, ``stats.latency``).

Worst case of one call: each of its ``retries + 1`` tries may reconnect first (up to
``connect_timeout`` for the TCP connect and ``timeout`` for the handshake's reply) and then
waits up to ``timeout`` for the reply (``move_timeout`` for MOVE, HOME, RESET), so at most
``(retries + 1) * (connect_timeout + 2 * timeout)``, plus the pauses before the tries that
follow a closed connection, ``retry_delay * k`` before the k-th retry (at most ``retry_delay *
retries * (retries + 1) / 2``). A MOVE whose reply is lost adds one GET with its retries
(:func:`worst_case_seconds`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import socket
import threading
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from pydantic import Field

from mddpg.robot import protocol as P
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
from mddpg.schema import Bool, Int, Num, Schema, validate

__all__ = ["LatencyStats", "LinkConfig", "LinkStats", "RobotLink", "State", "worst_case_seconds"]

log = logging.getLogger("mddpg.robot.link")


class LinkConfig(Schema):
    """Settings of :class:`RobotLink` (e.g. a ``robot:`` block of a config; seconds, mm, deg).

    ``timeout``: reply of HELLO, PING, GET, STOP; ``move_timeout``: reply of MOVE, HOME,
    RESET (the motion included); ``retries``: resends of an idempotent request;
    ``heartbeat``: idle seconds before a PING (0: off); ``move_tolerance``: ``[mm, deg]`` per
    axis when deciding whether a MOVE whose reply was lost was executed.
    """

    host: str = "127.0.0.1"
    port: Int = Field(50007, ge=1, le=65535)
    connect_timeout: Num = Field(2.0, gt=0)
    timeout: Num = Field(2.0, gt=0)
    move_timeout: Num = Field(10.0, gt=0)
    retries: Int = Field(2, ge=0, le=20)
    retry_delay: Num = Field(0.1, ge=0)
    heartbeat: Num = Field(1.0, ge=0)
    move_tolerance: tuple[Num, Num] = (0.03, 0.01)
    resend_unexecuted: Bool = True


@dataclass(frozen=True)
class State:
    """What the robot read: ``pose`` (6,) ``[Px, Py, Pz (mm), Ox, Oy, Oz (deg)]`` and ``fm``
    (6,) ``[Fx, Fy, Fz (N), Mx, My, Mz (Nm)]`` in the base frame, the ``seq`` of the reply,
    the request's round trip ``latency`` (s), the request's ``verb``, and ``recovered``: a
    MOVE whose reply was lost, rebuilt from the GET that followed."""

    pose: np.ndarray
    fm: np.ndarray
    seq: int
    latency: float
    verb: str = "GET"
    recovered: bool = False

    @property
    def obs(self) -> np.ndarray:
        """The paper's observation (12,) ``[P, O, F, M]``."""
        return np.concatenate([self.pose, self.fm])

    @property
    def finite(self) -> bool:
        return bool(np.isfinite(self.pose).all() and np.isfinite(self.fm).all())


@dataclass
class LatencyStats:
    """Round trips of one verb (s)."""

    count: int = 0
    total: float = 0.0
    max: float = 0.0
    last: float = math.nan

    @property
    def mean(self) -> float:
        return self.total / self.count if self.count else math.nan

    def add(self, seconds: float) -> None:
        self.count += 1
        self.total += seconds
        self.max = max(self.max, seconds)
        self.last = seconds


@dataclass
class LinkStats:
    """Counters of a :class:`RobotLink` (read them any time; :meth:`as_dict` for logs)."""

    requests: int = 0  # request lines sent (resends and heartbeats included)
    replies: int = 0  # replies matched to their request
    retries: int = 0  # resends of an idempotent request
    connects: int = 0  # handshakes completed
    reconnects: int = 0  # handshakes after the first
    timeouts: int = 0
    closed: int = 0  # connections found closed or refused
    stale_replies: int = 0  # replies with another request's seq (discarded)
    bad_frames: int = 0  # damaged lines received (discarded)
    robot_frame_errors: int = 0  # ERR 0 FRAME: the robot could not read our line
    heartbeats: int = 0
    heartbeat_failures: int = 0
    moves_lost: int = 0  # MOVE replies lost (then decided by a GET)
    moves_recovered: int = 0  # ... found executed
    moves_resent: int = 0  # ... found not executed and sent again
    latency: dict[str, LatencyStats] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {k: v for k, v in vars(self).items() if k != "latency"}
        for verb, lat in self.latency.items():
            out[f"latency_{verb.lower()}_mean"] = lat.mean
            out[f"latency_{verb.lower()}_max"] = lat.max
        return out


MIN_HEARTBEAT = 0.05
"""s: the shortest heartbeat period, whatever watchdog a robot announces."""


def worst_case_seconds(cfg: LinkConfig, verb: str = "GET") -> float:
    """The longest one call of an idempotent ``verb`` (PING, GET, STOP, HOME, RESET) can take
    before it returns or raises (s; see the module docstring): every try reconnecting, every
    reply waited for to its timeout, every pause taken."""
    reply = cfg.move_timeout if verb in P.MOTION_VERBS else cfg.timeout
    tries = cfg.retries + 1
    pauses = cfg.retry_delay * cfg.retries * (cfg.retries + 1) / 2
    return tries * (cfg.connect_timeout + cfg.timeout + reply) + pauses


def _tolerance(tol: Sequence[float]) -> np.ndarray:
    return np.array([tol[0]] * 3 + [tol[1]] * 3, dtype=float)


class RobotLink:
    """A connection to a robot (the RAPID server or the virtual robot).

    ``with RobotLink("127.0.0.1", 50007, timeout=1.0) as link: state = link.move([0, 0,
    -0.06, 0, 0, 0])``. Keyword arguments are the fields of :class:`LinkConfig` (validated:
    a wrong one raises :class:`mddpg.schema.ConfigError`). Connecting is lazy: the first
    request connects; :meth:`connect` does it eagerly and returns the robot's handshake.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 50007, **settings: Any) -> None:
        cfg = validate(LinkConfig, {"host": host, "port": port, **settings}, "RobotLink")
        self._init(cfg)

    @classmethod
    def from_config(
        cls, cfg: LinkConfig | Mapping[str, Any], source: str = "robot", prefix: str = ""
    ) -> RobotLink:
        """A link from a :class:`LinkConfig` or a mapping of its fields (a config block whose
        mistakes are reported as ``<source>: <prefix>.<key>: ...``)."""
        link = cls.__new__(cls)
        link._init(validate(LinkConfig, cfg, source, prefix))
        return link

    def _init(self, cfg: LinkConfig) -> None:
        self.config = cfg
        self.stats = LinkStats()
        self.server: P.HelloReply | None = None  # the robot's handshake (after a connect)
        self.last_state: State | None = None  # the last state read on this connection
        self.last_heartbeat_error: LinkError | None = None
        self._tol = _tolerance(cfg.move_tolerance)
        self._sock: socket.socket | None = None
        self._reader = P.FrameReader()
        self._assembler = P.ReplyAssembler()
        self._items: deque[P.Frame | P.BadFrame] = deque()
        self._seq = 0
        self._lock = threading.Lock()
        self._last_io = time.monotonic()
        self._hb_stop = threading.Event()
        self._hb_thread: threading.Thread | None = None

    # ------------------------------------------------------------------ public
    @property
    def address(self) -> tuple[str, int]:
        return self.config.host, self.config.port

    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> P.HelloReply:
        """Connect and shake hands now (with the retries); the robot's :class:`HelloReply`."""
        with self._lock:
            self._retrying("HELLO", lambda: None)
        assert self.server is not None
        return self.server

    def close(self) -> None:
        """Stop the heartbeat and close the connection (idempotent)."""
        self._hb_stop.set()
        thread, self._hb_thread = self._hb_thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=max(1.0, 2 * self.config.timeout))
        with self._lock:
            self._drop()

    def __enter__(self) -> RobotLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def ping(self) -> float:
        """Round trip (s) of one PING."""
        reply, latency = self._call("PING")
        self._expect(reply, P.Pong, "PING")
        return latency

    def get(self) -> State:
        """The current pose and force/moment. :class:`SensorFault` if a value is ``nan``."""
        with self._lock:
            return self._get_locked(check=True)

    def move(self, motion: Sequence[float]) -> State:
        """Move by ``motion`` (6,) ``[dx, dy, dz (mm), ax, ay, az (deg)]`` in the base frame;
        the state after the motion. The numbers are rounded to the wire's decimals
        (:func:`mddpg.robot.protocol.quantize_motion`; ``ValueError`` for NaN, inf or a
        wrong length). :class:`RobotError` (code ``LIMIT``) beyond the robot's per-step
        limits; :class:`MoveUncertain` if a lost reply cannot be decided."""
        q = P.quantize_motion(motion)
        with self._lock:
            before = self.last_state if self._sock is not None else None
            if before is None or not np.isfinite(before.pose).all():
                before = self._get_locked(check=False)
            resends = 1 if self.config.resend_unexecuted else 0
            return self._move_locked(q, before, resends)

    def stop(self) -> None:
        """Stop the robot (it holds its pose until the next motion request)."""
        reply, _ = self._call("STOP")
        self._expect(reply, P.Stopped, "STOP")

    def home(self) -> State:
        """Go to the robot's home (approach) pose and read the state there."""
        return self._state_call("HOME")

    def reset(self, mode: str = "random", seed: int | None = None) -> State:
        """Virtual robot only: put the simulator at a start of ``mode`` (a task start mode:
        random, robustness, search, exact) drawn with ``seed``. A real robot answers
        :class:`RobotError` with code ``UNSUPPORTED``."""
        P.encode_request(P.Request("RESET", 1, (mode, seed)))  # ValueError before sending
        return self._state_call("RESET", (mode, seed))

    # ------------------------------------------------------------------ requests
    def _state_call(self, verb: str, args: tuple = ()) -> State:
        with self._lock:
            reply, latency = self._retrying(verb, lambda: self._exchange(verb, args))
            return self._state(reply, latency, verb, check=True)

    def _call(self, verb: str, args: tuple = ()) -> tuple[P.Reply, float]:
        with self._lock:
            return self._retrying(verb, lambda: self._exchange(verb, args))

    def _get_locked(self, check: bool) -> State:
        reply, latency = self._retrying("GET", lambda: self._exchange("GET"))
        return self._state(reply, latency, "GET", check)

    def _state(self, reply: P.Reply, latency: float, verb: str, check: bool) -> State:
        self._expect(reply, P.StateReply, verb)
        assert isinstance(reply, P.StateReply)
        state = State(_frozen(reply.pose), _frozen(reply.fm), reply.seq, latency, verb)
        self.last_state = state
        if check and not state.finite:
            raise SensorFault(f"{verb} {reply.seq}: a reading is not finite: {_show(state)}", state)
        return state

    def _expect(self, reply: P.Reply, kind: type, verb: str) -> None:
        if isinstance(reply, P.ErrorReply):
            raise RobotError(reply.code, reply.text, reply.seq, verb)
        if not isinstance(reply, kind):
            raise ProtocolError(
                f"{verb} {reply.seq}: the robot answered {type(reply).__name__}; "
                f"allowed: {kind.__name__}"
            )

    def _retrying(self, verb: str, attempt: Any) -> Any:
        """Connect if needed and run ``attempt``; resend on a timeout, a damaged reply or a
        closed connection, at most ``retries`` times. Raises the last typed error."""
        tries = 0
        while True:
            try:
                if self._sock is None:
                    self._open()
                return attempt()
            except (VersionMismatch, RobotError):
                raise
            except (LinkTimeout, LinkClosed, FrameError) as exc:
                if tries >= self.config.retries:
                    self._drop()
                    if tries:
                        exc.args = (f"{exc.args[0]} (after {tries} retries)",)
                    raise
                tries += 1
                self.stats.retries += 1
                log.warning("%s: %s; retry %d of %d", verb, exc, tries, self.config.retries)
                if isinstance(exc, LinkClosed) and self.config.retry_delay:
                    time.sleep(self.config.retry_delay * tries)

    def _move_locked(self, q: tuple[float, ...], before: State, resends: int) -> State:
        if self._sock is None:  # (rare: a GET just succeeded) nothing is sent yet
            self._retrying("HELLO", lambda: None)
        t0 = time.monotonic()
        self.last_state = None  # until this MOVE's state is known (never a stale "before")
        try:
            reply, latency = self._exchange("MOVE", q)
            if not isinstance(reply, (P.StateReply, P.ErrorReply)):
                raise ProtocolError(
                    f"MOVE {reply.seq}: the robot answered {type(reply).__name__}; allowed: "
                    "StateReply"
                )
        except (LinkTimeout, LinkClosed, ProtocolError) as exc:
            # the reply is lost, damaged or of the wrong kind: whether the robot moved is
            # decided by the state it reports (never by resending blindly)
            self.stats.moves_lost += 1
            if isinstance(exc, (LinkTimeout, LinkClosed)):
                self._drop()  # the robot may still be moving: a new connection waits for it
            log.warning("MOVE: %s; reading the state to decide", exc)
            return self._recover_move(q, before, t0, exc, resends)
        return self._state(reply, latency, "MOVE", check=True)

    def _recover_move(
        self, q: tuple[float, ...], before: State, t0: float, cause: LinkError, resends: int
    ) -> State:
        after = self._get_locked(check=False)
        motion = np.array(q)
        done = float(np.max(np.abs(after.pose - (before.pose + motion)) / self._tol))
        still = float(np.max(np.abs(after.pose - before.pose) / self._tol))
        if done <= 1.0 < still:
            self.stats.moves_recovered += 1
            state = replace(after, latency=time.monotonic() - t0, verb="MOVE", recovered=True)
            self.last_state = state
            if not state.finite:
                raise SensorFault(
                    f"MOVE (recovered): a reading is not finite: {_show(state)}", state
                )
            return state
        if still <= 1.0 < done:
            if resends > 0:
                self.stats.moves_resent += 1
                log.warning("MOVE was not executed (pose unchanged): sending it again")
                return self._move_locked(q, after, resends - 1)
            err = type(cause)(f"{cause}; the pose read afterwards shows it was not executed")
            raise err from cause
        raise MoveUncertain(
            f"MOVE {list(q)}: reply lost ({cause}); the pose moved from {_show_pose(before)} to "
            f"{_show_pose(after)}, neither the motion nor no motion within move_tolerance = "
            f"{list(self.config.move_tolerance)} (mm, deg)",
            after,
            motion,
        ) from cause

    # ------------------------------------------------------------------ wire
    def _next_seq(self) -> int:
        self._seq = P.next_seq(self._seq)
        return self._seq

    def _open(self) -> None:
        """One TCP connect and handshake; the connection is dropped on any failure."""
        host, port = self.address
        try:
            sock = socket.create_connection((host, port), timeout=self.config.connect_timeout)
        except TimeoutError as exc:
            self.stats.timeouts += 1
            raise LinkTimeout(
                f"no connection to {host}:{port} within {self.config.connect_timeout:g} s",
                self.config.connect_timeout,
            ) from exc
        except OSError as exc:
            self.stats.closed += 1
            raise LinkClosed(f"cannot connect to {host}:{port}: {exc.strerror or exc}") from exc
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self._reader.reset()
        self._assembler.reset()
        self._items.clear()
        self.last_state = None
        try:
            reply, _ = self._exchange("HELLO", (P.PROTOCOL, P.VERSION))
            if isinstance(reply, P.ErrorReply):
                if reply.code == "VERSION":
                    raise VersionMismatch(
                        f"{host}:{port} refused protocol {P.PROTOCOL} {P.VERSION}: {reply.text}"
                    )
                raise RobotError(reply.code, reply.text, reply.seq, "HELLO")
            if not isinstance(reply, P.HelloReply):
                raise ProtocolError(f"{host}:{port} answered HELLO with {type(reply).__name__}")
            if (reply.name, reply.version) != (P.PROTOCOL, P.VERSION):
                raise VersionMismatch(
                    f"{host}:{port} speaks {reply.name} {reply.version}; this link speaks "
                    f"{P.PROTOCOL} {P.VERSION}"
                )
        except BaseException:
            self._drop()
            raise
        self.server = reply
        self.stats.connects += 1
        if self.stats.connects > 1:
            self.stats.reconnects += 1
        self._start_heartbeat()

    def _drop(self) -> None:
        sock, self._sock = self._sock, None
        self._items.clear()
        self._reader.reset()
        self._assembler.reset()
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.close()

    def _exchange(self, verb: str, args: tuple = ()) -> tuple[P.Reply, float]:
        """Send one request and wait for the reply with its seq: ``(reply, round trip s)``.
        Raises LinkTimeout, LinkClosed (connection dropped), FrameError (a damaged reply, or
        the robot could not read ours), ProtocolError."""
        sock = self._sock
        if sock is None:
            raise LinkClosed("not connected")
        seq = self._next_seq()
        line = P.encode_request(P.Request(verb, seq, args))
        timeout = self.config.move_timeout if verb in P.MOTION_VERBS else self.config.timeout
        t0 = time.monotonic()
        deadline = t0 + timeout
        try:
            sock.settimeout(timeout)
            sock.sendall(line)
        except TimeoutError as exc:
            self.stats.timeouts += 1
            self._drop()  # part of the line may be out: the next one must not follow it
            raise LinkTimeout(f"{verb} {seq}: cannot send within {timeout:g} s", timeout) from exc
        except OSError as exc:
            self._closed()
            raise LinkClosed(f"{verb} {seq}: connection lost while sending: {exc}") from exc
        self.stats.requests += 1
        self._last_io = t0
        while True:
            item = self._next_item(deadline, verb, seq, timeout)
            if isinstance(item, P.BadFrame):
                self.stats.bad_frames += 1
                self._assembler.reset()  # a POSE waiting for this line is broken too
                raise FrameError(f"{verb} {seq}: damaged reply: {item.reason}: {item.data!r}")
            try:
                reply = self._assembler.feed(item)
            except FrameError as exc:
                self.stats.bad_frames += 1
                if exc.unread:  # a POSE left without its FORCE: this line is read next
                    self._items.appendleft(item)
                if exc.seq is not None and exc.seq != seq:
                    self.stats.stale_replies += 1
                    continue
                raise
            if reply is None:
                continue
            if reply.seq != seq:
                if isinstance(reply, P.ErrorReply) and reply.seq == 0 and reply.code == "FRAME":
                    self.stats.robot_frame_errors += 1
                    raise FrameError(f"{verb} {seq}: the robot could not read it: {reply.text}")
                self.stats.stale_replies += 1
                log.info("discarded a stale reply (seq %d, waiting for %d)", reply.seq, seq)
                continue
            latency = time.monotonic() - t0
            self._last_io = time.monotonic()
            self.stats.replies += 1
            self.stats.latency.setdefault(verb, LatencyStats()).add(latency)
            return reply, latency

    def _next_item(
        self, deadline: float, verb: str, seq: int, timeout: float
    ) -> P.Frame | P.BadFrame:
        while not self._items:
            sock = self._sock
            if sock is None:
                raise LinkClosed(f"{verb} {seq}: not connected")
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.stats.timeouts += 1
                raise LinkTimeout(
                    f"{verb} {seq}: no reply from {self.address[0]}:{self.address[1]} within "
                    f"{timeout:g} s",
                    timeout,
                )
            try:
                sock.settimeout(remaining)
                data = sock.recv(4096)
            except TimeoutError:
                continue  # the deadline check above raises
            except OSError as exc:
                self._closed()
                raise LinkClosed(f"{verb} {seq}: connection lost: {exc}") from exc
            if not data:
                self._closed()
                raise LinkClosed(f"{verb} {seq}: the robot closed the connection")
            self._items.extend(self._reader.feed(data))
        return self._items.popleft()

    def _closed(self) -> None:
        self.stats.closed += 1
        self._drop()

    # ------------------------------------------------------------------ heartbeat
    def _heartbeat_period(self) -> float:
        period = self.config.heartbeat
        if self.server is not None and self.server.watchdog > 0 and period:
            # a third of the robot's watchdog, but no PING flood for a tiny one (a robot whose
            # watchdog is below 0.15 s drops us anyway)
            period = max(min(period, self.server.watchdog / 3), MIN_HEARTBEAT)
        return period

    def _start_heartbeat(self) -> None:
        if not self.config.heartbeat or self._hb_thread is not None:
            return
        # each thread has its own stop event: one that :meth:`close` stopped but did not see
        # end (its join timed out) ends anyway, and never runs beside the new one
        self._hb_stop = threading.Event()
        self._hb_thread = threading.Thread(
            target=self._heartbeat_loop,
            args=(self._hb_stop,),
            name="mddpg-robot-heartbeat",
            daemon=True,
        )
        self._hb_thread.start()

    def _heartbeat_loop(self, stop: threading.Event) -> None:
        while not stop.wait(max(0.005, self._heartbeat_period() / 4)):
            period = self._heartbeat_period()
            if self._sock is None or time.monotonic() - self._last_io < period:
                continue
            if not self._lock.acquire(blocking=False):
                continue  # a request is under way: the link is not idle
            try:
                if self._sock is None or time.monotonic() - self._last_io < period:
                    continue
                try:
                    self._exchange("PING")
                    self.stats.heartbeats += 1
                except LinkError as exc:  # one try; the next request reconnects
                    self.stats.heartbeat_failures += 1
                    self.last_heartbeat_error = exc
                    log.warning("heartbeat: %s", exc)
                    self._drop()
            finally:
                self._lock.release()


def _frozen(values: Sequence[float]) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.flags.writeable = False
    return a


def _show_pose(state: State) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in state.pose) + "]"


def _show(state: State) -> str:
    return f"pose {_show_pose(state)}, fm [" + ", ".join(f"{v:.4g}" for v in state.fm) + "]"
