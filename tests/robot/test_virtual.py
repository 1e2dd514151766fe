"""The virtual robot: loopback only, the protocol's server side, and MOVE = one simulator step
with the given motion (same pose and force as the simulator stepped directly)."""

from __future__ import annotations

import contextlib
import socket
import threading
import time

import numpy as np
import pytest

from mddpg.envs import BatchedPegInHole, load_task
from mddpg.robot import LinkError, RobotError, VirtualRobot
from mddpg.robot import protocol as P
from mddpg.robot.virtual import DirectMotion
from mddpg.schema import ConfigError

MOTIONS = [
    [0.0, 0.0, -0.06, 0.0, 0.0, 0.0],
    [0.004, -0.0031, -0.3, 0.001, -0.002, 0.0005],
    [-0.01, 0.02, -0.5, 0.0, 0.003, -0.001],
    [0.0, 0.0, -0.8, 0.0, 0.0, 0.0],
    [0.0123, 0.0, 0.2, -0.004, 0.0, 0.0],
]
HALF_QUANTUM = np.array([5e-4] * 3 + [5e-5] * 3) + 1e-9  # the wire's rounding of pose and fm


@pytest.mark.parametrize("task", ["dual_peg", "dual_peg_robot"])
def test_move_gives_the_simulators_step(task: str, make_robot, make_link) -> None:
    """dual_peg_robot has a compliant mount: the pose is the commanded flange pose, the force
    the mount's; both must be what BatchedPegInHole gives for the same motions."""
    robot = make_robot(task, seed=11)
    link = make_link(robot.port)
    start = link.reset("random", seed=7)
    sim = BatchedPegInHole(load_task(task), DirectMotion(1.0, 0.5), num_envs=1, seed=123)
    obs, _ = sim.reset(seed=7, mode="random")
    np.testing.assert_allclose(start.obs, obs[0], rtol=0, atol=np.tile(HALF_QUANTUM, 2).max())
    contact = False
    for m in MOTIONS:
        state = link.move(m)
        obs, *_ = sim.step(np.array([P.quantize_motion(m)]))
        assert np.all(np.abs(state.pose - obs[0, :6]) <= HALF_QUANTUM)
        assert np.all(np.abs(state.fm - obs[0, 6:]) <= HALF_QUANTUM)
        contact |= float(np.abs(obs[0, 6:9]).max()) > 5.0
    assert contact  # the motions reach contact: forces are compared, not only noise
    np.testing.assert_array_equal(robot.sim.pose, sim.pose)  # full precision inside
    assert int(robot.sim.steps[0]) == len(MOTIONS)


def test_get_returns_the_last_reading_without_stepping(make_robot, make_link) -> None:
    robot = make_robot()
    link = make_link(robot.port)
    a, b = link.get(), link.get()
    np.testing.assert_array_equal(a.obs, b.obs)
    assert int(robot.sim.steps[0]) == 0


def test_home_is_the_approach_pose(make_robot, make_link) -> None:
    task = load_task("dual_peg_robot")
    robot = make_robot("dual_peg_robot", home={"height": 2.0, "error": True})
    link = make_link(robot.port)
    nominal = np.array(task.nominal_pose(-2.0))
    search = task.start_search
    err = np.array([search.xy, search.xy, 0.0, *search.angles])
    for _ in range(3):
        state = link.home()
        assert np.all(np.abs(state.pose - nominal) <= err + 1e-3)
        assert np.abs(state.fm[:3]).max() < 3.0  # not in contact: sensor noise only
    exact = make_robot("dual_peg", home={"height": 1.0, "error": False})
    state = make_link(exact.port).get()  # the robot starts at HOME
    np.testing.assert_allclose(state.pose, load_task("dual_peg").nominal_pose(-1.0), atol=1e-9)


@pytest.mark.parametrize("mode", ["random", "robustness", "search"])
def test_reset_modes(mode: str, make_robot, make_link) -> None:
    link = make_link(make_robot("dual_peg_robot").port, move_timeout=2.0)
    a = link.reset(mode, seed=3)
    b = link.reset(mode, seed=3)
    np.testing.assert_array_equal(a.obs, b.obs)  # a seed gives the same start


def test_reset_with_a_wrong_mode_names_the_allowed_ones(make_robot, make_link) -> None:
    link = make_link(make_robot().port)
    with pytest.raises(RobotError, match="ARGUMENT: found the text 'randm'; allowed: random") as e:
        link.reset("randm")
    assert e.value.code == "ARGUMENT"


