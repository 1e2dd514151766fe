"""``RobotEnv``: the gymnasium env of a robot reached through a :class:`RobotLink` (issue 10).

The same observation ``[P, O, F, M]`` (12,), action (the revision ``a`` in [-b, b], composed with
the P controller by the task's action map), reward and ``info`` keys as
:class:`mddpg.envs.gym_env.PegInHoleEnv`, so the loop, the rewards, the explorers, the agent,
the evaluation and the plots run unchanged. One step::

    a_bar, a_e = action_map(a, F/M of the last reading)      # Eq. 7 (or residual, direct)
    verdict    = safety.vet(pose, F/M, a_bar)                # clamp, workspace, prediction
    state      = link.move(verdict.motion)                   # the robot replies after the motion
    reason     = safety.check(state)                         # limits, sensor faults, workspace

Depth: the task's geometry at the reported pose (min over pegs), with the robot's base frame
equal to the task's frame (calibrated: the virtual robot's is). A safety stop or a link fault
(``LinkError``) ends the episode: the robot is stopped and the pegs pulled back along +Z by
``safety.retreat`` mm, ``info["reason"]`` says why, and the transitions before it are kept. A
step without a usable next state (a link fault, a NaN reading: reason ``link_fault`` or
``sensor_fault``) carries ``info["discard"] = True`` and is not stored; it truncates the
episode (not the policy's doing). A safety stop is a failure like a limit in simulation (the
reward's failure penalty).

Reset = the search phase of Section VI-A on the robot: HOME (the approach pose above the holes),
then steps of ``start.search.step`` mm down plus a constant noise drawn per search from the
episode's seed, until max |F| reaches ``force_range[0]`` (kept when max |F| <= force_range[1]
and max |M| is below the limit, else HOME and search again, ``start.max_tries`` rounds). With
``start="robustness"`` the paper's perturbation follows (``start.robustness``: 1.0 deg about
base Z, 0.1 mm along Y, in moves within the per-step limit), then the pegs are lifted by search
steps until the contact is back in ``force_range``; every reading on that way passes
:meth:`SafetyLayer.check` (:class:`StartRejected`: STOP, retreat, search again). Each reset
first checks that the robot's per-MOVE limits (its handshake) admit the safety layer's step
limit.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import gymnasium as gym
import numpy as np

from mddpg.envs import REASONS
from mddpg.envs.config import TaskConfig
from mddpg.envs.gym_env import _spaces
from mddpg.envs.sim import Geometry, StepData, forces_one_state, perturbed_start
from mddpg.robot.errors import LinkError, SensorFault
from mddpg.robot.link import RobotLink, State
from mddpg.robot.safety import SafetyLayer
from mddpg.schema import ConfigError

__all__ = ["ROBOT_REASONS", "RobotEnv", "SearchFailed", "StartRejected"]

log = logging.getLogger("mddpg.robot.env")

ROBOT_REASONS = ("predicted_force", "predicted_moment", "workspace", "sensor_fault",
                 "invalid_action", "link_fault")  # fmt: skip
"""Episode ends of the robot beyond the simulator's :data:`mddpg.envs.REASONS`."""


class SearchFailed(RuntimeError):
    """The search phase found no start within its rounds (the robot is left at HOME)."""


class StartRejected(RuntimeError):
    """A reading on the way to an episode's start broke a safety limit (``reason``, as
    :meth:`SafetyLayer.check` names it): the robot is stopped and pulled back, and the reset
    searches again."""

    def __init__(self, reason: str, state: State) -> None:
        self.reason, self.state = reason, state
        super().__init__(f"{reason} at pose {[round(float(v), 4) for v in state.pose]}")


