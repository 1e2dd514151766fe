"""A compliant mount: the pegs settle where the mount's spring balances the contact (issue 8).

State: the commanded flange pose ``X_c`` (6,) (what the robot moves by the executed action and
reports) and the mount deflection ``d`` (6,) ``[mm, mm, mm, deg, deg, deg]``; the pegs are at
``X_p = X_c + d`` (the spring acts at the tool point O', base-frame axes). Per step the
quasi-static equilibrium

    G(d) = K d - W(X_c + d) = 0,   K = diag(contact.mount.stiffness)  [N/mm, Nm/deg]

is solved, ``W = [F, M]`` the contact wrench on the pegs (:mod:`mddpg.envs.contact`, the step's
``was_in`` and friction direction fixed during the solve). The sensor reads the mount's force
``K d`` (= ``W`` at equilibrium).

Solve (both paths, same decisions): the contact is piecewise-linear springs, so its stiffness
``S = -dW/dX`` is known in closed form from the active contacts: ``E_c [t_c; a_c x t_c]
[n_c; c_c x n_c]^T`` per contact (normal ``n``, force direction ``t`` with friction, point ``a``;
moments in Nm, angles in deg), plus the geometric terms of a peg in a tight hole (a lateral
force turns with its normal as the axis moves sideways, its point slides round the peg) and the
coupling of the two ends of a line contact (:data:`mddpg.envs.contact.LINE_BLEND`). A step
first predicts ``d`` from the previous step's ``S`` (``d' = d - (K + S)^-1 S e`` for the
executed increment ``e``), then evaluates the contact; while the residual exceeds ``tol`` it
takes Newton steps ``-(K + S)^-1 G``: the first :data:`FREE_STEPS` whatever they give (a step
over a kink may raise the residual once), then from the best iterate, halved until the residual
``sum (G / tol)^2`` decreases; at most ``max_iter`` contact evaluations. Free motion costs one
evaluation. An environment that does not converge keeps its best iterate and is flagged
(``converged`` False, ``residual`` > 1); the sensor then reads that iterate's ``K d``.

``residual`` is ``max_i |G_i| / tol_i`` over the six components (<= 1: converged).

Two implementations of the solve (:func:`make_mount_solver`, the env variable
:data:`SOLVER_ENV`): ``compiled`` (the default where numba is installed), a numba loop over the
environments whose body is one environment's whole solve (:mod:`mddpg.envs._mount_jit`), and
``numpy``, the reference here (:func:`solve_batch`, :func:`solve_one`). They take the same
decisions; their numbers differ by rounding only (the stiffness summed in another order; the
reference's one-environment path solves the 6x6 systems with LAPACK, the compiled one as
:func:`_solve6`; tests/envs/test_compliance_compiled.py). ``parallel`` runs the compiled loop on
numba's threads. Rigid tasks never reach this module's solve (nor import numba).
"""

from __future__ import annotations

import importlib.util
import math
import os
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mddpg.envs.config import TaskConfig
from mddpg.envs.contact import NUMPY, contact_batch, contact_one, rotation

__all__ = [
    "SOLVER_ENV",
    "SOLVERS",
    "Mount",
    "MountSolver",
    "make_mount_solver",
    "mount_solver_kind",
    "Solved",
    "contact_stiffness_one",
    "settle_start_batch",
    "settle_start_one",
    "solve_batch",
    "solve_one",
    "warm_up",
]

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class Mount:
    """The mount of a task: stiffness ``k`` (6,) [N/mm, Nm/deg], tolerance ``tol`` (6,) [N, Nm],
    ``max_iter`` contact evaluations per solve."""

    k: np.ndarray
    tol: np.ndarray
    max_iter: int

    @classmethod
    def from_task(cls, t: TaskConfig) -> Mount | None:
        """The task's mount, None for a rigid one (``contact.mount: null``)."""
        if t.mount_stiffness is None:
            return None
        tf, tm = t.mount_tol
        return cls(
            np.array(t.mount_stiffness, float), np.array([tf] * 3 + [tm] * 3), t.mount_max_iter
        )


