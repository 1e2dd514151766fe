"""Closed-form point-contact model of rigid pegs in elastic holes (paper Section V, Eqs. 21-24).

Frames and signs: base frame at the bottom of the holes, Z up; hole ``k`` is a vertical cylinder of
radius ``R`` from z = 0 to z = H with an optional 45-degree chamfer of size ``c`` at its rim. The
pose is ``[Px, Py, Pz, Ox, Oy, Oz]``: the tool point O' in mm and fixed-axis angles in deg,
``R = Rz(Oz) @ Ry(Oy) @ Rx(Ox)``. Peg ``k``'s tip centre is ``P + R @ (qx, qy, -h)`` and its axis
``u = R @ e_z``. Forces and moments are those acting ON the pegs; moments are about O' in Nm.

For each peg-hole pair the points of largest penetration are found in closed form:

* lower contact: the point of the tip circle farthest from the hole axis, ``c + r w`` with ``w``
  the unit vector in the tip plane whose horizontal part points away from the axis (exact to first
  order in the tilt). If it lies inside the hole's material, its penetration is the distance to the
  nearest surface: wall (normal force horizontal, towards the axis), chamfer (normal at 45 deg) or
  top face (axial contact, normal +Z);
* upper contact: where the rim (the lower edge of the chamfer, z = H - c) meets the peg's side: the
  generator line farthest from the hole axis at that height; normal force horizontal;
* bottom: the lowest point of the tip circle below z = 0 (axial, normal +Z).

If the upper and lower contacts lie on the same side (a line contact along one generator), only
the one of larger penetration is kept: "the point with the largest deformation is the contact
point". On opposite sides (a tilted peg, two-point contact) both act.

Normal force ``E * delta`` (Eq. 21); friction ``mu * E * delta`` (Eq. 22) along the peg axis,
against the axial component of this step's translation, on wall, chamfer and rim contacts. The
top face, the chamfer and the bottom use the axial stiffness ``Ea`` (``contact.axial_stiffness``;
equal to ``E`` unless the task sets it), walls and rims ``E``.

With ``parts=True`` the kernel also returns, per contact (rim, lower point, bottom), its active
stiffness (0 where it does not touch), the unit normal ``n`` of the force on the peg, the force
direction ``t = n + friction`` and the contact point ``a`` relative to O' (mm): the pieces of the
contact's stiffness matrix ``dW/dX = -sum E [t; a x t] [n; c x n]^T`` that the mount's
equilibrium solve (:mod:`mddpg.envs.compliance`) needs.

The kernel :func:`peg_contact` is written once with elementwise operations and runs on two
backends: numpy arrays of shape (N, K) (:data:`NUMPY`) and Python floats (:data:`SCALAR`), so the
batched and the one-environment paths evaluate the same expressions.
"""

from __future__ import annotations

import math
import operator
from types import SimpleNamespace

import numpy as np

__all__ = [
    "LINE_BLEND",
    "NUMPY",
    "SCALAR",
    "PegGeometry",
    "peg_contact",
    "rotation",
    "contact_batch",
    "contact_one",
]

_TINY = 1e-12
_INF = math.inf
_S2 = 1.0 / math.sqrt(2.0)
_DEG = math.pi / 180.0
LINE_BLEND = 0.01
"""mm: with a compliant mount, a line contact (rim and tip on one side) hands its force from one
end to the other over ``|d1 - d2| < LINE_BLEND`` instead of jumping (rigid tasks: the jump)."""


def _sw(c, a, b):
    return a if c else b


def _ssign(x):
    return (x > 0.0) - (x < 0.0)


NUMPY = SimpleNamespace(
    sqrt=np.sqrt,
    where=np.where,
    maximum=np.maximum,
    minimum=np.minimum,
    sign=np.sign,
    not_=np.logical_not,
)
SCALAR = SimpleNamespace(
    sqrt=math.sqrt, where=_sw, maximum=max, minimum=min, sign=_ssign, not_=operator.not_
)


class PegGeometry(SimpleNamespace):
    """Per-peg constants: r, R, H, zc (rim height H - c), c, Rc (R + c), E, Ea (axial stiffness:
    top face, chamfer, bottom), mu, L, hx, hy, qx, qy, ib (1 / (2 LINE_BLEND) with a compliant
    mount, else 0).

    Values are floats (scalar backend) or arrays of shape (K,) (numpy backend).
    """


def rotation(B, ox, oy, oz, cos, sin):
    """Entries of ``R = Rz(oz) Ry(oy) Rx(ox)`` (angles in deg), row-major, as a 9-tuple."""
    a, b, g = ox * _DEG, oy * _DEG, oz * _DEG
    ca, sa, cb, sb, cg, sg = cos(a), sin(a), cos(b), sin(b), cos(g), sin(g)
    return (
        cg * cb,
        cg * sb * sa - sg * ca,
        cg * sb * ca + sg * sa,
        sg * cb,
        sg * sb * sa + cg * ca,
        sg * sb * ca - cg * sa,
        -sb,
        cb * sa,
        cb * ca,
    )