class RobotEnv(gym.Env):
    """One robot. ``link`` connected or not (it connects on first use); ``safety`` vets every
    motion and reading; ``start``: ``search`` (default) or ``robustness``."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: TaskConfig,
        action_map: Any,
        reward_fn: Any,
        link: RobotLink,
        safety: SafetyLayer,
        start: str = "search",
    ) -> None:
        if task.start_search is None:
            raise ConfigError(task.source, "start.search", "missing; the robot's episodes start "
                              "with the search phase (Section VI-A), which needs it")  # fmt: skip
        if start not in ("search", "robustness"):
            raise ConfigError("robot", "start", f"found {start!r}; allowed: search | robustness")
        self.task, self.action_map, self.reward_fn = task, action_map, reward_fn
        self.link, self.safety, self.start = link, safety, start
        self.geom = Geometry.from_task(task)
        self.observation_space, self.action_space = _spaces(task, action_map)
        self._lo, self._hi = np.asarray(action_map.low), np.asarray(action_map.high)
        self.state: State | None = None
        self.steps = 0
        self.f_max = self.m_max = 0.0
        self.search_steps = 0  # motions of the last search phase
        self.stop_pose: np.ndarray | None = None  # where the last stop happened (mm, deg)
        self.latencies: list[float] = []  # round trips of this episode's MOVEs (s)

    def with_action_map(self, action_map: Any) -> RobotEnv:
        """The same robot (link and safety layer shared), task, reward and start with another
        action map (the P controller's row of a ``direct`` policy's evaluation)."""
        return RobotEnv(self.task, action_map, self.reward_fn, self.link, self.safety, self.start)

    # ------------------------------------------------------------------ geometry
    def depth(self, pose: np.ndarray) -> tuple[float, list[float]]:
        """Insertion depth (mm, min over pegs) and per-peg depths at ``pose``."""
        _, depths, _ = forces_one_state(self.geom, [float(v) for v in pose])
        return float(min(depths)), [float(d) for d in depths]

    @staticmethod
    def _peaks(fm: np.ndarray) -> tuple[float, float]:
        a = np.abs(fm)
        return float(a[:3].max()), float(a[3:].max())

    # ------------------------------------------------------------------ reset
    def _move(self, motion: np.ndarray) -> State:
        self.state = self.link.move([float(v) for v in motion])
        return self.state

    def _search(self, rng: np.random.Generator) -> State:
        s, t = self.task.start_search, self.task
        lo, hi = s.force_range
        for _ in range(t.start_max_tries):
            state = self.link.home()
            self.safety.start(state.pose, state.fm)
            step = rng.uniform(-1.0, 1.0, 6) * np.asarray(s.noise)
            step[2] -= s.step
            for _k in range(s.max_steps):
                try:
                    state = self._move(step)
                except SensorFault as exc:  # a reading that cannot be used: search again
                    log.warning("search: %s; searching again", exc)
                    break
                self.search_steps += 1
                f, m = self._peaks(state.fm)
                if not state.finite:
                    break
                if f >= lo:
                    if f <= hi and m < t.max_moment:
                        return state
                    break
        self.link.home()
        raise SearchFailed(
            f"no search reached contact within force_range = {list(s.force_range)} N in "
            f"{s.max_steps} steps of {s.step:g} mm, {t.start_max_tries} rounds"
        )

    def _checked_move(self, motion: np.ndarray) -> State:
        """A motion of the way to a start: its reading must pass the safety layer (limits,
        sensor, the workspace around the search's start), else :class:`StartRejected`."""
        state = self._move(motion)
        reason = self.safety.check(state.pose, state.fm)
        if reason:
            raise StartRejected(reason, state)
        return state

    def _perturb(self) -> State:
        """The robustness start after the search: shift and rotate within the step limit, then
        lift by search steps until max |F| is back in force_range. Every reading is checked
        (:meth:`_checked_move`), the workspace centred on the search's start."""
        t, s = self.task, self.task.start_search
        state = self.state
        assert state is not None
        reason = self.safety.start(state.pose, state.fm)
        if reason:
            raise StartRejected(reason, state)
        total = perturbed_start(t, state.pose[None])[0] - state.pose  # about start.robustness.pivot
        limit = self.safety.cfg.step_limit.array()
        n = int(math.ceil(float(np.max(np.abs(total) / limit))))
        for _ in range(max(n, 1)):
            state = self._checked_move(total / max(n, 1))
        for _ in range(s.max_steps):
            f, _m = self._peaks(state.fm)
            if f <= s.force_range[1]:
                break
            state = self._checked_move(np.array([0.0, 0.0, s.step, 0.0, 0.0, 0.0]))
        return state

    def _check_robot_limits(self) -> None:
        """The robot's per-MOVE limits (its handshake) must admit the safety layer's step
        limit: else every full step, and the retreat, would be refused (``ERR LIMIT``)."""
        server = self.link.connect()
        ours = self.safety.cfg.step_limit.array()
        theirs = [server.max_translation] * 3 + [server.max_rotation] * 3
        for axis, a, b in zip(("x", "y", "z", "rx", "ry", "rz"), ours, theirs, strict=True):
            if a > b + 1e-9:
                unit = "mm" if axis in ("x", "y", "z") else "deg"
                limit = "max_translation" if unit == "mm" else "max_rotation"
                raise ConfigError(
                    "robot",
                    f"robot.safety.step_limit.{axis}",
                    f"found {a:g} {unit}, more than the robot's per-MOVE limit of {b:g} {unit} "
                    f"({limit} in its handshake, {server.kind} at {self.link.address[0]}:"
                    f"{self.link.address[1]}): full steps and the retreat would be refused; "
                    f"allowed: a number <= {b:g}, or a robot whose limit covers it (MAX_MM, "
                    "MAX_DEG in MddpgServer.mod; limits of mddpg-virtual-robot)",
                )

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = (options or {}).get("start", self.start)
        self.search_steps = 0
        self.latencies = []
        self._check_robot_limits()
        tries = self.task.start_max_tries
        for _ in range(tries):
            state = self._search(self.np_random)
            try:
                if start == "robustness":
                    state = self._perturb()
                reason = self.safety.start(state.pose, state.fm)
                if reason:  # (a safety limit below the search's force_range)
                    raise StartRejected(reason, state)
                break
            except SensorFault as exc:
                log.warning("%s start: %s; searching again", start, exc)
            except StartRejected as exc:
                log.warning("%s start: %s; stopped, pulled back, searching again", start, exc)
                self._retreat()
        else:
            raise SearchFailed(
                f"no {start} start in {tries} searches (sensor faults or safety stops)"
            )
        self.steps = 0
        self.f_max, self.m_max = self._peaks(state.fm)
        depth, _ = self.depth(state.pose)
        info = {"depth": depth, "f_max": self.f_max, "m_max": self.m_max,
                "search_steps": self.search_steps}  # fmt: skip
        return state.obs.astype(float), info

    # ------------------------------------------------------------------ step
    def step(self, action):
        t = self.task
        assert self.state is not None, "reset() first"
        a = np.minimum(np.maximum(np.asarray(action, float), self._lo), self._hi)
        ex, expert = self.action_map.map_one(a.tolist(), self.state.fm.tolist())
        ex = np.asarray(ex, float)
        prev_f, prev_m = self.f_max, self.m_max
        before = self.state
        verdict = self.safety.vet(before.pose, before.fm, ex)
        reason, discard = verdict.stop, False
        executed = np.zeros(6) if verdict.motion is None else verdict.motion
        if verdict.motion is not None:
            try:
                state = self._move(verdict.motion)
                self.latencies.append(state.latency)
                reason = self.safety.check(state.pose, state.fm)
            except SensorFault as exc:  # the motion ran; the reading is not usable
                log.warning("sensor fault at step %d: %s", self.steps + 1, exc)
                self.state = exc.state
                reason, discard, state = "sensor_fault", True, before
            except LinkError as exc:
                log.warning("link fault at step %d: %s", self.steps + 1, exc)
                reason, discard, state = "link_fault", True, before
            if not discard and not state.finite:  # a reading the link passed on: not usable
                reason, discard, state = "sensor_fault", True, before
        else:
            state = before
        self.steps += 1
        fm = state.fm
        self.f_max, self.m_max = self._peaks(fm) if np.isfinite(fm).all() else (prev_f, prev_m)
        depth, depths = self.depth(state.pose)
        # a force or moment stop of the safety layer (its limits may be below the task's)
        over_f = self.f_max > t.max_force or reason == "force_limit"
        over_m = self.m_max > t.max_moment or reason == "moment_limit"
        stopped = bool(reason) and not discard
        failed = over_f or over_m or stopped
        success = depth >= t.goal_depth and not failed and not discard
        terminated = success or failed
        truncated = not terminated and (self.steps >= t.k_max or discard)
        if reason in ("force_limit", "moment_limit"):
            reason = ""  # the simulator's own codes below
        code = 1 if success else 2 if over_f else 3 if over_m else 4 if truncated else 0
        text = reason or REASONS[code]
        if failed or discard:
            self._retreat()
        reward = 0.0
        if self.reward_fn is not None:
            data = StepData(np.array([depth]), np.array([-executed[2]]), np.array([self.f_max]),
                            np.array([self.m_max]), np.array([success]), np.array([failed]),
                            np.array([self.steps]), t.k_max, t.goal_depth, executed[None],
                            fm[None, :3], fm[None, 3:])  # fmt: skip
            reward = float(np.asarray(self.reward_fn(data)).reshape(-1)[0])
        info = {
            "depth": depth,
            "peg_depth": depths,
            "f_max": self.f_max,
            "m_max": self.m_max,
            "prev_f_max": prev_f,
            "prev_m_max": prev_m,
            "dz": -float(executed[2]),
            "success": success,
            "failed": failed,
            "reason": text,
            "reason_code": code,
            "steps": self.steps,
            "executed_action": executed.tolist(),
            "expert_action": list(expert),
            "clamped": verdict.clamped,
            "link_latency": state.latency if state is not before else math.nan,
            "discard": discard,
        }
        return state.obs.astype(float), reward, terminated, truncated, info

    def _retreat(self) -> None:
        """Stop, then pull the pegs back along +Z (best effort: a dead link is logged)."""
        pose = self.state.pose if self.state is not None else np.zeros(6)
        self.stop_pose = np.array(pose)
        try:
            self.link.stop()
            for m in self.safety.retreat_motion(pose):
                try:
                    self._move(m)
                except SensorFault as exc:  # the motion ran: go on with the retreat
                    self.state = exc.state
        except LinkError as exc:
            log.error("retreat failed: %s; the robot holds its pose (check it)", exc)

    def close(self) -> None:
        self.link.close()
