"""The virtual robot controller: the robot protocol served on 127.0.0.1 over the simulator.

It mirrors ``mddpg/robot/rapid/MddpgServer.mod`` (one client at a time, a handshake per
connection, a watchdog that stops the robot and drops a silent connection, per-MOVE limits,
``ERR 0 FRAME`` for a line it cannot read) and moves a
:class:`mddpg.envs.sim.BatchedPegInHole` of one environment whose action map executes the
commanded motion as it is (:class:`DirectMotion`): ``MOVE d`` is one simulator step with the
executed motion ``d`` (plus the task's action noise, as the robot's own execution error), and
the reply is the simulator's pose and measured force/moment. GET returns the reading of the
last motion (the simulator is quasi-static; a new reading would only redraw the noise), so a
session draws exactly the random numbers of the simulator stepped directly.

Virtual-only: ``RESET <mode> [<seed>]`` puts the simulator at one of the task's start
conditions (what an operator does by hand on the real robot). ``HOME`` (both robots) goes to
the approach pose above the holes.

Faults for tests (``faults`` in ``conf/virtual_robot.yaml``), each with a probability ``p``
and/or the request numbers ``at`` (1-based, counting the requests of the fault's ``verbs``)::

    drop_request   the request is lost on its way in (not executed, no reply)
    drop_reply     executed, no reply ("missing reply")
    delay          executed, the reply sent ``seconds`` late
    truncate       the reply's first line cut short (then a newline)
    garbage        ``bytes`` random bytes (and a newline unless ``newline: false``) first
    nan_force      the reported force/moment is nan (the motion is executed)
    spike_force    ``newtons`` added to the reported Fz
    disconnect     the connection is closed ``before`` or ``after`` executing the request

In-process use (tests)::

    with VirtualRobot("dual_peg", latency=0, faults={"drop_reply": {"at": [2]}}) as robot:
        link = RobotLink("127.0.0.1", robot.port, timeout=0.5)
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from mddpg.envs import BatchedPegInHole, TaskConfig, load_task
from mddpg.robot import protocol as P
from mddpg.schema import Bool, ConfigError, Int, Invalid, Num, Schema, describe, validate

__all__ = [
    "FAULTS",
    "DirectMotion",
    "FaultsConfig",
    "VirtualController",
    "VirtualRobot",
    "VirtualRobotSettings",
    "VirtualRobotStats",
]

log = logging.getLogger("mddpg.robot.virtual")

LOOPBACK = "127.0.0.1"
POLL = 0.02  # s: how often a waiting server thread looks at its stop flag

Verb = Literal["HELLO", "PING", "GET", "MOVE", "STOP", "HOME", "RESET"]
FAULTS = (
    "drop_request",
    "disconnect",
    "nan_force",
    "spike_force",
    "drop_reply",
    "delay",
    "garbage",
    "truncate",
)
_ALL_BUT_HELLO = tuple(v for v in P.REQUEST_VERBS if v != "HELLO")
_DEFAULT_VERBS = {name: _ALL_BUT_HELLO for name in FAULTS} | {
    "nan_force": ("GET", "MOVE"),
    "spike_force": ("GET", "MOVE"),
}


# ---------------------------------------------------------------------- settings
class FaultSpec(Schema):
    """When a fault fires: with probability ``p`` per request, and at the request numbers
    ``at`` (1-based, counting only requests whose verb is in ``verbs``; null: the fault's
    default verbs)."""

    p: Num = Field(0.0, ge=0, le=1)
    at: list[Int] = []
    verbs: list[Verb] | None = None

    @model_validator(mode="after")
    def _check(self) -> FaultSpec:
        for i, n in enumerate(self.at):
            if n < 1:
                raise Invalid(f"at[{i}]", f"found {describe(n)}; allowed: a request number >= 1")
        return self


class DelaySpec(FaultSpec):
    seconds: Num = Field(1.0, gt=0)  # not scaled by time_scale


class GarbageSpec(FaultSpec):
    bytes: Int = Field(16, ge=1, le=1000)
    newline: Bool = True  # false: the garbage merges with the reply's first line


class SpikeSpec(FaultSpec):
    newtons: Num = 500.0  # added to the reported Fz


class DisconnectSpec(FaultSpec):
    when: Literal["before", "after"] = "before"  # executing the request


class FaultsConfig(Schema):
    """Fault injection of the virtual robot (all off by default); ``seed`` seeds every draw."""

    seed: Int = Field(0, ge=0)
    drop_request: FaultSpec = FaultSpec()
    drop_reply: FaultSpec = FaultSpec()
    delay: DelaySpec = DelaySpec()
    truncate: FaultSpec = FaultSpec()
    garbage: GarbageSpec = GarbageSpec()
    nan_force: FaultSpec = FaultSpec()
    spike_force: SpikeSpec = SpikeSpec()
    disconnect: DisconnectSpec = DisconnectSpec()

    def active(self) -> list[str]:
        """The faults that can fire."""
        return [n for n in FAULTS if getattr(self, n).p > 0 or getattr(self, n).at]


class LimitsConfig(Schema):
    """Per-MOVE limits, each axis: ``translation`` (mm), ``rotation`` (deg)."""

    translation: Num = Field(2.0, gt=0, le=P.MM.limit)
    rotation: Num = Field(0.5, gt=0, le=P.DEG.limit)


class HomeConfig(Schema):
    """The HOME pose: pegs coaxial, tips ``height`` mm above the top faces (null: the task's
    ``start.search.height``, else 0.5), plus with ``error`` the task's approach error
    (``start.search.xy`` and ``.angles``, drawn at every HOME)."""

    height: Num | None = Field(None, ge=0)
    error: Bool = True


class VirtualRobotSettings(Schema):
    """Settings of :class:`VirtualRobot` (``conf/virtual_robot.yaml`` without ``task``).

    ``latency``: seconds per motion request (MOVE, HOME, RESET), scaled by ``time_scale``;
    ``watchdog``: seconds without a byte from the PC before the robot stops and drops the
    connection; ``port`` 0: any free port.
    """

    host: str = LOOPBACK
    port: Int = Field(50007, ge=0, le=65535)
    latency: Num = Field(1.1, ge=0)
    time_scale: Num = Field(1.0, gt=0)
    seed: Int = Field(0, ge=0)
    watchdog: Num = Field(10.0, gt=0, le=P.SECONDS.limit)
    limits: LimitsConfig = LimitsConfig()
    home: HomeConfig = HomeConfig()
    faults: FaultsConfig = FaultsConfig()

    @model_validator(mode="after")
    def _check(self) -> VirtualRobotSettings:
        if self.host != LOOPBACK:
            raise Invalid(
                "host",
                f"found {describe(self.host)}; allowed: {LOOPBACK} (the virtual robot serves "
                "the loopback interface only)",
            )
        return self


# ---------------------------------------------------------------------- simulator side
class DirectMotion:
    """:class:`mddpg.envs.ActionMap` that executes the commanded motion as it is (expert:
    zeros). ``low``/``high``: the per-MOVE limits (mm, deg)."""

    def __init__(self, translation: float, rotation: float) -> None:
        self.high = np.array([translation] * 3 + [rotation] * 3, dtype=float)
        self.low = -self.high

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a, dtype=float)
        return a.copy(), np.zeros_like(a)

    def map_one(self, a: Sequence[float], fm: Sequence[float]) -> tuple[list[float], list[float]]:
        return [float(v) for v in a], [0.0] * 6


class VirtualController:
    """The robot's side of each request, without sockets or waiting: ``handle(request)``
    returns the reply. Holds the simulator (``sim``), starting at the HOME pose."""

    kind = "virtual"

    def __init__(self, task: TaskConfig, settings: VirtualRobotSettings) -> None:
        self.task = task
        self.settings = settings
        lim = settings.limits
        self.action_map = DirectMotion(lim.translation, lim.rotation)
        self.sim = BatchedPegInHole(task, self.action_map, num_envs=1, seed=settings.seed)
        self._home_rng = np.random.default_rng([settings.seed, 1])
        self.stops = 0  # STOP requests and watchdog stops
        if task.mount_stiffness is not None:
            _warm_up(task, self.action_map)
        self.home_pose()

    def hello(self, seq: int) -> P.HelloReply:
        lim = self.settings.limits
        watchdog = self.settings.watchdog
        return P.HelloReply(
            seq, P.PROTOCOL, P.VERSION, self.kind, watchdog, lim.translation, lim.rotation
        )

    def state(self, seq: int) -> P.StateReply:
        return P.StateReply(seq, tuple(self.sim.pose[0].tolist()), tuple(self.sim.fm[0].tolist()))

    def stop(self) -> None:
        self.stops += 1

    def home_pose(self) -> None:
        t, h = self.task, self.settings.home
        search = t.start_search
        height = h.height if h.height is not None else (search.height if search else 0.5)
        pose = np.array(t.nominal_pose(-height))
        if h.error and search is not None:
            err = np.array([search.xy, search.xy, 0.0, *search.angles])
            pose += self._home_rng.uniform(-1.0, 1.0, 6) * err
        self.sim.reset(pose=pose.tolist())

    def handle(self, req: P.Request) -> P.Reply:
        v, s = req.verb, req.seq
        if v == "HELLO":
            return self.hello(s)
        if v == "PING":
            return P.Pong(s)
        if v == "STOP":
            self.stop()
            return P.Stopped(s)
        if v == "GET":
            return self.state(s)
        if v == "HOME":
            self.home_pose()
            return self.state(s)
        if v == "MOVE":
            d = np.array(req.args, dtype=float)
            over = np.flatnonzero(np.abs(d) > self.action_map.high + 1e-12)
            if over.size:
                i = int(over[0])
                unit = "mm" if i < 3 else "deg"
                name = ("dx", "dy", "dz", "ax", "ay", "az")[i]
                lim = self.action_map.high[i]
                return P.ErrorReply(s, "LIMIT", f"{name} {d[i]:g} {unit} beyond {lim:g} {unit}")
            self.sim.step(d[None, :])
            return self.state(s)
        if v == "RESET":
            mode, seed = req.args
            try:
                self.sim.reset(seed=seed, mode=mode)
            except ConfigError as exc:  # an unknown mode, or a task whose start fails
                return P.ErrorReply(s, "ARGUMENT", exc.detail)
            return self.state(s)
        return P.ErrorReply(s, "SYNTAX", f"unknown verb {v}")


def _warm_up(task: TaskConfig, action_map: DirectMotion) -> None:
    """One step of a throwaway simulator: a compliant mount's solver is compiled on its first
    use in a process (about 2 s), which must not fall into the first MOVE's reply time."""
    sim = BatchedPegInHole(task, action_map, num_envs=1, seed=0)
    sim.reset(mode="random")
    sim.step(np.zeros((1, 6)))