def peg_contact(B, g, lx, ly, lz, px, py, pz, ux, uy, uz, vu, was_in=-1.0, parts=False):
    """Force (N) and moment about O' (Nm) on one peg (or an (N, K) array of pegs).

    ``l = c - P``: tip centre relative to O' (mm); ``p = P`` (mm); ``u`` the peg axis; ``vu`` the
    axial component of this step's translation (mm), for the friction direction.
    ``was_in`` (contact continuity): 1 if the tip was in its hole before this step, 0 if not
    (above the top face or beside the hole), -1 if unknown (a start pose: inferred from the
    least penetration). A tip that was not in its hole and now penetrates over the top face
    meets the face (axial contact), however deep it was commanded; a tip that was in its hole
    meets only the wall or the chamfer (it cannot leave through a wall).
    Returns ``(fx, fy, fz, mx, my, mz, depth, now_in)``; depth = H - tip centre height (mm),
    ``now_in`` 1.0 / 0.0 for the tip in its hole after the step. With ``parts`` a ninth item
    ``(rim, lower, bottom, rim_tangent, lower_tangent, rim_cross, lower_cross)``, each
    ``(E_active, n, t, a, c)``: the stiffness (N/mm, 0 where inactive), the direction ``n``
    whose motion changes the force, the force direction ``t``, the force's point ``a`` and the
    point ``c`` whose motion counts (mm, relative to O'); a tenth item: moment-only terms
    ``(coef, x, y, n, c)``, each adding ``coef 1e-3 (x x y) [n; c x n]^T`` to the rows of M.
    """
    cx, cy, cz = px + lx, py + ly, pz + lz
    r, R, H, zc, E, mu = g.r, g.R, g.H, g.zc, g.E, g.mu
    fs = -B.sign(vu)  # friction sense along +u
    # ---- lower contact: tip circle point farthest from the hole axis
    ex, ey = cx - g.hx, cy - g.hy
    inv = 1.0 / B.maximum(B.sqrt(ex * ex + ey * ey), _TINY)
    ie = inv
    nx, ny = ex * inv, ey * inv
    t = nx * ux + ny * uy
    wx, wy, wz = nx - t * ux, ny - t * uy, -t * uz
    k = r / B.maximum(B.sqrt(wx * wx + wy * wy + wz * wz), _TINY)
    wx, wy, wz = wx * k, wy * k, wz * k
    qx, qy, z2 = ex + wx, ey + wy, cz + wz
    r2 = B.sqrt(qx * qx + qy * qy)
    inv = 1.0 / B.maximum(r2, _TINY)
    n2x, n2y = qx * inv, qy * inv
    rho = R + B.minimum(B.maximum(z2 - zc, 0.0), g.c)
    d_wall = B.where(z2 <= zc, r2 - R, _INF)
    d_ch = B.where(g.c > 0.0, (r2 - R - (z2 - zc)) * _S2, _INF)
    d_top = B.where(r2 >= g.Rc, H - z2, _INF)
    d_side = B.minimum(d_wall, d_ch)
    inside = B.where(z2 < H, r2 > rho, False)
    # contact continuity: which surface the penetrating point meets depends on where it came from
    top = B.where(was_in < 0.0, d_top <= d_side, B.where(was_in > 0.0, False, r2 >= g.Rc))
    d2 = B.where(inside, B.where(top, d_top, d_side), 0.0)
    met_face = B.where(inside, top, False)
    entered = B.where(was_in > 0.0, True, B.where(was_in < 0.0, B.not_(met_face), r2 < g.Rc))
    now_in = B.where(z2 < H, B.where(entered, 1.0, 0.0), 0.0)
    kz = B.where(top, 1.0, B.where(d_ch < d_wall, _S2, 0.0))
    kl = B.where(top, 0.0, B.where(d_ch < d_wall, _S2, 1.0))
    # ---- upper contact: rim (z = zc) against the generator farthest from the hole axis
    s = (zc - cz) / uz
    ax, ay = ex + s * ux, ey + s * uy
    inv = 1.0 / B.maximum(B.sqrt(ax * ax + ay * ay), _TINY)
    ia = inv
    mx_, my_ = ax * inv, ay * inv
    t = mx_ * ux + my_ * uy
    vx, vy, vz = mx_ - t * ux, my_ - t * uy, -t * uz
    k = r / B.maximum(B.sqrt(vx * vx + vy * vy + vz * vz), _TINY)
    vx, vy, vz = vx * k, vy * k, vz * k
    s1 = (zc - cz - vz) / uz
    gx, gy = ex + vx + s1 * ux, ey + vy + s1 * uy
    r1 = B.sqrt(gx * gx + gy * gy)
    inv = 1.0 / B.maximum(r1, _TINY)
    n1x, n1y = gx * inv, gy * inv
    d1 = B.where(s1 > 0.0, B.where(s1 < g.L, B.maximum(r1 - R, 0.0), 0.0), 0.0)
    # a peg standing on the top face is not in its hole: no rim contact on its side
    d1 = B.where(met_face, 0.0, d1)
    # ---- line contact on one side: keep the larger penetration only
    same = n1x * n2x + n1y * n2y > 0.0
    keep1 = d1 >= d2
    # with ``g.ib`` > 0 (a compliant mount) the force passes from one end of the generator to the
    # other over |d1 - d2| < 1 / (2 ib) (continuous, so the mount's equilibrium exists)
    wb = B.where(
        g.ib > 0.0,
        B.minimum(B.maximum(0.5 + (d1 - d2) * g.ib, 0.0), 1.0),
        B.where(keep1, 1.0, 0.0),
    )
    d1o, d2o = d1, d2
    d1 = B.where(same, d1 * wb, d1)
    d2 = B.where(same, d2 * (1.0 - wb), d2)
    # ---- bottom of the hole (axial)
    sxy = B.sqrt(B.maximum(1.0 - uz * uz, 0.0))
    db = B.maximum(-(cz - r * sxy), 0.0)
    # ---- forces (N) on the peg
    E2 = B.where(kl < 1.0, g.Ea, E)  # top face and chamfer: axial stiffness; wall: E
    f1, f2, fb = E * d1, E2 * d2, g.Ea * db
    # friction on rim and side contacts; the top-face contact has none
    fr = mu * fs * (f1 + B.where(top, 0.0, f2))
    f1x, f1y = -f1 * n1x, -f1 * n1y
    f2x, f2y, f2z = -f2 * kl * n2x, -f2 * kl * n2y, f2 * kz
    frx, fry, frz = fr * ux, fr * uy, fr * uz
    fx = f1x + f2x + frx
    fy = f1y + f2y + fry
    fz = f2z + fb + frz
    # ---- moments about O' (N*mm -> Nm); contact points relative to O'; the bottom contact acts
    # below the tip centre (its lateral offset, at most r * tilt, is neglected)
    a1x, a1y, a1z = lx + vx + s1 * ux, ly + vy + s1 * uy, lz + vz + s1 * uz
    a2x, a2y, a2z = lx + wx, ly + wy, lz + wz
    # friction of each contact acts at its own point: split fr in two parts
    fr1 = mu * fs * f1
    fr2 = fr - fr1
    g1x, g1y, g1z = f1x + fr1 * ux, f1y + fr1 * uy, fr1 * uz
    g2x, g2y, g2z = f2x + fr2 * ux, f2y + fr2 * uy, f2z + fr2 * uz
    mx = (a1y * g1z - a1z * g1y) + (a2y * g2z - a2z * g2y) + ly * fb
    my = (a1z * g1x - a1x * g1z) + (a2z * g2x - a2x * g2z) - lx * fb
    mz = (a1x * g1y - a1y * g1x) + (a2x * g2y - a2y * g2x)
    if not parts:
        return fx, fy, fz, mx * 1e-3, my * 1e-3, mz * 1e-3, H - cz, now_in
    mfs = mu * fs
    m2 = B.where(top, 0.0, mfs)
    a1, a2, l0 = (a1x, a1y, a1z), (a2x, a2y, a2z), (lx, ly, lz)
    # the rim's penetration is measured at a fixed height: an axial motion of a tilted peg
    # changes it too (the z part of n1)
    n1 = (-n1x, -n1y, (n1x * ux + n1y * uy) / uz)
    t1 = (mfs * ux - n1x, mfs * uy - n1y, mfs * uz)
    n2 = (-kl * n2x, -kl * n2y, kz)
    t2 = (n2[0] + m2 * ux, n2[1] + m2 * uy, n2[2] + m2 * uz)
    # line contact: shares w (and the slopes of the blend, which couple the two ends)
    band = B.where(same, B.where(wb > 0.0, wb < 1.0, False), False)
    sl1 = B.where(band, d1o * g.ib, 0.0)
    sl2 = B.where(band, d2o * g.ib, 0.0)
    w1 = B.where(same, wb, 1.0)
    w2 = B.where(same, 1.0 - wb, 1.0)
    rim = (B.where(d1o > 0.0, E * (w1 + sl1), 0.0), n1, t1, a1, a1)
    low = (B.where(d2o > 0.0, E2 * (w2 + sl2), 0.0), n2, t2, a2, a2)
    rim_x = (-E * sl1, n2, t1, a1, a2)
    low_x = (-E2 * sl2, n1, t2, a2, a1)
    up = (0.0, 0.0, 1.0)
    bot = (B.where(db > 0.0, g.Ea, 0.0), up, up, l0, l0)
    # a lateral force turns with its normal as the axis moves tangentially: stiffness f / |e|
    # along the tangent, driven by the motion of the axis point (rim height, tip centre)
    tau1, tau2 = (n1y, -n1x, 0.0), (n2y, -n2x, 0.0)
    c1 = (lx + s * ux, ly + s * uy, lz + s * uz)
    rim_t = (B.minimum(f1 * ia, E), tau1, tau1, a1, c1)
    low_t = (B.minimum(f2 * kl * ie, E2), tau2, tau2, a2, l0)
    out = (fx, fy, fz, mx * 1e-3, my * 1e-3, mz * 1e-3, H - cz, now_in)
    # moment-only terms (the force's point slides, the force does not change): the rim is fixed
    # in height, so an axial motion moves the rim force's point along the peg; a tangential
    # motion of the axis turns the farthest point of the circle by r / |e| (walls and chamfer)
    u = (ux, uy, uz)
    rim_arm = (f1, u, t1, u, a1)
    rim_c = (-r * B.minimum(ia, 200.0) * f1, tau1, t1, tau1, c1)
    low_c = (B.where(kl > 0.0, -r * B.minimum(ie, 200.0), 0.0) * f2, tau2, t2, tau2, l0)
    return (*out, (rim, low, bot, rim_t, low_t, rim_x, low_x), (rim_arm, rim_c, low_c))