def test_serves_loopback_only() -> None:
    with pytest.raises(ConfigError) as exc:
        VirtualRobot("dual_peg", host="0.0.0.0")
    assert str(exc.value) == (
        "VirtualRobot: host: found the text '0.0.0.0'; allowed: 127.0.0.1 (the virtual robot "
        "serves the loopback interface only)"
    )
    with VirtualRobot("dual_peg", latency=0) as robot:
        assert robot.address == ("127.0.0.1", robot.port)
        assert robot._listener is not None and robot._listener.family == socket.AF_INET


def test_port_in_use_is_a_config_error() -> None:
    pattern = r"port: found \d+: cannot listen on 127.0.0.1:\d+ .*allowed: a free port \(0: any"
    with VirtualRobot("dual_peg", latency=0) as robot, pytest.raises(ConfigError, match=pattern):
        VirtualRobot("dual_peg", port=robot.port).listen()


def test_settings_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"VirtualRobot: faults.delay.p: found the number 1.5; "
                       r"allowed: a number <= 1"):  # fmt: skip
        VirtualRobot("dual_peg", faults={"delay": {"p": 1.5}})
    with pytest.raises(ConfigError, match=r"faults.garbage.verbs\[0\]: found the text 'MOV'.*"
                       r"did you mean 'MOVE'"):  # fmt: skip
        VirtualRobot("dual_peg", faults={"garbage": {"verbs": ["MOV"]}})
    with pytest.raises(ConfigError, match="task 'dual_pg': not found"):
        VirtualRobot("dual_pg")


def raw_exchange(port: int, data: bytes, wait: float = 0.3) -> list[P.Frame | P.BadFrame]:
    """Send raw bytes, collect what comes back within ``wait`` s."""
    out: list = []
    reader = P.FrameReader()
    with socket.create_connection(("127.0.0.1", port), timeout=1.0) as s:
        s.sendall(data)
        s.settimeout(0.05)
        end = time.monotonic() + wait
        while time.monotonic() < end:
            try:
                chunk = s.recv(4096)
            except TimeoutError:
                continue
            if not chunk:
                break
            out += reader.feed(chunk)
    return out


def test_the_server_answers_bad_lines_and_missing_handshake(make_robot) -> None:
    robot = make_robot()
    hello = P.encode_request(P.Request("HELLO", 1, ("mddpg", 1)))
    got = raw_exchange(
        robot.port,
        P.encode_request(P.Request("GET", 5))  # before HELLO
        + b"\x00\x01garbage\n"
        + b"x" * 300
        + b"\n"
        + hello
        + P.encode_line("JUMP", 2)
        + P.encode_request(P.Request("PING", 3)),
    )
    replies = [P.ReplyAssembler().feed(f) for f in got]
    assert replies[0] == P.ErrorReply(5, "HELLO", "say HELLO")
    assert replies[1] == P.ErrorReply(0, "FRAME", "bytes that are not printable ASCII")
    assert replies[2] == P.ErrorReply(0, "FRAME", "line of 301 bytes; allowed: 80")
    assert isinstance(replies[3], P.HelloReply)
    assert replies[4].code == "SYNTAX" and replies[4].seq == 2
    assert replies[5] == P.Pong(3)
    assert robot.stats.bad_frames == 2


def test_the_watchdog_drops_a_silent_client(make_robot) -> None:
    robot = make_robot(watchdog=0.2)
    hello = P.encode_request(P.Request("HELLO", 1, ("mddpg", 1)))
    t0 = time.monotonic()
    got = raw_exchange(robot.port, hello, wait=1.0)  # ends when the server hangs up
    assert 0.2 <= time.monotonic() - t0 < 0.9
    assert len(got) == 1 and robot.stats.watchdog_stops == 1


def test_latency_is_per_motion_and_scaled(make_robot, make_link) -> None:
    robot = make_robot(latency=2.0, time_scale=0.05)  # 0.1 s per motion
    link = make_link(robot.port)
    link.get()
    t0 = time.monotonic()
    link.move([0, 0, -0.01, 0, 0, 0])
    assert 0.1 <= time.monotonic() - t0 < 0.35
    t0 = time.monotonic()
    link.get()
    assert time.monotonic() - t0 < 0.05  # reading the state is not a motion


def test_stop_is_prompt_with_a_client_connected(make_link) -> None:
    robot = VirtualRobot("dual_peg", latency=5.0).start()  # a 5 s motion under way
    link = make_link(robot.port, move_timeout=10.0)
    link.get()
    threading.Thread(target=lambda: _swallow(link.move, [0, 0, -0.01, 0, 0, 0])).start()
    time.sleep(0.1)
    t0 = time.monotonic()
    robot.stop()
    assert time.monotonic() - t0 < 1.0
    link.close()


def _swallow(fn, *args) -> None:
    with contextlib.suppress(LinkError):  # the server went away under it
        fn(*args)
