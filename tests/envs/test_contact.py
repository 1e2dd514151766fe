"""Physics invariants of the closed-form contact model, and a slow sampled reference."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mddpg.envs import Geometry, forces_batch, forces_one, load_task

QUIET = {"noise.sensor.kind": "none", "noise.action.translation": 0.0, "noise.action.rotation": 0.0}


@pytest.fixture(scope="module")
def dual():
    t = load_task("dual_peg", **QUIET)
    return t, Geometry.from_task(t)


def test_no_force_when_coaxial_inside(dual):
    t, g = dual
    for depth in (0.5, 5.0, 39.0):
        fm, d = forces_batch(g, np.array([t.nominal_pose(depth)]))
        assert np.all(fm == 0.0)
        np.testing.assert_allclose(d, depth, atol=1e-12)


@pytest.mark.parametrize("dx", [0.05, 0.2, -0.3])
def test_lateral_force_is_E_times_penetration_towards_axis(dual, dx):
    t, g = dual
    p = t.nominal_pose(10.0)
    p[0] = dx
    fm, _ = forces_batch(g, np.array([p]))
    clearance = 0.5 * (t.hole_diameter[0] - t.peg_diameter[0])
    # one line contact per peg (the larger of the equal rim and tip penetrations), two pegs
    expected = -math.copysign(2 * t.stiffness * (abs(dx) - clearance), dx)
    assert fm[0, 0] == pytest.approx(expected, rel=1e-9)
    assert abs(fm[0, 1]) < 1e-9 and abs(fm[0, 2]) < 1e-9


def test_force_linear_in_penetration(dual):
    t, g = dual
    clearance = 0.5 * (t.hole_diameter[0] - t.peg_diameter[0])
    f = []
    for pen in (0.1, 0.2, 0.4):
        p = t.nominal_pose(10.0)
        p[1] = clearance + pen
        f.append(forces_batch(g, np.array([p]))[0][0, 1])
    np.testing.assert_allclose(np.array(f) / [0.1, 0.2, 0.4], -2 * t.stiffness, rtol=1e-9)


def test_top_face_axial_contact_pushes_up(dual):
    t, g = dual
    p = t.nominal_pose(0.3)  # tips 0.3 mm into the top face, 5 mm off the holes
    p[0] = 5.0
    fm, _ = forces_batch(g, np.array([p]))
    # minimum-penetration rule: 0.3 mm axial is less than the lateral overlap -> +Z, 2 pegs
    assert fm[0, 2] == pytest.approx(2 * t.stiffness * 0.3, rel=1e-6)
    assert abs(fm[0, 0]) < 1e-9


def test_chamfer_gives_lateral_and_upward_force():
    t = load_task("dual_peg", **QUIET, **{"holes.chamfer": 1.0})
    g = Geometry.from_task(t)
    p = t.nominal_pose(0.5)  # the opening is 15.5 mm in radius at this height
    p[0] = 0.8
    fm, _ = forces_batch(g, np.array([p]))
    pen = (0.8 + 14.98 - 15.5) / math.sqrt(2)  # normal to the 45-degree cone
    assert fm[0, 0] == pytest.approx(-2 * t.stiffness * pen * math.sqrt(0.5), rel=1e-9)
    assert fm[0, 0] < 0 and fm[0, 2] > 0
    assert fm[0, 2] == pytest.approx(-fm[0, 0], rel=1e-9)  # 45-degree chamfer


def test_friction_opposes_axial_motion(dual):
    t, g = dual
    p = np.array([t.nominal_pose(10.0)])
    p[0, 0] = 0.3
    f_down, _ = forces_batch(g, p, np.array([[0.0, 0.0, -1.0]]))
    f_up, _ = forces_batch(g, p, np.array([[0.0, 0.0, 1.0]]))
    f0, _ = forces_batch(g, p)
    fn = abs(f0[0, 0])
    assert f_down[0, 2] == pytest.approx(t.friction * fn, rel=1e-6)
    assert f_up[0, 2] == pytest.approx(-t.friction * fn, rel=1e-6)


def test_rotation_about_z_gives_restoring_moment(dual):
    t, g = dual
    p = t.nominal_pose(5.0)
    p[5] = 0.5
    fm, _ = forces_batch(g, np.array([p]))
    assert fm[0, 5] < 0  # pushes Oz back towards 0
    assert np.abs(fm[0, :2]).max() < 1e-6  # tangential forces cancel


poses = st.tuples(
    st.floats(-0.4, 0.4),
    st.floats(-0.4, 0.4),
    st.floats(0.2, 30.0),
    st.floats(-0.3, 0.3),
    st.floats(-0.3, 0.3),
    st.floats(-0.3, 0.3),
)


@settings(max_examples=60, deadline=None)
@given(poses)
def test_mirror_symmetry(dual, q):
    t, g = dual
    px, py, depth, ox, oy, oz = q
    p = t.nominal_pose(depth)
    p = np.array([[px, py, p[2], ox, oy, oz], [-px, py, p[2], ox, -oy, -oz]])
    fm, _ = forces_batch(g, p)
    sign = np.array([-1, 1, 1, 1, -1, -1])
    np.testing.assert_allclose(fm[1], sign * fm[0], atol=1e-7)


@settings(max_examples=60, deadline=None)
@given(poses, st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2)))
def test_scalar_path_equals_batched(dual, q, v):
    t, g = dual
    p = np.array([[q[0], q[1], t.nominal_pose(q[2])[2], q[3], q[4], q[5]]])
    fb, db = forces_batch(g, p, np.array([v]))
    fo, do = forces_one(g, p[0].tolist(), v)
    np.testing.assert_allclose(fb[0], fo, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(db[0], do, rtol=1e-12)


# ---------------------------------------------------------------- sampled reference (slow)
def _rot(o):
    a, b, c = np.radians(o)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def sampled_reference(t, pose, n=20000):
    """Side contacts found by sampling the tip circle and the rim section at ``n`` points each
    (as the authors did); pegs inside their holes below the rim, no chamfer, no motion."""
    P, R = np.array(pose[:3]), _rot(pose[3:])
    u, e1, e2 = R[:, 2], R[:, 0], R[:, 1]
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    F, M = np.zeros(3), np.zeros(3)
    for k in range(t.n_pegs):
        q = np.array([*t.peg_xy[k], -t.tool_point_height])
        c = P + R @ q
        h = np.array([*t.peg_xy[k], 0.0])
        r, Rh, H = t.peg_diameter[k] / 2, t.hole_diameter[k] / 2, t.hole_depth
        ring = r * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
        tip = c + ring
        s = (H - tip[:, 2]) / u[2]
        rim = tip + s[:, None] * u
        found = []
        for pts in (rim, tip):
            rad = np.hypot(pts[:, 0] - h[0], pts[:, 1] - h[1])
            i = np.argmax(rad)
            d = rad[i] - Rh
            n_out = (pts[i, :2] - h[:2]) / rad[i]
            found.append((max(d, 0.0), n_out, pts[i]))
        (d1, n1, p1), (d2, n2, p2) = found
        if n1 @ n2 > 0:  # one line contact: keep the larger
            found = [found[0]] if d1 >= d2 else [found[1]]
        for d, nrm, pt in found:
            f = -t.stiffness * d * np.array([nrm[0], nrm[1], 0.0])
            F += f
            M += np.cross(pt - P, f) * 1e-3
    return np.concatenate([F, M])


@settings(max_examples=25, deadline=None)
@given(
    st.tuples(
        st.floats(-0.3, 0.3),
        st.floats(-0.3, 0.3),
        st.floats(2.0, 30.0),
        st.floats(-0.2, 0.2),
        st.floats(-0.2, 0.2),
        st.floats(-0.2, 0.2),
    )
)
def test_closed_form_agrees_with_sampled_reference(dual, q):
    """Tolerance, on the vectors: |dF| <= 0.05 N + 0.2 % |F| and |dM| <= 0.005 Nm + 0.2 % |M|
    (sampling at 20000 points, and the closed form's first-order treatment of the tilt, which
    turns the contact normal by up to ~1e-3 rad at 0.2 deg)."""
    t, g = dual
    p = [q[0], q[1], t.nominal_pose(q[2])[2], q[3], q[4], q[5]]
    ref = sampled_reference(t, p)
    fm, _ = forces_batch(g, np.array([p]))
    ref = np.asarray(ref)
    assert np.linalg.norm(fm[0, :3] - ref[:3]) <= 0.05 + 2e-3 * np.linalg.norm(ref[:3])
    assert np.linalg.norm(fm[0, 3:] - ref[3:]) <= 5e-3 + 2e-3 * np.linalg.norm(ref[3:])
