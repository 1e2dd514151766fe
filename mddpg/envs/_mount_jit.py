"""The compliant mount's equilibrium solve compiled with numba: a loop over the environments.

The same algorithm as :func:`mddpg.envs.compliance.solve_one` (the reference, with the same
decisions) on the same contact expressions as :func:`mddpg.envs.contact.peg_contact`, written out
for one peg in plain float arithmetic (no fast-math: the contact values are those of the scalar
path to the last bit, up to the trigonometric functions). Only the contact stiffness ``S`` (a
sum in another order) and the 6x6 solves (Gaussian elimination without pivoting, as the batched
reference's :func:`mddpg.envs.compliance._solve6`) differ from the references by rounding.

Import this module only where a task has a mount: importing it loads numba (about 0.5 s), and
the first call compiles (or loads from numba's cache: ``NUMBA_CACHE_DIR`` if set, else the
``__pycache__`` beside this file if writable, else the user's cache directory, e.g.
``~/.cache/numba``; see :func:`mddpg.envs.compliance.make_mount_solver`).

Entry points: :func:`solve_batch` (one environment: a batch of one) and
:func:`solve_batch_parallel`, both over :func:`solve_range`, whose loop body is one
environment's whole solve (not a function of its own: a call with two dozen array arguments per
environment cost a third of the time; the contact kernel is inlined by numba for the same
reason). Layouts: ``geo`` (K, 16) per-peg constants in the column order
of :data:`GEO_FIELDS`; stiffnesses (N, 6, 6); ``ctx`` (K, :data:`NCTX`) per peg the values of
the last contact evaluation that its stiffness pieces are made of (the ``parts`` of
:func:`mddpg.envs.contact.peg_contact`, built by :func:`stiffness` only where a Newton step
follows).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# fmt: off
GEO_FIELDS = ("r", "R", "H", "zc", "c", "Rc", "E", "Ea", "mu", "L", "hx", "hy", "qx", "qy", "h",
              "ib")
# fmt: on
"""Columns of ``geo``: the :class:`mddpg.envs.contact.PegGeometry` fields."""

_TINY = 1e-12
_INF = math.inf
_S2 = 1.0 / math.sqrt(2.0)
_DEG = math.pi / 180.0
FREE_STEPS = 8  # as mddpg.envs.compliance.FREE_STEPS (checked there at import)
NCTX = 31  # values per peg that the stiffness is made of (peg_contact -> stiffness)
CHUNK = 64  # environments per task of the parallel loop (one scratch set each)

_JIT = {"cache": True, "error_model": "numpy"}
_INLINE = {**_JIT, "inline": "always"}  # inlined into the caller by numba (its calls cost)


@njit(**_INLINE)
def peg_contact(geo, k, lx, ly, lz, px, py, pz, ux, uy, uz, vu, was_in, ctx):
    """:func:`mddpg.envs.contact.peg_contact` for peg ``k`` (scalar backend): returns ``(fx,
    fy, fz, mx, my, mz, depth, now_in)`` and writes into ``ctx[k]`` (:data:`NCTX`) the values
    its stiffness pieces are made of."""
    g = geo[k]
    r, R, H, zc, c, Rc = g[0], g[1], g[2], g[3], g[4], g[5]
    E, Ea, mu, L, hx, hy, ib = g[6], g[7], g[8], g[9], g[10], g[11], g[15]
    cx, cy, cz = px + lx, py + ly, pz + lz
    fs = -1.0 if vu > 0.0 else (1.0 if vu < 0.0 else 0.0)
    # ---- lower contact
    ex, ey = cx - hx, cy - hy
    inv = 1.0 / max(math.sqrt(ex * ex + ey * ey), _TINY)
    ie = inv
    nx, ny = ex * inv, ey * inv
    t = nx * ux + ny * uy
    wx, wy, wz = nx - t * ux, ny - t * uy, -t * uz
    kk = r / max(math.sqrt(wx * wx + wy * wy + wz * wz), _TINY)
    wx, wy, wz = wx * kk, wy * kk, wz * kk
    qx, qy, z2 = ex + wx, ey + wy, cz + wz
    r2 = math.sqrt(qx * qx + qy * qy)
    inv = 1.0 / max(r2, _TINY)
    n2x, n2y = qx * inv, qy * inv
    rho = R + min(max(z2 - zc, 0.0), c)
    d_wall = r2 - R if z2 <= zc else _INF
    d_ch = (r2 - R - (z2 - zc)) * _S2 if c > 0.0 else _INF
    d_top = H - z2 if r2 >= Rc else _INF
    d_side = min(d_wall, d_ch)
    inside = (r2 > rho) if z2 < H else False
    if was_in < 0.0:
        top = d_top <= d_side
    elif was_in > 0.0:
        top = False
    else:
        top = r2 >= Rc
    d2 = (d_top if top else d_side) if inside else 0.0
    met_face = top if inside else False
    if was_in > 0.0:
        entered = True
    elif was_in < 0.0:
        entered = not met_face
    else:
        entered = r2 < Rc
    now_in = (1.0 if entered else 0.0) if z2 < H else 0.0
    if top:
        kz, kl = 1.0, 0.0
    elif d_ch < d_wall:
        kz, kl = _S2, _S2
    else:
        kz, kl = 0.0, 1.0
    # ---- upper contact
    s = (zc - cz) / uz
    ax, ay = ex + s * ux, ey + s * uy
    inv = 1.0 / max(math.sqrt(ax * ax + ay * ay), _TINY)
    ia = inv
    mx_, my_ = ax * inv, ay * inv
    t = mx_ * ux + my_ * uy
    vx, vy, vz = mx_ - t * ux, my_ - t * uy, -t * uz
    kk = r / max(math.sqrt(vx * vx + vy * vy + vz * vz), _TINY)
    vx, vy, vz = vx * kk, vy * kk, vz * kk
    s1 = (zc - cz - vz) / uz
    gx, gy = ex + vx + s1 * ux, ey + vy + s1 * uy
    r1 = math.sqrt(gx * gx + gy * gy)
    inv = 1.0 / max(r1, _TINY)
    n1x, n1y = gx * inv, gy * inv
    d1 = (max(r1 - R, 0.0) if s1 < L else 0.0) if s1 > 0.0 else 0.0
    if met_face:
        d1 = 0.0
    # ---- line contact on one side
    same = n1x * n2x + n1y * n2y > 0.0
    keep1 = d1 >= d2
    wb = min(max(0.5 + (d1 - d2) * ib, 0.0), 1.0) if ib > 0.0 else (1.0 if keep1 else 0.0)
    d1o, d2o = d1, d2
    if same:
        d1 = d1 * wb
        d2 = d2 * (1.0 - wb)
    # ---- bottom
    sxy = math.sqrt(max(1.0 - uz * uz, 0.0))
    db = max(-(cz - r * sxy), 0.0)
    # ---- forces
    E2 = Ea if kl < 1.0 else E
    f1, f2, fb = E * d1, E2 * d2, Ea * db
    fr = mu * fs * (f1 + (0.0 if top else f2))
    f1x, f1y = -f1 * n1x, -f1 * n1y
    f2x, f2y, f2z = -f2 * kl * n2x, -f2 * kl * n2y, f2 * kz
    frx, fry, frz = fr * ux, fr * uy, fr * uz
    fx = f1x + f2x + frx
    fy = f1y + f2y + fry
    fz = f2z + fb + frz
    # ---- moments
    a1x, a1y, a1z = lx + vx + s1 * ux, ly + vy + s1 * uy, lz + vz + s1 * uz
    a2x, a2y, a2z = lx + wx, ly + wy, lz + wz
    fr1 = mu * fs * f1
    fr2 = fr - fr1
    g1x, g1y, g1z = f1x + fr1 * ux, f1y + fr1 * uy, fr1 * uz
    g2x, g2y, g2z = f2x + fr2 * ux, f2y + fr2 * uy, f2z + fr2 * uz
    mx = (a1y * g1z - a1z * g1y) + (a2y * g2z - a2z * g2y) + ly * fb
    my = (a1z * g1x - a1x * g1z) + (a2z * g2x - a2x * g2z) - lx * fb
    mz = (a1x * g1y - a1y * g1x) + (a2x * g2y - a2y * g2x)
    # ---- what the stiffness needs (:func:`stiffness`; only where a Newton step follows)
    cv = ctx[k]
    cv[0] = ux
    cv[1] = uy
    cv[2] = uz
    cv[3] = mu * fs
    cv[4] = 1.0 if top else 0.0
    cv[5] = n1x
    cv[6] = n1y
    cv[7] = kl
    cv[8] = n2x
    cv[9] = n2y
    cv[10] = kz
    cv[11] = 1.0 if same else 0.0
    cv[12] = wb
    cv[13] = d1o
    cv[14] = d2o
    cv[15] = E2
    cv[16] = a1x
    cv[17] = a1y
    cv[18] = a1z
    cv[19] = a2x
    cv[20] = a2y
    cv[21] = a2z
    cv[22] = lx
    cv[23] = ly
    cv[24] = lz
    cv[25] = s
    cv[26] = db
    cv[27] = f1
    cv[28] = f2
    cv[29] = ia
    cv[30] = ie
    return fx, fy, fz, mx * 1e-3, my * 1e-3, mz * 1e-3, H - cz, now_in


@njit(**_INLINE)
def contact(geo, x0, x1, x2, x3, x4, x5, m0, m1, m2, was_in, e, dn, ctx):
    """:func:`mddpg.envs.contact.contact_one` at the pose ``x`` (mm, deg) with this step's
    translation ``m`` (mm) and ``was_in[e]`` (K,): returns ``[F, M]`` (6 floats), writes the
    depths and "in the hole" flags into ``dn[0]``, ``dn[1]`` (K,), the stiffness values into
    ``ctx`` (K, NCTX)."""
    a, b, gam = x3 * _DEG, x4 * _DEG, x5 * _DEG
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    cg, sg = math.cos(gam), math.sin(gam)
    r00 = cg * cb
    r01 = cg * sb * sa - sg * ca
    r02 = cg * sb * ca + sg * sa
    r10 = sg * cb
    r11 = sg * sb * sa + cg * ca
    r12 = sg * sb * ca - cg * sa
    r20 = -sb
    r21 = cb * sa
    r22 = cb * ca
    vu = m0 * r02 + m1 * r12 + m2 * r22
    fx = fy = fz = mx = my = mz = 0.0
    for k in range(geo.shape[0]):
        qx, qy, h = geo[k, 12], geo[k, 13], geo[k, 14]
        lx = r00 * qx + r01 * qy - r02 * h
        ly = r10 * qx + r11 * qy - r12 * h
        lz = r20 * qx + r21 * qy - r22 * h
        o = peg_contact(geo, k, lx, ly, lz, x0, x1, x2, r02, r12, r22, vu, was_in[e, k], ctx)
        fx += o[0]
        fy += o[1]
        fz += o[2]
        mx += o[3]
        my += o[4]
        mz += o[5]
        dn[0, k] = o[6]
        dn[1, k] = o[7]
    return fx, fy, fz, mx, my, mz


@njit(**_INLINE)
def _piece(S, q, e, n, t, a, c):
    """``S[q] += r s^T``, ``r = e [t; 1e-3 a x t]``, ``s = [n; DEG c x n]`` (``_rows``)."""
    r = (
        e * t[0],
        e * t[1],
        e * t[2],
        e * (a[1] * t[2] - a[2] * t[1]) * 1e-3,
        e * (a[2] * t[0] - a[0] * t[2]) * 1e-3,
        e * (a[0] * t[1] - a[1] * t[0]) * 1e-3,
    )
    sv = _svec(n, c)
    for i in range(6):
        for j in range(6):
            S[q, i, j] += r[i] * sv[j]


@njit(**_INLINE)
def _mpiece(S, q, f, x, y, n, c):
    """``S[q, 3:] += v s^T``, ``v = 1e-3 f (x x y)``, ``s = [n; DEG c x n]`` (``_mrows``)."""
    f = f * 1e-3
    v = (f * (x[1] * y[2] - x[2] * y[1]), f * (x[2] * y[0] - x[0] * y[2]),
         f * (x[0] * y[1] - x[1] * y[0]))  # fmt: skip
    sv = _svec(n, c)
    for i in range(3):
        for j in range(6):
            S[q, 3 + i, j] += v[i] * sv[j]


@njit(**_INLINE)
def _svec(n, c):
    return (
        n[0],
        n[1],
        n[2],
        (c[1] * n[2] - c[2] * n[1]) * _DEG,
        (c[2] * n[0] - c[0] * n[2]) * _DEG,
        (c[0] * n[1] - c[1] * n[0]) * _DEG,
    )


@njit(**_JIT)
def stiffness(geo, ctx, S, q):
    """``S[q]`` (6, 6), the contact stiffness: the pieces of
    :func:`mddpg.envs.contact.peg_contact` (``parts``) from the values in ``ctx``, summed as
    :func:`mddpg.envs.compliance.contact_stiffness_one` does (pieces of stiffness 0 skipped)."""
    for i in range(6):
        for j in range(6):
            S[q, i, j] = 0.0
    for k in range(geo.shape[0]):
        g, v = geo[k], ctx[k]
        r, E, Ea, ib = g[0], g[6], g[7], g[15]
        ux, uy, uz, mfs, top, n1x, n1y, kl, n2x, n2y, kz = (v[0], v[1], v[2], v[3], v[4] > 0.0,
            v[5], v[6], v[7], v[8], v[9], v[10])  # fmt: skip
        same, wb, d1o, d2o, E2 = v[11] > 0.0, v[12], v[13], v[14], v[15]
        a1, a2, l0 = (v[16], v[17], v[18]), (v[19], v[20], v[21]), (v[22], v[23], v[24])
        s, db, f1, f2, ia, ie = v[25], v[26], v[27], v[28], v[29], v[30]
        m2 = 0.0 if top else mfs
        n1 = (-n1x, -n1y, (n1x * ux + n1y * uy) / uz)
        t1 = (mfs * ux - n1x, mfs * uy - n1y, mfs * uz)
        n2 = (-kl * n2x, -kl * n2y, kz)
        t2 = (n2[0] + m2 * ux, n2[1] + m2 * uy, n2[2] + m2 * uz)
        band = ((wb < 1.0) if wb > 0.0 else False) if same else False
        sl1 = d1o * ib if band else 0.0
        sl2 = d2o * ib if band else 0.0
        w1 = wb if same else 1.0
        w2 = 1.0 - wb if same else 1.0
        up = (0.0, 0.0, 1.0)
        tau1, tau2 = (n1y, -n1x, 0.0), (n2y, -n2x, 0.0)
        c1 = (l0[0] + s * ux, l0[1] + s * uy, l0[2] + s * uz)
        u = (ux, uy, uz)
        # moment-only terms first, then the others (the order of contact_stiffness_one)
        e = f1  # rim arm
        if e != 0.0:
            _mpiece(S, q, e, u, t1, u, a1)
        e = -r * min(ia, 200.0) * f1  # rim circle
        if e != 0.0:
            _mpiece(S, q, e, tau1, t1, tau1, c1)
        e = (-r * min(ie, 200.0) if kl > 0.0 else 0.0) * f2  # lower circle
        if e != 0.0:
            _mpiece(S, q, e, tau2, t2, tau2, l0)
        e = E * (w1 + sl1) if d1o > 0.0 else 0.0  # rim
        if e != 0.0:
            _piece(S, q, e, n1, t1, a1, a1)
        e = E2 * (w2 + sl2) if d2o > 0.0 else 0.0  # lower
        if e != 0.0:
            _piece(S, q, e, n2, t2, a2, a2)
        e = Ea if db > 0.0 else 0.0  # bottom
        if e != 0.0:
            _piece(S, q, e, up, up, l0, l0)
        e = min(f1 * ia, E)  # rim tangent
        if e != 0.0:
            _piece(S, q, e, tau1, tau1, a1, c1)
        e = min(f2 * kl * ie, E2)  # lower tangent
        if e != 0.0:
            _piece(S, q, e, tau2, tau2, a2, l0)
        e = -E * sl1  # rim cross
        if e != 0.0:
            _piece(S, q, e, n2, t1, a1, a2)
        e = -E2 * sl2  # lower cross
        if e != 0.0:
            _piece(S, q, e, n1, t2, a2, a1)


# rows of the work array ``wk`` (8, 6): Newton iterate, base and step, best iterate and its
# residual, the residual and right-hand side of the current one (one row spare)
_TRIAL, _BASE, _STEP, _BEST, _BESTG, _G, _RHS = 0, 1, 2, 3, 4, 5, 6
# matrices of ``mats`` (2, 6, 6): the contact stiffness of the iterate, the elimination's work
_SN, _LU = 0, 1


@njit(**_JIT)
def solve6(k, src, q, mats, wk, rb, rx):
    """``(diag(k) + src[q]) x = b`` with ``b = wk[rb]``, ``x -> wk[rx]`` (6,): Gaussian
    elimination without pivoting, in the order of :func:`mddpg.envs.compliance._solve6`
    (``mats[_LU]`` and ``wk[rb]`` are overwritten)."""
    for i in range(6):
        for j in range(6):
            mats[_LU, i, j] = src[q, i, j]
        mats[_LU, i, i] += k[i]
    for p in range(6):
        for i in range(p + 1, 6):
            f = mats[_LU, i, p] / mats[_LU, p, p]
            for j in range(p + 1, 6):
                mats[_LU, i, j] -= f * mats[_LU, p, j]
            wk[rb, i] -= f * wk[rb, p]
    for p in range(5, -1, -1):
        acc = 0.0
        for j in range(p + 1, 6):
            acc += mats[_LU, p, j] * wk[rx, j]
        wk[rx, p] = (wk[rb, p] - acc) / mats[_LU, p, p]


@njit(**_JIT)
def _outputs(n, nk):
    return (
        np.empty((n, 6)),
        np.empty((n, 6)),
        np.empty((n, nk)),
        np.empty((n, nk)),
        np.empty((n, 6, 6)),
        np.empty(n, dtype=np.bool_),
        np.empty(n),
        np.empty(n, dtype=np.int64),
    )


@njit(**_JIT)
def solve_range(k, tol, max_iter, geo, xc, d0, S0, ex, was_in, out, lo, hi):
    """Environments ``lo`` to ``hi - 1``, each as :func:`mddpg.envs.compliance.solve_one`:
    from ``xc[e]``, ``d0[e]``, ``ex[e]`` (6,), ``S0[e]`` (6, 6), ``was_in[e]`` (K,) into row
    ``e`` of ``out = (d, w, depths, now_in, S, converged, residual, iters)``."""
    nk = geo.shape[0]
    wk, mats = np.empty((7, 6)), np.empty((2, 6, 6))  # scratch: rows _TRIAL..., _SN, _LU
    ctx, dn = np.empty((nk, NCTX)), np.empty((2, nk))  # the last evaluation's per-peg values
    d, w, dep, nin, S, conv, res, iters = out
    for e in range(lo, hi):
        has_s = False
        for i in range(6):
            for j in range(6):
                S[e, i, j] = S0[e, i, j]
                if S0[e, i, j] != 0.0:
                    has_s = True
            wk[_TRIAL, i] = d0[e, i]
        if has_s:  # predictor from the last step's stiffness
            for i in range(6):
                acc = 0.0
                for j in range(6):
                    acc += S0[e, i, j] * ex[e, j]
                wk[_RHS, i] = acc
            solve6(k, S0, e, mats, wk, _RHS, _STEP)
            for i in range(6):
                wk[_TRIAL, i] -= wk[_STEP, i]
        merit = _INF
        best_r = _INF
        lam = 1.0
        it = 0
        m0, m1, m2 = ex[e, 0], ex[e, 1], ex[e, 2]
        for it in range(1, max_iter + 1):  # noqa: B007 (the count is returned)
            x0, x1, x2 = (
                xc[e, 0] + wk[_TRIAL, 0],
                xc[e, 1] + wk[_TRIAL, 1],
                xc[e, 2] + wk[_TRIAL, 2],
            )
            x3, x4, x5 = (
                xc[e, 3] + wk[_TRIAL, 3],
                xc[e, 4] + wk[_TRIAL, 4],
                xc[e, 5] + wk[_TRIAL, 5],
            )
            ww = contact(geo, x0, x1, x2, x3, x4, x5, m0, m1, m2, was_in, e, dn, ctx)
            m_new = 0.0
            r_new = 0.0
            for i in range(6):
                gi = wk[_TRIAL, i] * k[i] - ww[i]
                wk[_G, i] = gi
                gs = gi / tol[i]
                m_new += gs * gs
                r_new = max(r_new, abs(gs))
            ok = m_new < merit
            if ok:
                merit = m_new
                best_r = r_new
                for i in range(6):
                    wk[_BEST, i] = wk[_TRIAL, i]
                    wk[_BESTG, i] = wk[_G, i]
                    w[e, i] = ww[i]
                for j in range(nk):
                    dep[e, j] = dn[0, j]
                    nin[e, j] = dn[1, j]
            if best_r <= 1.0 or it == max_iter:
                break
            stiffness(geo, ctx, mats, _SN)
            if ok:
                for i in range(6):
                    for j in range(6):
                        S[e, i, j] = mats[_SN, i, j]
            if it < FREE_STEPS:
                for i in range(6):
                    wk[_BASE, i] = wk[_TRIAL, i]
                    wk[_RHS, i] = -wk[_G, i]
                lam = 1.0
                solve6(k, mats, _SN, mats, wk, _RHS, _STEP)
            elif ok or it == FREE_STEPS:
                for i in range(6):
                    wk[_BASE, i] = wk[_BEST, i]
                    wk[_RHS, i] = -wk[_BESTG, i]
                lam = 1.0
                solve6(k, S, e, mats, wk, _RHS, _STEP)
            else:
                lam *= 0.5
            for i in range(6):
                wk[_TRIAL, i] = wk[_BASE, i] + lam * wk[_STEP, i]
        for i in range(6):
            d[e, i] = wk[_BEST, i]
        conv[e] = best_r <= 1.0
        res[e] = best_r
        iters[e] = it


@njit(**_JIT)
def solve_batch(k, tol, max_iter, geo, xc, d0, S0, ex, was_in):
    """N environments one after the other: ``xc``, ``d0``, ``ex`` (N, 6), ``S0`` (N, 6, 6),
    ``was_in`` (N, K); returns ``(d, w, depths, now_in, S, converged, residual, iters)``, ``S``
    (N, 6, 6) (:class:`mddpg.envs.compliance.Solved` has it as (6, 6, N): a transposed view)."""
    out = _outputs(xc.shape[0], geo.shape[0])
    solve_range(k, tol, max_iter, geo, xc, d0, S0, ex, was_in, out, 0, xc.shape[0])
    return out


@njit(cache=True, error_model="numpy", parallel=True)
def solve_batch_parallel(k, tol, max_iter, geo, xc, d0, S0, ex, was_in):
    """:func:`solve_batch` over numba's threads, :data:`CHUNK` environments per task."""
    n = xc.shape[0]
    out = _outputs(n, geo.shape[0])
    for c in prange((n + CHUNK - 1) // CHUNK):
        hi = min(n, (c + 1) * CHUNK)
        solve_range(k, tol, max_iter, geo, xc, d0, S0, ex, was_in, out, c * CHUNK, hi)
    return out
