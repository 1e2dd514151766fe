"""The quasi-static multiple peg-in-hole simulator: batched numpy core and a scalar fast path.

One step (both paths, same order of operations):

1. the policy action ``a`` (N, 6) is clipped to the action map's ``[low, high]``;
2. the injected :class:`ActionMap` turns it into the executed pose increment
   ``[dx, dy, dz (mm), ax, ay, az (deg)]`` in the base frame from the last measured ``[F, M]``
   (for the P controller: Eqs. 6-7 plus a per-step clamp);
3. Gaussian action noise is added (robot execution, Section V-B);
4. the pose is updated: ``P += d``, ``O += alpha`` (rotations about O'; the fixed-axis angles are
   incremented, exact to first order for the small per-step rotations);
5. contact forces at the new pose (:mod:`mddpg.envs.contact`), then sensor noise (Eq. 24
   additive, or the authors' multiplicative) and an optional clip of Fz;
   With a compliant mount (``contact.mount``, :mod:`mddpg.envs.compliance`) step 4 moves the
   commanded flange pose and step 5 solves where the pegs settle; the sensor reads the mount's
   force and the observation's pose is the commanded one;
6. depth, success (every peg at the goal depth), failure (a force or moment component beyond the
   safety limits) and truncation at K_max; the reward from the injected ``reward_fn`` (0 without:
   this core and :mod:`mddpg.envs.gym_env` take the reward as given; ``gymnasium.make`` defaults
   to the paper's fuzzy reward, see :mod:`mddpg.registration`).

Random numbers: per step one ``standard_normal((N, 6))`` draw for the action noise (only if its
std is not zero) followed by one for the sensor noise (only if enabled), from one
``numpy.random.Generator``; with N = 1 the scalar path draws exactly the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from mddpg.envs.compliance import Mount, make_mount_solver, settle_start_batch
from mddpg.envs.config import TaskConfig, TaskConfigError, check_start_option, show
from mddpg.envs.contact import LINE_BLEND, NUMPY, PegGeometry, contact_batch, contact_one, rotation

__all__ = [
    "ActionMap",
    "StepData",
    "RewardFn",
    "Geometry",
    "forces_batch",
    "forces_batch_state",
    "forces_one",
    "forces_one_state",
    "sample_start",
    "BatchedPegInHole",
    "REASONS",
]

REASONS = ("", "success", "force_limit", "moment_limit", "max_steps")
"""Why an episode ended: ``info["reason"]`` (text) and ``info["reason_code"]`` (the index here;
0 = still running)."""
REASON_ARRAY = np.array(REASONS)


@runtime_checkable
class ActionMap(Protocol):
    """Maps the policy's action to the executed pose increment.

    ``low``/``high``: bounds (6,) of the policy action space. ``map(a, fm)`` with ``a`` (N, 6)
    and the measured ``fm = [F, M]`` (N, 6) returns ``(executed (N, 6), expert (N, 6))`` where
    ``expert`` is what the zero action would execute (the P controller's ``a_e``; zeros for a
    direct map). ``map_one`` does the same for one environment with sequences of 6 floats and
    must give the same numbers.
    """

    low: np.ndarray
    high: np.ndarray

    def map(self, a: np.ndarray, fm: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def map_one(
        self, a: Sequence[float], fm: Sequence[float]
    ) -> tuple[list[float], list[float]]: ...


class StepData(NamedTuple):
    """What a batched reward function sees after a step. Arrays have leading dimension N."""

    depth: np.ndarray  # (N,) mm, minimum over pegs
    dz: np.ndarray  # (N,) mm, executed z translation towards the goal (positive = deeper)
    f_max: np.ndarray  # (N,) N, max |F_i| (measured)
    m_max: np.ndarray  # (N,) Nm, max |M_i| (measured)
    success: np.ndarray  # (N,) bool
    failed: np.ndarray  # (N,) bool
    steps: np.ndarray  # (N,) int, steps taken in the episode including this one
    k_max: int
    goal_depth: float
    executed: np.ndarray  # (N, 6) executed action [mm, deg]
    force: np.ndarray  # (N, 3) measured F (N)
    moment: np.ndarray  # (N, 3) measured M (Nm)


RewardFn = Callable[[StepData], np.ndarray]


@dataclass(frozen=True)
class Geometry:
    """Per-peg constants for both backends, built from a :class:`TaskConfig`: ``batch`` holds
    arrays of shape (K, 1), ``pegs`` one float namespace per peg."""

    batch: PegGeometry
    pegs: tuple[PegGeometry, ...]

    @classmethod
    def from_task(cls, t: TaskConfig) -> Geometry:
        pegs = []
        for k in range(t.n_pegs):
            qx, qy = t.peg_xy[k]
            hx, hy = qx + t.hole_offsets[k][0], qy + t.hole_offsets[k][1]
            R = 0.5 * t.hole_diameter[k]
            pegs.append(
                PegGeometry(
                    r=0.5 * t.peg_diameter[k],
                    R=R,
                    H=t.hole_depth,
                    c=t.chamfer,
                    zc=t.hole_depth - t.chamfer,
                    Rc=R + t.chamfer,
                    E=t.stiffness,
                    Ea=t.stiffness if t.axial_stiffness is None else t.axial_stiffness,
                    ib=0.0 if t.mount_stiffness is None else 0.5 / LINE_BLEND,
                    mu=t.friction,
                    L=t.peg_length[k],
                    hx=hx,
                    hy=hy,
                    qx=qx,
                    qy=qy,
                    h=t.tool_point_height,
                )
            )
        keys = vars(pegs[0]).keys()
        batch = PegGeometry(**{k: np.array([[vars(p)[k]] for p in pegs]) for k in keys})
        return cls(batch=batch, pegs=tuple(pegs))


def _rot_np(pose: np.ndarray):
    return rotation(NUMPY, pose[:, 3], pose[:, 4], pose[:, 5], np.cos, np.sin)


def forces_batch(
    geom: Geometry, pose: np.ndarray, motion: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free ``[F, M]`` (N, 6) and per-peg depth (N, K) at ``pose`` (N, 6), each tip's
    surface inferred from its least penetration (a start pose: no history).

    ``motion`` (N, 3): this step's translation (mm), sets the friction direction (none if None).
    """
    fm, depths, _ = forces_batch_state(geom, pose, motion)
    return fm, depths