# ---------------------------------------------------------------------- server
@dataclass
class VirtualRobotStats:
    """Counters of a :class:`VirtualRobot` (read from any thread)."""

    connections: int = 0
    requests: Counter = field(default_factory=Counter)  # by verb, as received
    bad_frames: int = 0  # lines it could not read (answered ERR 0 FRAME)
    watchdog_stops: int = 0
    faults: Counter = field(default_factory=Counter)  # by fault name, as injected
    errors: list[str] = field(default_factory=list)  # internal errors (bugs), one per session


class _Faults:
    """Decides, per request, which faults fire (each fault has its own random stream)."""

    def __init__(self, cfg: FaultsConfig) -> None:
        self.cfg = cfg
        self.counts: Counter = Counter()
        self.rngs = {n: np.random.default_rng([cfg.seed, i]) for i, n in enumerate(FAULTS)}

    def fired(self, verb: str) -> set[str]:
        out = set()
        for name in FAULTS:
            spec: FaultSpec = getattr(self.cfg, name)
            if verb not in (spec.verbs or _DEFAULT_VERBS[name]):
                continue
            self.counts[name] += 1
            hit = self.counts[name] in spec.at
            if spec.p > 0 and self.rngs[name].random() < spec.p:
                hit = True
            if hit:
                out.add(name)
        return out


