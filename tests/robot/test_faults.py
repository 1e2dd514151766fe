"""Every fault the virtual robot injects: the link recovers (and says how in its stats) or
raises the right typed error; a MOVE is executed at most once and never resent blindly."""

from __future__ import annotations

import time

import numpy as np
import pytest

from mddpg.robot import LinkError, LinkTimeout, MoveUncertain, SensorFault

HALF_QUANTUM = np.array([5e-4] * 3 + [5e-5] * 3) + 1e-9
STEP = [0.0, 0.0, -0.06, 0.0, 0.0, 0.0]


def fault(name: str, verb: str, **extra) -> dict:
    """``name`` fires at the first request of ``verb``."""
    return {name: {"at": [1], "verbs": [verb], **extra}}


def steps(robot) -> int:
    return int(robot.sim.steps[0])


def assert_is_the_robots_state(robot, state) -> None:
    assert np.all(np.abs(state.pose - robot.sim.pose[0]) <= HALF_QUANTUM)
    assert np.all(np.abs(state.fm - robot.sim.fm[0]) <= HALF_QUANTUM)


# ---------------------------------------------------------------------- GET: resent
@pytest.mark.parametrize(
    ("name", "extra", "how"),
    [
        ("drop_request", {}, {"timeouts": 1}),
        ("drop_reply", {}, {"timeouts": 1}),
        ("delay", {"seconds": 0.4}, {"timeouts": 1, "stale_replies": 1}),
        ("truncate", {}, {"bad_frames": 2}),  # the cut POSE, then its FORCE (stale)
        ("garbage", {}, {"bad_frames": 1, "stale_replies": 1}),
        ("garbage", {"newline": False}, {"bad_frames": 2, "stale_replies": 1}),
        ("disconnect", {}, {"closed": 1, "reconnects": 1}),
        ("disconnect", {"when": "after"}, {"closed": 1, "reconnects": 1}),
    ],
)
def test_get_is_resent(name: str, extra: dict, how: dict, make_robot, make_link) -> None:
    robot = make_robot(faults=fault(name, "GET", **extra))
    link = make_link(robot.port)
    t0 = time.monotonic()
    state = link.get()
    assert time.monotonic() - t0 < 1.0
    assert_is_the_robots_state(robot, state)
    assert robot.stats.faults[name] == 1
    assert link.stats.retries == 1
    for key, value in how.items():
        assert getattr(link.stats, key) == value, key
    assert link.get().seq == state.seq + 1  # the link is in step again


def test_get_with_nan_force_is_a_sensor_fault(make_robot, make_link) -> None:
    robot = make_robot(faults=fault("nan_force", "GET"))
    link = make_link(robot.port)
    with pytest.raises(SensorFault, match="GET 2: a reading is not finite") as exc:
        link.get()
    state = exc.value.state
    assert np.isnan(state.fm).all() and np.isfinite(state.pose).all()
    assert link.last_state is state
    assert link.get().finite  # the next reading is fine


def test_a_force_spike_is_passed_on(make_robot, make_link) -> None:
    robot = make_robot(faults=fault("spike_force", "MOVE", newtons=-300.0))
    link = make_link(robot.port)
    state = link.move(STEP)
    assert state.fm[2] == pytest.approx(robot.sim.fm[0, 2] - 300.0, abs=1e-3)
    assert state.fm[2] < -250  # the safety layer's business, not the link's


# ---------------------------------------------------------------------- MOVE: decided by GET
@pytest.mark.parametrize(
    ("name", "extra", "executed"),
    [
        ("drop_request", {}, False),
        ("drop_reply", {}, True),
        ("delay", {"seconds": 0.6}, True),
        ("truncate", {}, True),
        ("garbage", {}, True),
        ("garbage", {"newline": False}, True),
        ("disconnect", {}, False),
        ("disconnect", {"when": "after"}, True),
    ],
)
def test_a_lost_move_is_decided_by_the_state(
    name: str, extra: dict, executed: bool, make_robot, make_link
) -> None:
    robot = make_robot(faults=fault(name, "MOVE", **extra))
    link = make_link(robot.port)
    before = link.get()
    t0 = time.monotonic()
    state = link.move(STEP)
    assert time.monotonic() - t0 < 2.0
    assert steps(robot) == 1  # executed exactly once
    assert_is_the_robots_state(robot, state)
    assert state.pose[2] == pytest.approx(before.pose[2] - 0.06, abs=0.03)
    assert link.stats.moves_lost == 1
    if executed:  # the GET found it done: returned as the MOVE's state, not resent
        assert state.recovered and robot.stats.requests["MOVE"] == 1
        assert link.stats.moves_recovered == 1 and link.stats.moves_resent == 0
    else:  # the GET found the pose unchanged: sent once more
        assert not state.recovered and robot.stats.requests["MOVE"] == 2
        assert link.stats.moves_resent == 1 and link.stats.moves_recovered == 0
    if name in ("drop_request", "drop_reply", "delay", "disconnect"):  # timeout, closed: reconnect
        assert link.stats.reconnects == 1
    else:  # a damaged reply: the same connection
        assert link.stats.reconnects == 0
    assert link.move(STEP).seq > state.seq and steps(robot) == 2


