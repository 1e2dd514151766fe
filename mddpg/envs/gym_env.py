"""gymnasium front ends: :class:`PegInHoleEnv` (one environment, scalar fast path) and
:class:`PegInHoleVectorEnv` (N environments, the batched numpy core, next-step autoreset).

Observation: the paper's 12 raw values ``[Px, Py, Pz, Ox, Oy, Oz, Fx, Fy, Fz, Mx, My, Mz]`` (mm,
deg, N, Nm); ``obs_low``/``obs_high`` (from the task's ``bounds``) and :meth:`normalize` map them
to [-1, 1]. Action: the action map's space (the P controller's revision ``a`` in ``[-b, b]^6`` by
default). ``reset(options={"pose": [...]})`` starts from an exact pose, ``options={"start":
"robustness"}`` from a named start condition.

Info keys after a step: ``depth`` (mm, min over pegs), ``peg_depth``, ``f_max``, ``m_max`` (N,
Nm, measured), ``prev_f_max``, ``prev_m_max`` (previous step's), ``dz`` (executed z translation
towards the goal, mm, positive = deeper), ``success``, ``failed``, ``reason`` (text, the same
type in both front ends: ``""``, ``"success"``, ``"force_limit"``, ``"moment_limit"``,
``"max_steps"``; an array of them in the vector env), ``reason_code`` (its index in
:data:`mddpg.envs.REASONS`, for fast counting), ``steps``, ``executed_action`` and
``expert_action`` (what the zero revision would execute, ``a_e``). A task with a compliant mount
(``contact.mount``) adds ``solve_converged``, ``solve_residual`` (max residual / tolerance; <= 1
converged) and ``solve_iters`` (contact evaluations) of the step's equilibrium solve; its
observation's pose is the commanded flange pose and ``peg_pose`` says where the pegs are.

Both front ends take the reward function as given (``reward_fn=None``: reward 0);
``gymnasium.make`` / ``make_vec`` give them the paper's fuzzy reward by default
(:mod:`mddpg.registration`). A wrong reset option raises :class:`mddpg.envs.EnvArgumentError`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from mddpg.envs.compliance import Mount, make_mount_solver, settle_start_one
from mddpg.envs.config import EnvArgumentError, TaskConfig
from mddpg.envs.sim import (
    REASON_ARRAY,
    REASONS,
    ActionMap,
    BatchedPegInHole,
    Geometry,
    RewardFn,
    StepData,
    forces_one_state,
    sample_start,
)
from mddpg.schema import describe, did_you_mean

__all__ = ["PegInHoleEnv", "PegInHoleVectorEnv"]

RESET_OPTIONS = ("pose", "start")


def _check_options(options: dict[str, Any] | None) -> dict[str, Any]:
    options = options or {}
    if not isinstance(options, dict):
        raise EnvArgumentError(
            "reset", "options", f"found {describe(options)}; allowed: a dict with keys pose, start"
        )
    for key in options:
        if key not in RESET_OPTIONS:
            raise EnvArgumentError(
                "reset options",
                str(key),
                f"unknown option; allowed: {', '.join(RESET_OPTIONS)}"
                f"{did_you_mean(key, RESET_OPTIONS)}",
            )
    return options


def _spaces(task: TaskConfig, amap: ActionMap):
    obs = gym.spaces.Box(-np.inf, np.inf, shape=(12,), dtype=np.float64)
    act = gym.spaces.Box(
        np.asarray(amap.low, float), np.asarray(amap.high, float), dtype=np.float64
    )
    return obs, act


class _Common:
    task: TaskConfig

    @property
    def obs_low(self) -> np.ndarray:
        return np.array(self.task.obs_low)

    @property
    def obs_high(self) -> np.ndarray:
        return np.array(self.task.obs_high)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Map raw observations to [-1, 1] with the task's bounds (values outside are clipped)."""
        lo, hi = self.obs_low, self.obs_high
        return np.clip(2.0 * (np.asarray(obs) - lo) / (hi - lo) - 1.0, -1.0, 1.0)