class VirtualRobot:
    """The protocol server over :class:`VirtualController`, on 127.0.0.1 only.

    ``task``: a task name, path, mapping or :class:`TaskConfig`; the keyword arguments are the
    fields of :class:`VirtualRobotSettings` (``port`` defaults to 0 here: any free port) or
    ``settings=`` one. Mistakes raise :class:`mddpg.schema.ConfigError`. :meth:`start` serves
    from a background thread (``port`` is then known), :meth:`stop` ends it; also a context
    manager. ``echo`` receives one line per request and reply (the CLI's ``log_requests``).
    """

    def __init__(
        self,
        task: str | TaskConfig | Mapping[str, Any] = "dual_peg",
        *,
        settings: VirtualRobotSettings | None = None,
        source: str = "VirtualRobot",
        echo: Callable[[str], None] | None = None,
        **kwargs: Any,
    ) -> None:
        if settings is None:
            settings = validate(VirtualRobotSettings, {"port": 0, **kwargs}, source)
        elif kwargs:
            raise TypeError("give either settings= or keyword settings, not both")
        self.settings = settings
        self.source = source
        self.task = load_task(task)
        self.controller = VirtualController(self.task, settings)
        self.stats = VirtualRobotStats()
        self.echo = echo
        self._faults = _Faults(settings.faults)
        self._stop = threading.Event()
        self._listener: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self.port: int | None = None

    @property
    def sim(self) -> BatchedPegInHole:
        return self.controller.sim

    @property
    def address(self) -> tuple[str, int]:
        """The bound address (after :meth:`start`)."""
        if self._listener is None:
            raise RuntimeError("the virtual robot is not started")
        host, port = self._listener.getsockname()[:2]
        return host, port

    # ------------------------------------------------------------------ lifecycle
    def listen(self) -> VirtualRobot:
        """Bind and listen on 127.0.0.1 (without serving yet)."""
        if self._listener is not None:
            return self
        port = self.settings.port
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((LOOPBACK, port))
            sock.listen(4)
        except OSError as exc:
            sock.close()
            raise ConfigError(
                self.source,
                "port",
                f"found {port}: cannot listen on {LOOPBACK}:{port} ({exc.strerror or exc}); "
                "allowed: a free port (0: any free port)",
            ) from None
        if sock.getsockname()[0] != LOOPBACK:  # never serve beyond the loopback interface
            sock.close()
            raise RuntimeError(f"bound to {sock.getsockname()}, not {LOOPBACK}")
        sock.settimeout(POLL)
        self._listener = sock
        self.port = sock.getsockname()[1]
        return self

    def start(self) -> VirtualRobot:
        """Listen and serve from a daemon thread; returns self."""
        self.listen()
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(
                target=self._serve, name="mddpg-virtual-robot", daemon=True
            )
            self._thread.start()
        return self

    def serve(self, duration: float | None = None) -> None:
        """Serve in this thread until :meth:`stop`, Ctrl-C or ``duration`` seconds."""
        self.listen()
        if duration is not None:
            timer = threading.Timer(duration, self._stop.set)
            timer.daemon = True
            timer.start()
        try:
            self._serve()
        except KeyboardInterrupt:
            pass
        finally:
            self._close_listener()

    def stop(self) -> None:
        """Stop serving, close the sockets and wait for the thread (idempotent)."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout=5.0)
        self._close_listener()

    def __enter__(self) -> VirtualRobot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _close_listener(self) -> None:
        sock, self._listener = self._listener, None
        if sock is not None:
            sock.close()

    # ------------------------------------------------------------------ serving
    def _serve(self) -> None:
        while not self._stop.is_set():
            listener = self._listener
            if listener is None:
                return
            try:
                conn, peer = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            if peer[0] != LOOPBACK:
                conn.close()
                continue
            self.stats.connections += 1
            try:
                self._session(conn)
            except Exception as exc:  # a bug: keep serving, but let tests see it
                log.exception("virtual robot: session failed")
                self.stats.errors.append(f"{type(exc).__name__}: {exc}")
            finally:
                conn.close()

    def _session(self, conn: socket.socket) -> None:
        """One client, like the RAPID server: read lines until the client leaves, the
        watchdog fires or the server stops."""
        conn.settimeout(POLL)
        reader = P.FrameReader()
        session = {"hello": False}
        last = time.monotonic()
        while not self._stop.is_set():
            if time.monotonic() - last > self.settings.watchdog:
                self.stats.watchdog_stops += 1
                self.controller.stop()
                wd = self.settings.watchdog
                self._echo(f"watchdog: nothing for {wd:g} s: stopped, connection dropped")
                return
            try:
                data = conn.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            last = time.monotonic()
            for item in reader.feed(data):
                if not self._answer(conn, item, session):
                    return
                last = time.monotonic()

    def _answer(self, conn: socket.socket, item: P.Frame | P.BadFrame, session: dict) -> bool:
        """Answer one line; False ends the session."""
        if isinstance(item, P.BadFrame):
            self.stats.bad_frames += 1
            return self._send(conn, P.encode_reply(P.ErrorReply(0, "FRAME", item.reason)))
        try:
            req = P.decode_request(item)
        except P.BadRequest as exc:
            self.stats.requests[item.verb] += 1
            return self._send(conn, P.encode_reply(P.ErrorReply(exc.seq, exc.code, exc.text)))
        verb = req.verb
        self.stats.requests[verb] += 1
        self._echo(f"<- {verb} {req.seq} {' '.join(map(str, req.args))}".rstrip())
        if verb != "HELLO" and not session["hello"]:
            return self._send(conn, P.encode_reply(P.ErrorReply(req.seq, "HELLO", "say HELLO")))
        fired = self._faults.fired(verb)
        for name in fired:
            self.stats.faults[name] += 1
        cfg = self.settings.faults
        if "drop_request" in fired:
            return True
        if "disconnect" in fired and cfg.disconnect.when == "before":
            return False
        t0 = time.monotonic()
        reply = self.controller.handle(req)
        if isinstance(reply, P.HelloReply):
            session["hello"] = True
        if "disconnect" in fired:
            return False
        if isinstance(reply, P.StateReply):
            fm = list(reply.fm)
            if "nan_force" in fired:
                fm = [float("nan")] * 6
            if "spike_force" in fired:
                fm[2] += cfg.spike_force.newtons
            reply = P.StateReply(reply.seq, reply.pose, tuple(fm))
        if verb in P.MOTION_VERBS and not isinstance(reply, P.ErrorReply):
            wait = self.settings.latency * self.settings.time_scale - (time.monotonic() - t0)
            if wait > 0 and self._stop.wait(wait):
                return False
        data = P.encode_reply(reply)
        self._echo("-> " + data.decode("ascii").replace("\n", " | ").rstrip(" |"))
        if "drop_reply" in fired:
            return True
        if "delay" in fired and self._stop.wait(cfg.delay.seconds):
            return False
        if "garbage" in fired:
            rng = self._faults.rngs["garbage"]
            junk = rng.integers(0, 256, size=cfg.garbage.bytes, dtype=np.uint8).tobytes()
            junk = junk.replace(b"\n", b"\x00")
            data = junk + (b"\n" if cfg.garbage.newline else b"") + data
        if "truncate" in fired:
            first, _, rest = data.partition(b"\n")
            cut = int(self._faults.rngs["truncate"].integers(1, max(2, len(first))))
            data = first[:cut] + b"\n" + rest
        return self._send(conn, data)

    def _send(self, conn: socket.socket, data: bytes) -> bool:
        try:
            conn.settimeout(max(1.0, self.settings.watchdog))
            conn.sendall(data)
            conn.settimeout(POLL)
        except OSError:
            return False
        return True

    def _echo(self, line: str) -> None:
        if self.echo is not None:
            self.echo(line)