def test_move_with_nan_force_was_executed(make_robot, make_link) -> None:
    robot = make_robot(faults=fault("nan_force", "MOVE"))
    link = make_link(robot.port)
    with pytest.raises(SensorFault) as exc:
        link.move(STEP)
    assert steps(robot) == 1
    np.testing.assert_allclose(exc.value.state.pose, robot.sim.pose[0], atol=5e-4)
    assert link.move(STEP).finite and steps(robot) == 2  # moves on from the pose read


def test_no_resend_when_told(make_robot, make_link) -> None:
    robot = make_robot(faults=fault("drop_request", "MOVE"))
    link = make_link(robot.port, resend_unexecuted=False)
    link.get()
    with pytest.raises(LinkTimeout, match="shows it was not executed"):
        link.move(STEP)
    assert steps(robot) == 0 and robot.stats.requests["MOVE"] == 1


def test_undecidable_move_raises_with_the_state(make_robot, make_link) -> None:
    """The task's action noise (0.005 mm) moves the robot off the commanded motion by more
    than a tiny tolerance: neither "executed" nor "not executed"."""
    robot = make_robot(faults=fault("drop_reply", "MOVE"))
    link = make_link(robot.port, move_tolerance=(1e-6, 1e-6))
    link.get()
    with pytest.raises(MoveUncertain, match="neither the motion nor no motion") as exc:
        link.move(STEP)
    assert steps(robot) == 1 and robot.stats.requests["MOVE"] == 1  # never resent
    assert_is_the_robots_state(robot, exc.value.state)
    np.testing.assert_array_equal(exc.value.motion, STEP)


# ---------------------------------------------------------------------- persistent faults
def test_a_robot_that_never_answers_gives_a_timeout_in_bounded_time(make_robot, make_link) -> None:
    robot = make_robot(faults={"drop_reply": {"p": 1.0, "verbs": ["GET", "MOVE"]}})
    link = make_link(robot.port, timeout=0.1, move_timeout=0.1, retries=2)
    t0 = time.monotonic()
    with pytest.raises(LinkTimeout, match=r"\(after 2 retries\)"):
        link.get()
    assert time.monotonic() - t0 < 0.6
    link.last_state = None
    with pytest.raises(LinkTimeout):  # the GET before the MOVE fails: nothing was sent
        link.move(STEP)
    assert steps(robot) == 0 and robot.stats.requests["MOVE"] == 0


def test_recovery_get_timing_out_raises_typed_after_one_execution(make_robot, make_link) -> None:
    """The MOVE is executed, then the robot falls silent: the GET that should decide times
    out; the MOVE is not resent."""
    robot = make_robot(faults={"drop_reply": {"at": [2, 3, 4, 5], "verbs": ["MOVE", "GET"]}})
    link = make_link(robot.port, timeout=0.1, move_timeout=0.1, retries=2)
    link.get()  # request 1 of the fault's verbs: answered
    t0 = time.monotonic()
    with pytest.raises(LinkTimeout, match=r"GET \d+: no reply .*\(after 2 retries\)"):
        link.move(STEP)  # request 2 (MOVE): executed, no reply; GETs 3, 4, 5: no reply
    assert time.monotonic() - t0 < 1.5
    assert steps(robot) == 1 and robot.stats.requests["MOVE"] == 1  # executed once, not resent


def test_move_whose_recovery_fails_raises_typed(make_robot, make_link) -> None:
    faults = {
        "drop_reply": {"at": [1], "verbs": ["MOVE"]},
        "disconnect": {"p": 1.0, "verbs": ["GET"]},
    }
    robot = make_robot(faults=faults)
    link = make_link(robot.port, retries=1)
    link.connect()
    with pytest.raises(LinkError) as exc:  # the first GET already fails: typed, no MOVE sent
        link.move(STEP)
    assert type(exc.value).__name__ == "LinkClosed"
    assert steps(robot) == 0


@pytest.mark.parametrize("seed", [0, 1])
def test_soak_random_faults_never_hang_or_repeat_a_move(seed: int, make_robot, make_link) -> None:
    """Every fault at 8 % per request: each MOVE returns having moved exactly once, or raises
    a LinkError having moved at most once; every call ends within its bound. (Steps of
    0.1 mm: a lost reply of a motion below 2 x move_tolerance cannot be decided.)"""
    spec = {"p": 0.08}
    faults = {
        "seed": seed,
        **{n: dict(spec) for n in ("drop_request", "drop_reply", "truncate", "garbage")},
        "delay": {**spec, "seconds": 0.3},
        "disconnect": {**spec, "when": "after"},
    }
    robot = make_robot(faults=faults)
    link = make_link(robot.port, timeout=0.15, move_timeout=0.2, retries=4)
    outcomes: dict[str, int] = {}
    for _ in range(25):
        n0, t0 = steps(robot), time.monotonic()
        try:
            state = link.move([0.0, 0.0, -0.1, 0.0, 0.0, 0.0])
        except LinkError as exc:
            outcomes[type(exc).__name__] = outcomes.get(type(exc).__name__, 0) + 1
            assert steps(robot) - n0 in (0, 1)
        else:
            outcomes["ok"] = outcomes.get("ok", 0) + 1
            assert steps(robot) - n0 == 1
            assert_is_the_robots_state(robot, state)
        assert time.monotonic() - t0 < 5.0
    assert sum(robot.stats.faults.values()) >= 5  # faults did fire
    assert outcomes.get("ok", 0) >= 20, outcomes
    assert "MoveUncertain" not in outcomes, outcomes