def forces_batch_state(
    geom: Geometry,
    pose: np.ndarray,
    motion: np.ndarray | None = None,
    was_in: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`forces_batch` with contact continuity: ``was_in`` (N, K) says which tips were in
    their holes before the step (None: unknown, inferred); also returns the new flags (N, K)."""
    pose = np.asarray(pose, dtype=float)
    if motion is None:
        motion = np.zeros((pose.shape[0], 3))
    return contact_batch(geom.batch, _rot_np(pose), pose, motion, was_in)


def forces_one(
    geom: Geometry, pose: Sequence[float], motion: Sequence[float] = (0.0, 0.0, 0.0)
) -> tuple[list[float], list[float]]:
    """Scalar path of :func:`forces_batch` for one pose: ``([F, M] (6), depths (K))``."""
    fm, depths, _ = forces_one_state(geom, pose, motion)
    return fm, depths


def forces_one_state(
    geom: Geometry,
    pose: Sequence[float],
    motion: Sequence[float] = (0.0, 0.0, 0.0),
    was_in: Sequence[float] | None = None,
) -> tuple[list[float], list[float], list[float]]:
    """Scalar path of :func:`forces_batch_state`: ``([F, M] (6), depths (K), now_in (K))``."""
    return contact_one(geom.pegs, pose, motion, was_in)


def sample_start(
    task: TaskConfig,
    geom: Geometry,
    rng: np.random.Generator,
    n: int,
    mode: str | None = None,
    pose: Sequence[float] | None = None,
) -> np.ndarray:
    """Start poses (n, 6).

    ``random`` (the paper's "random initial pose in a limited range where contact is detected"):
    ``Px, Py ~ U(-xy, xy)``, tips ``U(depth)`` mm below the top face, ``Oi ~ U(-angles_i,
    angles_i)``; a pose is kept if its noise-free max force component is at least ``min_force``
    and below the safety limits; the others are redrawn, at most ``max_tries`` rounds, else
    :class:`TaskConfigError` naming the start keys. ``robustness`` (Section VI-B): coaxial pose
    at ``robustness.depth``, then rotated by ``rotate_z`` deg about base Z through O' and shifted
    ``shift_y`` mm along Y. ``exact``: ``pose`` (or ``start.pose``) for every environment. A
    ``pose`` given wins over ``mode``; a wrong ``mode`` or ``pose`` raises
    :class:`mddpg.envs.EnvArgumentError`.
    """
    mode, p = check_start_option(task, mode, pose)
    if p is not None:
        return np.tile(np.array(p, dtype=float), (n, 1))
    if mode == "search":
        return search_starts(task, geom, rng, n)
    if mode == "robustness":
        if task.robust_after != "search":
            return perturbed_start(
                task, np.tile(np.array(task.nominal_pose(task.robust_depth)), (n, 1))
            )
        return lift_into_range(task, geom, perturbed_start(task, search_starts(task, geom, rng, n)))
    out = np.empty((n, 6))
    todo = np.arange(n)
    lim = np.array([task.start_xy, task.start_xy, 0.0, *task.start_angles])
    base = np.array(task.nominal_pose(0.0))
    for _ in range(task.start_max_tries):
        m = todo.size
        p = base + rng.uniform(-1.0, 1.0, size=(m, 6)) * lim
        p[:, 2] -= rng.uniform(task.start_depth[0], task.start_depth[1], size=m)
        f, mm = _noise_free(geom, p)
        ok = (f >= task.start_min_force) & (f < task.max_force) & (mm < task.max_moment)
        out[todo[ok]] = p[ok]
        todo = todo[~ok]
        if todo.size == 0:
            return out
    t = task
    raise TaskConfigError(
        t.source,
        "start",
        f"no start pose in contact (noise-free max |F| >= start.min_force = {t.start_min_force:g}"
        f" N, below episode.max_force = {t.max_force:g} N and episode.max_moment = "
        f"{t.max_moment:g} Nm) in start.max_tries = {t.start_max_tries} rounds, found "
        f"start.xy = {t.start_xy:g} mm, start.depth = {show(t.start_depth)} mm, start.angles = "
        f"{show(t.start_angles)} deg; allowed: ranges that reach contact (widen start.xy, "
        "start.depth or start.angles, lower start.min_force or raise start.max_tries)",
    )


def _noise_free(geom: Geometry, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """max |F| (N) and max |M| (Nm) per pose of ``p`` (m, 6), noise-free."""
    if len(p) == 1:  # one environment: the scalar path is ~10x faster and gives the same values
        fm = np.array([forces_one(geom, p[0].tolist())[0]])
    else:
        fm, _ = forces_batch(geom, p)
    return np.abs(fm[:, :3]).max(axis=1), np.abs(fm[:, 3:]).max(axis=1)


def search_starts(task: TaskConfig, geom: Geometry, rng: np.random.Generator, n: int) -> np.ndarray:
    """Start poses (n, 6) found by the search phase of Section VI-A (``start.search``): from an
    approach pose above the holes with a positional and orientation error, descend ``step`` mm
    per step plus a constant noise drawn once per search, until the noise-free max |F| reaches
    ``force_range[0]``; keep the pose if max |F| <= ``force_range[1]`` and max |M| is below the
    moment limit, else search again (at most ``start.max_tries`` rounds)."""
    s = task.start_search
    if s is None:  # the schema requires start.search for this mode; a TaskConfig built by hand
        raise TaskConfigError(task.source, "start.search", "missing; the search start needs it")
    lo, hi = s.force_range
    err = np.array([s.xy, s.xy, 0.0, *s.angles])
    amp = np.array(s.noise)
    base = np.array(task.nominal_pose(-s.height))
    out = np.empty((n, 6))
    todo = np.arange(n)
    for _ in range(task.start_max_tries):
        m = todo.size
        p = base + rng.uniform(-1.0, 1.0, size=(m, 6)) * err
        step = rng.uniform(-1.0, 1.0, size=(m, 6)) * amp
        step[:, 2] -= s.step
        searching = np.ones(m, dtype=bool)
        found = np.zeros(m, dtype=bool)
        for _k in range(s.max_steps):
            idx = np.flatnonzero(searching)
            if idx.size == 0:
                break
            p[idx] += step[idx]
            f, mom = _noise_free(geom, p[idx])
            hit = f >= lo
            found[idx[hit & (f <= hi) & (mom < task.max_moment)]] = True
            searching[idx[hit]] = False  # stopped: kept if in range, else searched again
        out[todo[found]] = p[found]
        todo = todo[~found]
        if todo.size == 0:
            return out
    raise TaskConfigError(
        task.source,
        "start.search",
        f"no search reached contact within force_range = {show(s.force_range)} N in "
        f"max_steps = {s.max_steps} steps of {s.step:g} mm from height = {s.height:g} mm, in "
        f"start.max_tries = {task.start_max_tries} rounds; allowed: a search that reaches "
        "contact (raise max_steps or force_range[1], lower height or the noise)",
    )


def lift_into_range(task: TaskConfig, geom: Geometry, poses: np.ndarray) -> np.ndarray:
    """Raise perturbed search starts along Z by the search step until the noise-free max |F|
    is within ``start.search.force_range[1]`` (the rotation of the robustness test pushes pegs
    that sat in their chamfers into the material; the robot would ride up)."""
    s = task.start_search
    p = np.array(poses, dtype=float)
    for _ in range(s.max_steps):
        f, mom = _noise_free(geom, p)
        high = (f > s.force_range[1]) | (mom >= task.max_moment)
        if not high.any():
            return p
        p[high, 2] += s.step
    raise TaskConfigError(
        task.source,
        "start.robustness",
        f"the perturbed search start stays above force_range[1] = {s.force_range[1]:g} N after "
        f"rising {s.max_steps} x {s.step:g} mm; allowed: a smaller rotate_z or shift_y",
    )


def perturbed_start(task: TaskConfig, base: np.ndarray) -> np.ndarray:
    """The robustness perturbation of Section VI-B applied to start poses ``base`` (n, 6):
    rotate ``rotate_z`` deg about base Z through ``pivot`` (the tool point when null), then
    shift ``shift_y`` mm along base Y."""
    p = np.array(base, dtype=float)
    theta = np.deg2rad(task.robust_rotate_z)
    if task.robust_pivot is not None:
        cx, cy = task.robust_pivot
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        p[:, 0] = cx + np.cos(theta) * dx - np.sin(theta) * dy
        p[:, 1] = cy + np.sin(theta) * dx + np.cos(theta) * dy
    p[:, 5] += task.robust_rotate_z
    p[:, 1] += task.robust_shift_y
    return p


class BatchedPegInHole:
    """N environments stepped at once (numpy). State arrays have leading dimension N."""

    def __init__(
        self,
        task: TaskConfig,
        action_map: ActionMap,
        num_envs: int = 1,
        reward_fn: RewardFn | None = None,
        seed: int | None = None,
        mount_solver: str | None = None,
    ):
        """``mount_solver``: the compliant mount's solve, ``compiled``, ``parallel`` or
        ``numpy`` (None: ``MDDPG_MOUNT_SOLVER`` or the default, see
        :func:`mddpg.envs.compliance.mount_solver_kind`); unused by rigid tasks."""
        self.task = task
        self.geom = Geometry.from_task(task)
        self.action_map = action_map
        self.reward_fn = reward_fn
        self.n = int(num_envs)
        self.rng = np.random.default_rng(seed)
        self.pose = np.zeros((self.n, 6))
        self.fm = np.zeros((self.n, 6))
        self.steps = np.zeros(self.n, dtype=np.int64)
        self.f_max = np.zeros(self.n)
        self.m_max = np.zeros(self.n)
        self.peg_depth = np.zeros((self.n, task.n_pegs))  # mm, per peg
        self.in_hole = np.full((self.n, task.n_pegs), -1.0)  # contact continuity: 1 in, 0 out
        self.mount = Mount.from_task(task)  # None: rigid (the pegs at the commanded pose)
        self.solver = None  # the mount's equilibrium solve (compliant tasks)
        if self.mount is not None:
            self.defl = np.zeros((self.n, 6))  # mount deflection d: pegs at pose + defl
            self._stiff = np.zeros((6, 6, self.n))  # contact stiffness at the pegs' pose
            # the equilibrium solve (MDDPG_MOUNT_SOLVER; a compiled one compiles at its first use)
            g = self.geom
            self.solver = make_mount_solver(self.mount, g.batch, g.pegs, mount_solver)
        t = task
        self._act_std = np.array([t.action_noise_translation] * 3 + [t.action_noise_rotation] * 3)
        self._sens_std = np.array([t.sensor_noise_force] * 3 + [t.sensor_noise_moment] * 3)
        self._use_act = bool(self._act_std.any())
        self._use_sens = t.sensor_noise_kind != "none" and bool(self._sens_std.any())

    # ------------------------------------------------------------------ measurement
    def _measure(self, fm: np.ndarray) -> np.ndarray:
        t = self.task
        if self._use_sens:
            z = self.rng.standard_normal(fm.shape)
            if t.sensor_noise_kind == "additive":
                fm = fm + z * self._sens_std
            else:
                fm = fm * (1.0 + z * self._sens_std)
        if t.force_z_clip is not None:
            fm[:, 2] = np.clip(fm[:, 2], t.force_z_clip[0], t.force_z_clip[1])
        return fm

    def obs(self) -> np.ndarray:
        return np.concatenate([self.pose, self.fm], axis=1)

    @property
    def peg_pose(self) -> np.ndarray:
        """Where the pegs are (N, 6): the commanded pose plus the mount's deflection."""
        return self.pose if self.mount is None else self.pose + self.defl

    def reset(
        self,
        seed: int | None = None,
        mask: np.ndarray | None = None,
        mode: str | None = None,
        pose: Sequence[float] | None = None,
    ) -> tuple[np.ndarray, dict]:
        """Reset all environments (or those in the boolean ``mask``)."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        if idx.size:
            p = sample_start(self.task, self.geom, self.rng, idx.size, mode, pose)
            if self.mount is None:
                fm, depths, now_in = forces_batch_state(self.geom, p)
            else:  # the start pose is the pegs' pose; the mount balances its contact
                p, d, fm, depths, now_in, S = settle_start_batch(self.mount, self.geom.batch, p)
                self.defl[idx], self._stiff[:, :, idx] = d, S
            self.in_hole[idx] = now_in
            self.pose[idx] = p
            self.fm[idx] = self._measure(fm)
            self.steps[idx] = 0
            self.f_max[idx] = np.abs(self.fm[idx, :3]).max(axis=1)
            self.m_max[idx] = np.abs(self.fm[idx, 3:]).max(axis=1)
            self.peg_depth[idx] = depths
        info = {
            "depth": self.peg_depth.min(axis=1),
            "peg_depth": self.peg_depth.copy(),
            "f_max": self.f_max.copy(),
            "m_max": self.m_max.copy(),
        }
        if self.mount is not None:
            info["solve_converged"] = np.ones(self.n, dtype=bool)
            info["solve_residual"] = np.zeros(self.n)
            info["solve_iters"] = np.zeros(self.n, dtype=np.int64)
        return self.obs(), info

    # ------------------------------------------------------------------ step
    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One step of every environment: ``action`` (N, 6) -> ``(obs (N, 12), reward (N,),
        terminated (N,), truncated (N,), info)``; ``info["reason_code"]`` (N,) int8 indexes
        :data:`REASONS` (the gymnasium front ends add the text ``info["reason"]``)."""
        t = self.task
        a = np.minimum(np.maximum(action, self.action_map.low), self.action_map.high)
        executed, expert = self.action_map.map(a, self.fm)
        if self._use_act:
            executed = executed + self.rng.standard_normal(executed.shape) * self._act_std
        prev_f, prev_m = self.f_max, self.m_max
        self.pose = self.pose + executed
        if self.mount is None:
            fm, depths, self.in_hole = contact_batch(
                self.geom.batch, _rot_np(self.pose), self.pose, executed[:, :3], self.in_hole
            )
        else:
            sol = self.solver.batch(self.pose, self.defl, self._stiff, executed, self.in_hole)
            self.defl, self._stiff, self.in_hole, depths = (
                sol.d,
                sol.stiffness,
                sol.now_in,
                sol.depths,
            )
            fm = sol.d * self.mount.k  # the sensor reads the mount's spring force K d
        self.fm = self._measure(fm)
        self.steps = self.steps + 1
        afm = np.abs(self.fm)
        self.f_max = np.maximum(np.maximum(afm[:, 0], afm[:, 1]), afm[:, 2])
        self.m_max = np.maximum(np.maximum(afm[:, 3], afm[:, 4]), afm[:, 5])
        self.peg_depth = depths
        depth = depths.min(axis=1)
        over_f = self.f_max > t.max_force
        over_m = self.m_max > t.max_moment
        failed = over_f | over_m
        success = (depth >= t.goal_depth) & ~failed
        terminated = success | failed
        truncated = (self.steps >= t.k_max) & ~terminated
        code = np.select([success, over_f, over_m, truncated], [1, 2, 3, 4], default=0).astype(
            np.int8
        )
        dz = -executed[:, 2]
        if self.reward_fn is None:
            reward = np.zeros(self.n)
        else:
            data = StepData(
                depth,
                dz,
                self.f_max,
                self.m_max,
                success,
                failed,
                self.steps,
                t.k_max,
                t.goal_depth,
                executed,
                self.fm[:, :3],
                self.fm[:, 3:],
            )
            reward = np.asarray(self.reward_fn(data), dtype=float)
        info = {
            "depth": depth,
            "peg_depth": depths,
            "f_max": self.f_max,
            "m_max": self.m_max,
            "prev_f_max": prev_f,
            "prev_m_max": prev_m,
            "dz": dz,
            "success": success,
            "failed": failed,
            "reason_code": code,
            "steps": self.steps,
            "executed_action": executed,
            "expert_action": expert,
        }
        if self.mount is not None:
            info["solve_converged"] = sol.converged
            info["solve_residual"] = sol.residual
            info["solve_iters"] = sol.iters
        return self.obs(), reward, terminated, truncated, info