class PegInHoleEnv(_Common, gym.Env):
    """One environment; the step runs on Python floats (same expressions as the batched core)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: TaskConfig,
        action_map: ActionMap,
        reward_fn: RewardFn | None = None,
        mount_solver: str | None = None,
    ):
        """``mount_solver``: as :class:`mddpg.envs.sim.BatchedPegInHole`'s."""
        self.task = task
        self._mount_solver = mount_solver
        self.geom = Geometry.from_task(task)
        self.action_map = action_map
        self.reward_fn = reward_fn
        self.observation_space, self.action_space = _spaces(task, action_map)
        t = task
        self._lo = [float(x) for x in action_map.low]
        self._hi = [float(x) for x in action_map.high]
        self._act_std = [t.action_noise_translation] * 3 + [t.action_noise_rotation] * 3
        self._sens_std = [t.sensor_noise_force] * 3 + [t.sensor_noise_moment] * 3
        self._use_act = any(self._act_std)
        self._use_sens = t.sensor_noise_kind != "none" and any(self._sens_std)
        self._mult = t.sensor_noise_kind == "multiplicative"
        self.pose = [0.0] * 6
        self.in_hole = [-1.0] * task.n_pegs  # contact continuity (see mddpg.envs.contact)
        self.mount = Mount.from_task(task)  # None: rigid
        self._k = None if self.mount is None else self.mount.k.tolist()
        self.defl = [0.0] * 6  # mount deflection: pegs at pose + defl (compliant tasks)
        self._stiff = None  # contact stiffness (6, 6) at the pegs' pose, None without contact
        self.solver = None
        if self.mount is not None:  # the equilibrium solve (MDDPG_MOUNT_SOLVER)
            g = self.geom
            self.solver = make_mount_solver(self.mount, g.batch, g.pegs, mount_solver)
        self.fm = [0.0] * 6
        self.steps = 0
        self.f_max = self.m_max = 0.0
        self._rng = np.random.default_rng()

    def with_action_map(self, action_map: ActionMap) -> PegInHoleEnv:
        """The same task, reward and mount solver with another action map (e.g. the P
        controller's, for a ``direct`` policy's comparison row)."""
        return type(self)(self.task, action_map, self.reward_fn, self._mount_solver)

    def _measure(self, fm: list[float]) -> list[float]:
        if self._use_sens:
            z = self.np_random.standard_normal((1, 6))[0].tolist()
            if self._mult:
                fm = [f * (1.0 + n * s) for f, n, s in zip(fm, z, self._sens_std, strict=True)]
            else:
                fm = [f + n * s for f, n, s in zip(fm, z, self._sens_std, strict=True)]
        clip = self.task.force_z_clip
        if clip is not None:
            fm[2] = min(max(fm[2], clip[0]), clip[1])
        return fm

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = _check_options(options)
        p = sample_start(
            self.task, self.geom, self.np_random, 1, options.get("start"), options.get("pose")
        )
        self.pose = p[0].tolist()
        if self.mount is None:
            raw, depths, self.in_hole = forces_one_state(self.geom, self.pose)
        else:  # the start pose is the pegs' pose; the mount balances its contact
            out = settle_start_one(self.mount, self.geom.pegs, self.pose)
            self.pose, self.defl, raw, depths, self.in_hole, self._stiff = out
        self.fm = self._measure(raw)
        self.steps = 0
        self.f_max = max(abs(self.fm[0]), abs(self.fm[1]), abs(self.fm[2]))
        self.m_max = max(abs(self.fm[3]), abs(self.fm[4]), abs(self.fm[5]))
        info = {"depth": float(min(depths)), "f_max": self.f_max, "m_max": self.m_max}
        if self.mount is not None:
            info.update(solve_converged=True, solve_residual=0.0, solve_iters=0)
        return np.array(self.pose + self.fm), info

    @property
    def peg_pose(self) -> list[float]:
        """Where the pegs are: the commanded pose plus the mount's deflection."""
        return [p + d for p, d in zip(self.pose, self.defl, strict=True)]

    def step(self, action):
        t = self.task
        a = [
            h if v > h else (lo if v < lo else v)
            for v, lo, h in zip(np.asarray(action, float).tolist(), self._lo, self._hi, strict=True)
        ]
        ex, expert = self.action_map.map_one(a, self.fm)
        if self._use_act:
            z = self.np_random.standard_normal((1, 6))[0].tolist()
            ex = [e + n * s for e, n, s in zip(ex, z, self._act_std, strict=True)]
        pose = [p + e for p, e in zip(self.pose, ex, strict=True)]
        self.pose = pose
        if self.mount is None:
            raw, depths, self.in_hole = forces_one_state(self.geom, pose, ex, self.in_hole)
        else:
            sol = self.solver.one(pose, self.defl, self._stiff, ex, self.in_hole)
            self.defl, self._stiff, self.in_hole, depths = (
                sol.d,
                sol.stiffness,
                sol.now_in,
                sol.depths,
            )
            raw = [d * k for d, k in zip(sol.d, self._k, strict=True)]  # the mount's force K d
        fm = self._measure(raw)
        self.fm = fm
        self.steps += 1
        prev_f, prev_m = self.f_max, self.m_max
        self.f_max = f_max = max(abs(fm[0]), abs(fm[1]), abs(fm[2]))
        self.m_max = m_max = max(abs(fm[3]), abs(fm[4]), abs(fm[5]))
        depth = min(depths)
        over_f, over_m = f_max > t.max_force, m_max > t.max_moment
        failed = over_f or over_m
        success = depth >= t.goal_depth and not failed
        terminated = success or failed
        truncated = self.steps >= t.k_max and not terminated
        code = 1 if success else 2 if over_f else 3 if over_m else 4 if truncated else 0
        dz = -ex[2]
        if self.reward_fn is None:
            reward = 0.0
        else:
            data = StepData(
                np.array([depth]),
                np.array([dz]),
                np.array([f_max]),
                np.array([m_max]),
                np.array([success]),
                np.array([failed]),
                np.array([self.steps]),
                t.k_max,
                t.goal_depth,
                np.array([ex]),
                np.array([fm[:3]]),
                np.array([fm[3:]]),
            )
            reward = float(np.asarray(self.reward_fn(data)).reshape(-1)[0])
        info = {
            "depth": depth,
            "peg_depth": depths,
            "f_max": f_max,
            "m_max": m_max,
            "prev_f_max": prev_f,
            "prev_m_max": prev_m,
            "dz": dz,
            "success": success,
            "failed": failed,
            "reason": REASONS[code],
            "reason_code": code,
            "steps": self.steps,
            "executed_action": ex,
            "expert_action": expert,
        }
        if self.mount is not None:
            info.update(
                solve_converged=bool(sol.converged),
                solve_residual=sol.residual,
                solve_iters=sol.iters,
            )
        return np.array(pose + fm), reward, terminated, truncated, info