def contact_batch(g, rot9, pose, vu_motion, was_in=None, parts=False):
    """Numpy path. ``pose`` (N, 6); ``rot9`` 9 arrays (N,); ``vu_motion`` (N, 3) translation;
    ``g`` per-peg arrays of shape (K, 1) (pegs along the first axis, so the sum over pegs is a
    sum of contiguous rows); ``was_in`` (N, K) of 1 / 0 / -1 (see :func:`peg_contact`; None:
    unknown, inferred).

    Returns ``[F, M]`` (N, 6), per-peg depth (N, K) and per-peg "in the hole" (N, K) floats;
    with ``parts`` also the kernel's contact parts (arrays of shape (K, N), see
    :func:`peg_contact`).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot9
    qx, qy, h = g.qx, g.qy, g.h
    lx = r00 * qx + r01 * qy - r02 * h
    ly = r10 * qx + r11 * qy - r12 * h
    lz = r20 * qx + r21 * qy - r22 * h
    vu = vu_motion[:, 0] * r02 + vu_motion[:, 1] * r12 + vu_motion[:, 2] * r22
    w = -1.0 if was_in is None else np.asarray(was_in, dtype=float).T
    out = peg_contact(
        NUMPY, g, lx, ly, lz, pose[:, 0], pose[:, 1], pose[:, 2], r02, r12, r22, vu, w, parts
    )
    fm = np.empty((pose.shape[0], 6))
    for i in range(6):  # six output channels (not pegs): each a sum over the peg rows
        fm[:, i] = out[i].sum(axis=0)
    now_in = np.broadcast_to(out[7], out[6].shape).T.copy()
    if parts:
        return fm, out[6].T, now_in, out[8:]
    return fm, out[6].T, now_in


def contact_one(pegs, pose, motion, was_in=None, parts=False):
    """Scalar path of :func:`contact_batch` for one pose (6 floats): ``pegs`` one float
    :class:`PegGeometry` per peg, ``motion`` this step's translation (3), ``was_in`` K floats.

    Returns ``([F, M] (6), depths (K), now_in (K))``; with ``parts`` also a list of the kernel's
    contact parts per peg.
    """
    px, py, pz, ox, oy, oz = pose
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(SCALAR, ox, oy, oz, math.cos, math.sin)
    vu = motion[0] * r02 + motion[1] * r12 + motion[2] * r22
    fx = fy = fz = mx = my = mz = 0.0
    depths, now_in, extra = [], [], []
    for k, g in enumerate(pegs):
        qx, qy, h = g.qx, g.qy, g.h
        lx = r00 * qx + r01 * qy - r02 * h
        ly = r10 * qx + r11 * qy - r12 * h
        lz = r20 * qx + r21 * qy - r22 * h
        w = -1.0 if was_in is None else was_in[k]
        o = peg_contact(SCALAR, g, lx, ly, lz, px, py, pz, r02, r12, r22, vu, w, parts)
        fx += o[0]
        fy += o[1]
        fz += o[2]
        mx += o[3]
        my += o[4]
        mz += o[5]
        depths.append(o[6])
        now_in.append(o[7])
        if parts:
            extra.append(o[8:])
    if parts:
        return [fx, fy, fz, mx, my, mz], depths, now_in, extra
    return [fx, fy, fz, mx, my, mz], depths, now_in