class Solved(NamedTuple):
    """One solve's result (batched: leading dimension N; scalar: lists and floats)."""

    d: Any  # deflection (N, 6)
    wrench: Any  # contact [F, M] at the pegs' pose (N, 6)
    depths: Any  # per-peg depth (N, K)
    now_in: Any  # per-peg "in the hole" (N, K)
    stiffness: Any  # contact stiffness S at the pegs' pose (6, 6, N) (scalar: (6, 6) or None)
    converged: Any  # (N,) bool
    residual: Any  # (N,) max |G_i| / tol_i
    iters: Any  # (N,) contact evaluations


# ---------------------------------------------------------------------- contact stiffness
def _rows(part):
    """``r = e [t; 1e-3 a x t]`` and ``s = [n; DEG c x n]`` of one contact (components)."""
    e, (nx, ny, nz), (tx, ty, tz), (ax, ay, az), (cx, cy, cz) = part
    r = (
        e * tx,
        e * ty,
        e * tz,
        e * (ay * tz - az * ty) * 1e-3,
        e * (az * tx - ax * tz) * 1e-3,
        e * (ax * ty - ay * tx) * 1e-3,
    )
    s = (
        nx,
        ny,
        nz,
        (cy * nz - cz * ny) * _DEG,
        (cz * nx - cx * nz) * _DEG,
        (cx * ny - cy * nx) * _DEG,
    )
    return r, s


def _mrows(part):
    """A moment-only term: ``v = coef 1e-3 (x x y)`` (3) and ``s = [n; DEG c x n]`` (6)."""
    f, (xx, xy, xz), (yx, yy, yz), n, c = part
    f = f * 1e-3
    v = (f * (xy * yz - xz * yy), f * (xz * yx - xx * yz), f * (xx * yy - xy * yx))
    return v, _rows((1.0, n, n, c, c))[1]


def _peg_count(part) -> int:
    """K, the pegs of a part's arrays (the first entry, the stiffness, is an array (K, m))."""
    return np.shape(part[0])[0]


def _stiffness_batch(kparts, m: int) -> np.ndarray:
    """``S`` (6, 6, m) from the kernel's parts (arrays of shape (K, m) or floats); parts that
    touch in none of the m environments are skipped."""
    parts, mparts = kparts
    S = np.zeros((6, 6, m))
    mlive = [p for p in mparts if np.any(p[0])]
    if mlive:  # moment-only terms: rows 3-5
        nk = _peg_count(mlive[0])
        V = np.empty((3, len(mlive), nk, m))
        C = np.empty((6, len(mlive), nk, m))
        for j, part in enumerate(mlive):
            v, c = _mrows(part)
            for i in range(6):
                if i < 3:
                    V[i, j] = v[i]
                C[i, j] = c[i]
        S[3:] = np.einsum("ipm,jpm->ijm", V.reshape(3, -1, m), C.reshape(6, -1, m))
    live = [p for p in parts if np.any(p[0])]
    if not live:
        return S
    nk = _peg_count(live[0])
    R = np.empty((6, len(live), nk, m))
    C = np.empty((6, len(live), nk, m))
    for j, part in enumerate(live):
        r, c = _rows(part)
        for i in range(6):
            R[i, j] = r[i]
            C[i, j] = c[i]
    return S + np.einsum("ipm,jpm->ijm", R.reshape(6, -1, m), C.reshape(6, -1, m))


def contact_stiffness_one(parts_per_peg) -> np.ndarray:
    """``S`` (6, 6) of one pose from :func:`mddpg.envs.contact.contact_one`'s parts; contacts
    that do not touch cost nothing (one small matrix product over the touching ones)."""
    rs, cs = [], []
    for parts, mparts in parts_per_peg:
        for part in mparts:
            if part[0] != 0.0:
                v, c = _mrows(part)
                rs.append((0.0, 0.0, 0.0, *v))
                cs.append(c)
        for part in parts:
            if part[0] != 0.0:
                r, c = _rows(part)
                rs.append(r)
                cs.append(c)
    if not rs:
        return np.zeros((6, 6))
    return np.array(rs).T @ np.array(cs)