class PegInHoleVectorEnv(_Common, VectorEnv):
    """N environments in one numpy call per step; next-step autoreset (gymnasium >= 1.0).

    After a step that ends an environment, the next call to :meth:`step` resets it (its action is
    ignored, reward 0, terminated/truncated False) and returns its first observation.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: TaskConfig,
        action_map: ActionMap,
        num_envs: int = 1,
        reward_fn: RewardFn | None = None,
    ):
        self.task = task
        self.num_envs = int(num_envs)
        self.sim = BatchedPegInHole(task, action_map, self.num_envs, reward_fn)
        obs, act = _spaces(task, action_map)
        self.single_observation_space, self.single_action_space = obs, act
        self.observation_space = gym.vector.utils.batch_space(obs, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(act, self.num_envs)
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._start: str | None = None
        self._pose = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = _check_options(options)
        if seed is not None:
            self.action_space.seed(seed)
        self._start, self._pose = options.get("start"), options.get("pose")
        obs, info = self.sim.reset(seed=seed, mode=self._start, pose=self._pose)
        self._done[:] = False
        return obs, info

    def step(self, actions):
        done = self._done
        obs, rew, term, trunc, info = self.sim.step(actions)
        if done.any():
            # next-step autoreset: the environments that ended last step start afresh instead,
            # and their info describes that fresh start, not the step that was thrown away
            robs, rinfo = self.sim.reset(mask=done, mode=self._start, pose=self._pose)
            obs[done] = robs[done]
            rew[done] = 0.0
            term = term & ~done
            trunc = trunc & ~done
            info = _info_after_reset(info, rinfo, done)
        info["reason"] = REASON_ARRAY[info["reason_code"]]
        self._done = term | trunc
        return obs, rew, term, trunc, info


def _info_after_reset(info: dict, reset_info: dict, done: np.ndarray) -> dict:
    """``info`` of a batched step with the entries of the ``done`` environments replaced by
    their reset state: depths and forces of the start, no success or failure, no motion."""
    out = {}
    for key, value in info.items():
        value = np.array(value, copy=True)
        if key in reset_info:
            value[done] = reset_info[key][done]
        elif key in ("prev_f_max", "prev_m_max"):
            value[done] = reset_info[key[5:]][done]
        else:  # success, failed, reason_code, steps, dz, executed_action, expert_action
            value[done] = 0
        out[key] = value
    return out