def _solve6(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``A x = b`` for a batch: ``A`` (6, 6, m), ``b`` (6, m) -> ``x`` (6, m). Gaussian
    elimination without pivoting: ``A = K + S`` is, up to the diagonal scaling of moments and
    angles, symmetric positive definite (friction adds a small asymmetric part)."""
    A = A.copy()
    b = b.copy()
    for k in range(6):
        f = A[k + 1 :, k] / A[k, k]
        A[k + 1 :, k + 1 :] -= f[:, None] * A[k, None, k + 1 :]
        b[k + 1 :] -= f * b[k]
    x = np.empty_like(b)
    for k in range(5, -1, -1):
        x[k] = (b[k] - (A[k, k + 1 :] * x[k + 1 :]).sum(axis=0)) / A[k, k]
    return x


def _rot(pose: np.ndarray):
    return rotation(NUMPY, pose[:, 3], pose[:, 4], pose[:, 5], np.cos, np.sin)


# ---------------------------------------------------------------------- batched solve
FREE_STEPS = 8
"""Evaluations of plain Newton steps before the backtracking starts: a step that leaves a kink of
the piecewise-linear contact (a contact switching on or off) may raise the residual once on the
way to the solution, so the first steps are taken whatever they give (the best iterate is kept)."""


SCALAR_TAIL = 4
"""At most this many environments left: :func:`solve_batch` finishes them one by one."""


def solve_batch(
    mount: Mount,
    gb,
    xc: np.ndarray,
    d: np.ndarray,
    S: np.ndarray,
    executed: np.ndarray,
    was_in: np.ndarray,
    pegs=None,
) -> Solved:
    """Equilibrium of N environments: commanded poses ``xc`` (N, 6) after the executed
    increment ``executed`` (N, 6), previous deflections ``d`` (N, 6) and contact stiffnesses
    ``S`` (6, 6, N) (environments last: the 6x6 algebra runs on contiguous rows), ``was_in``
    (N, K). ``gb`` the batched peg geometry; ``pegs`` the per-peg float geometry: given, the
    last few environments (:data:`SCALAR_TAIL`) finish on :func:`solve_one` (the same
    algorithm from the same inputs; a numpy call on a handful of environments costs as much as
    on thousands)."""
    n = xc.shape[0]
    d_in, S_in = d, S
    k, tol = mount.k, mount.tol
    K = np.diag(k)[:, :, None]
    d = np.array(d, dtype=float)
    motion = executed[:, :3]
    # predictor from the last step's stiffness (only where there was contact)
    # (where there was none, S = 0 and the correction is exactly 0)
    d -= _solve6(K + S, np.einsum("ijm,mj->im", S, executed)).T
    nk = was_in.shape[1]
    # best iterate so far (returned) and the Newton step being tried from ``base``
    best = d.copy()
    W = np.zeros((n, 6))
    depths = np.zeros((n, nk))
    now_in = np.zeros((n, nk))
    S_out = np.array(S, dtype=float)  # kept where the first evaluation converges
    merit = np.full(n, np.inf)
    res = np.full(n, np.inf)
    iters = np.zeros(n, dtype=np.int64)
    conv = np.zeros(n, dtype=bool)
    base = d.copy()
    step = np.zeros((n, 6))
    lam = np.ones(n)
    idx = None  # all environments
    trial = d
    for it in range(1, mount.max_iter + 1):
        x = xc + trial if idx is None else xc[idx] + trial
        mo, wi = (motion, was_in) if idx is None else (motion[idx], was_in[idx])
        # the parts (for S) at the first evaluation; later only where a Newton step follows
        w, dep, nin, *parts = contact_batch(gb, _rot(x), x, mo, wi, idx is None)
        g = trial * k - w
        gs = g / tol
        m_new = (gs * gs).sum(axis=1)
        r_new = np.abs(gs).max(axis=1)
        if idx is None:  # the first evaluation: every environment, every value taken
            idx = np.arange(n)
            best, W, depths, now_in, merit, res = trial.copy(), w, dep, nin, m_new, r_new
            iters[:] = 1
            conv = r_new <= 1.0
            ok = np.ones(n, dtype=bool)
        else:
            iters[idx] = it
            ok = m_new < merit[idx]
            a = idx[ok]
            if a.size:
                best[a] = trial[ok]
                W[a], depths[a], now_in[a] = w[ok], dep[ok], nin[ok]
                merit[a], res[a] = m_new[ok], r_new[ok]
                conv[a] = r_new[ok] <= 1.0
        going = ~conv[idx]
        if not going.any() or it == mount.max_iter:
            break
        if pegs is not None and going.sum() <= SCALAR_TAIL:
            for j in idx[going].tolist():
                Sj = S_in[:, :, j]
                one = solve_one(
                    mount,
                    pegs,
                    xc[j].tolist(),
                    d_in[j].tolist(),
                    Sj if Sj.any() else None,
                    executed[j].tolist(),
                    was_in[j].tolist(),
                )
                best[j], W[j], depths[j], now_in[j] = one.d, one.wrench, one.depths, one.now_in
                S_out[:, :, j] = 0.0 if one.stiffness is None else one.stiffness
                conv[j], res[j], iters[j] = one.converged, one.residual, one.iters
            break
        # the contact stiffness, only where a Newton step follows (the others keep the last one)
        if parts and going.all():
            Sn = _stiffness_batch(parts[0], idx.size)
        elif parts and 2 * going.sum() > going.size:
            Sn = _stiffness_batch(parts[0], idx.size)[:, :, going]
        else:  # a few left: their parts again (cheaper than cutting every array of the parts)
            j = idx[going]
            xj = x[going]
            pj = contact_batch(gb, _rot(xj), xj, motion[j], was_in[j], True)[3]
            Sn = _stiffness_batch(pj, j.size)
        okg = ok[going]
        S_out[:, :, idx[going][okg]] = Sn[:, :, okg]
        idx, ok, trial, g = idx[going], okg, trial[going], g[going]
        if it < FREE_STEPS:  # plain Newton from the trial
            base[idx] = trial
            step[idx] = -_solve6(K + Sn, g.T).T
            lam[idx] = 1.0
        else:  # Newton from the best iterate, halved until it improves
            new = ok | (it == FREE_STEPS)
            fresh = idx[new]
            if fresh.size:
                base[fresh] = best[fresh]
                gb_ = (best[fresh] * k - W[fresh]).T
                step[fresh] = -_solve6(K + S_out[:, :, fresh], gb_).T
                lam[fresh] = 1.0
            lam[idx[~new]] *= 0.5
        trial = base[idx] + lam[idx, None] * step[idx]
    return Solved(best, W, depths, now_in, S_out, conv, res, iters)


# ---------------------------------------------------------------------- one environment
def solve_one(
    mount: Mount,
    pegs,
    xc: list[float],
    d: list[float],
    S: np.ndarray | None,
    executed: list[float],
    was_in: list[float],
) -> Solved:
    """:func:`solve_batch` for one environment (``pegs`` one float geometry per peg; ``S`` (6, 6)
    or None for no contact); the same decisions, lists and floats."""
    k, tol = mount.k.tolist(), mount.tol.tolist()
    Kd = np.diag(mount.k)
    motion = executed[:3]
    if S is not None:
        d = (np.array(d) - np.linalg.solve(Kd + S, S @ np.array(executed))).tolist()
    trial = base = d
    merit = math.inf
    best = None
    S_best = S  # kept where the first evaluation converges
    step = [0.0] * 6
    lam = 1.0
    it = 0
    for it in range(1, mount.max_iter + 1):  # noqa: B007 (the count is returned)
        x = [a + b for a, b in zip(xc, trial, strict=True)]
        w, dep, nin, parts = contact_one(pegs, x, motion, was_in, True)
        g = [di * ki - wi for di, ki, wi in zip(trial, k, w, strict=True)]
        gs = [gi / ti for gi, ti in zip(g, tol, strict=True)]
        m_new = sum(v * v for v in gs)
        r_new = max(abs(v) for v in gs)
        ok = m_new < merit
        if ok:
            merit = m_new
            best = (trial, w, dep, nin, r_new, g)
        if best[4] <= 1.0 or it == mount.max_iter:
            break
        Sn = contact_stiffness_one(parts)
        if ok:
            S_best = Sn
        if it < FREE_STEPS:
            base, lam = trial, 1.0
            step = np.linalg.solve(Kd + Sn, -np.array(g)).tolist()
        elif ok or it == FREE_STEPS:
            base, lam = best[0], 1.0
            step = np.linalg.solve(Kd + S_best, -np.array(best[5])).tolist()
        else:
            lam *= 0.5
        trial = [c + lam * s for c, s in zip(base, step, strict=True)]
    d_best, w, dep, nin, r, _ = best
    if S_best is not None and not S_best.any():
        S_best = None
    return Solved(d_best, w, dep, nin, S_best, r <= 1.0, r, it)


# ---------------------------------------------------------------------- starts
def settle_start_batch(mount: Mount, gb, pegs_pose: np.ndarray):
    """A start: the pegs at ``pegs_pose`` (m, 6) (a start pose is where the pegs are), the mount
    deflected to balance their contact, ``d = W / K`` (exact equilibrium, no solve). Returns
    ``(X_c, d, W, depths, now_in, S)``."""
    p = np.asarray(pegs_pose, dtype=float)
    w, dep, nin, parts = contact_batch(gb, _rot(p), p, np.zeros((p.shape[0], 3)), None, True)
    d = w / mount.k
    return p - d, d, w, dep, nin, _stiffness_batch(parts, p.shape[0])


def settle_start_one(mount: Mount, pegs, pegs_pose: list[float]):
    """:func:`settle_start_batch` for one environment (lists; ``S`` None without contact)."""
    w, dep, nin, parts = contact_one(pegs, pegs_pose, (0.0, 0.0, 0.0), None, True)
    d = [wi / ki for wi, ki in zip(w, mount.k.tolist(), strict=True)]
    S = contact_stiffness_one(parts)
    xc = [p - di for p, di in zip(pegs_pose, d, strict=True)]
    return xc, d, w, dep, nin, (S if S.any() else None)


# ---------------------------------------------------------------------- implementations
SOLVER_ENV = "MDDPG_MOUNT_SOLVER"
"""Environment variable choosing the solve: ``compiled``, ``parallel`` or ``numpy`` (unset: the
default of :func:`mount_solver_kind`); read when an environment is built."""

SOLVERS = ("compiled", "parallel", "numpy")


def mount_solver_kind(kind: str | None = None) -> str:
    """The solve to use: ``kind`` if given, else :data:`SOLVER_ENV`, else ``compiled`` where
    numba is installed and ``numpy`` where not. Raises ``RuntimeError`` for an unknown name, or
    a compiled kind without numba."""
    source = "kind" if kind is not None else SOLVER_ENV
    choice = (kind if kind is not None else os.environ.get(SOLVER_ENV, "")).strip().lower()
    if choice not in ("", *SOLVERS):
        raise RuntimeError(f"{source}={choice!r}; allowed: {', '.join(SOLVERS)} (or unset)")
    has_numba = importlib.util.find_spec("numba") is not None
    if not choice:
        return "compiled" if has_numba else "numpy"
    if choice != "numpy" and not has_numba:
        raise RuntimeError(f"{source}={choice}: numba is not installed; allowed here: numpy")
    return choice


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass
class MountSolver:
    """The equilibrium solve of one task's mount, in the implementation ``kind`` (see
    :data:`SOLVERS`); the compiled one loads numba and compiles (or loads numba's cache) at the
    first call. ``gb`` the batched peg geometry, ``pegs`` one float geometry per peg."""

    mount: Mount
    gb: Any
    pegs: tuple
    kind: str
    _geo: np.ndarray | None = field(default=None, repr=False)

    def _compiled(self):
        """The compiled module (imported here, at the first solve) and the packed geometry."""
        from mddpg.envs import _mount_jit

        if self._geo is None:
            if _mount_jit.FREE_STEPS != FREE_STEPS:  # the compiled copy of the constant
                raise AssertionError("mddpg.envs._mount_jit.FREE_STEPS != FREE_STEPS")
            fields = _mount_jit.GEO_FIELDS
            self._geo = np.array([[float(getattr(p, f)) for f in fields] for p in self.pegs])
        return _mount_jit

    def batch(self, xc, d, S, executed, was_in) -> Solved:
        """:func:`solve_batch` (``S`` (6, 6, N); the compiled kinds return theirs as a view of
        an (N, 6, 6) array, which they read back without a copy)."""
        if self.kind == "numpy":
            return solve_batch(self.mount, self.gb, xc, d, S, executed, was_in, self.pegs)
        jit = self._compiled()
        fn = jit.solve_batch_parallel if self.kind == "parallel" else jit.solve_batch
        m = self.mount
        args = (_f64(a) for a in (xc, d, np.transpose(S, (2, 0, 1)), executed, was_in))
        out = fn(m.k, m.tol, m.max_iter, self._geo, *args)
        dd, w, dep, nin, Sn, conv, res, iters = out
        return Solved(dd, w, dep, nin, Sn.transpose(1, 2, 0), conv, res, iters)

    def one(self, xc, d, S, executed, was_in) -> Solved:
        """:func:`solve_one` (lists and floats; ``S`` (6, 6) or None); both compiled kinds run
        the serial loop on a batch of one."""
        if self.kind == "numpy":
            return solve_one(self.mount, self.pegs, xc, d, S, executed, was_in)
        jit = self._compiled()
        m = self.mount
        S0 = _ZERO166 if S is None else _f64(S)[None]
        one = [_f64(a)[None] for a in (xc, d, executed, was_in)]
        out = jit.solve_batch(m.k, m.tol, m.max_iter, self._geo, one[0], one[1], S0, *one[2:])
        dd, w, dep, nin, Sn, conv, res, it = out
        Sn = Sn[0] if Sn.any() else None
        lists = (dd[0].tolist(), w[0].tolist(), dep[0].tolist(), nin[0].tolist())
        return Solved(*lists, Sn, bool(conv[0]), float(res[0]), int(it[0]))


_ZERO166 = np.zeros((1, 6, 6))


def make_mount_solver(mount: Mount, gb, pegs, kind: str | None = None) -> MountSolver:
    """The solve of a task's mount (``kind`` see :func:`mount_solver_kind`). Nothing is
    compiled here: a compiled kind compiles at its first solve, so rigid tasks and builds that
    never step pay nothing. numba caches the compiled code (``NUMBA_CACHE_DIR`` if set, else
    the ``__pycache__`` beside :mod:`mddpg.envs._mount_jit` if writable, else the user's cache
    directory): a later process loads it instead of compiling."""
    return MountSolver(mount, gb, tuple(pegs), mount_solver_kind(kind))


def warm_up(parallel: bool = False) -> float:
    """Compile the compiled solve now (or load it from numba's cache) instead of at the first
    compliant step; one compilation serves every task (any number of pegs). ``parallel`` also
    the threaded loop. Returns the seconds it took: about 8 s of CPU the first time on this
    project's machines, well under 1 s from the cache. For a process that must not stall at its
    first step (a CI run before its tests, a robot server before it listens)."""
    import time

    t0 = time.perf_counter()
    from mddpg.envs import _mount_jit as jit

    k, z6, z66 = np.ones(6), np.zeros((1, 6)), np.zeros((1, 6, 6))
    args = (k, k, 1, np.zeros((1, len(jit.GEO_FIELDS))), z6, z6, z66, z6, np.zeros((1, 1)))
    jit.solve_batch(*args)
    if parallel:
        jit.solve_batch_parallel(*args)
    return time.perf_counter() - t0
