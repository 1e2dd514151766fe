"""Membership shapes on hand-computed values, the scalar path against the vectorised one, and
``even_terms``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mddpg.fuzzy import Trapezoid, even_terms, left_shoulder, right_shoulder, triangle
from mddpg.fuzzy.membership import TermBank

# (shape, [(x, expected membership), ...]); every expected value worked out by hand
HAND_CASES = [
    (
        triangle(0, 10, 20),
        [(-1, 0), (0, 0), (2.5, 0.25), (5, 0.5), (10, 1), (15, 0.5), (17.5, 0.25), (20, 0)]
        + [(25, 0), (-1e300, 0), (1e300, 0)],
    ),
    (  # asymmetric triangle: rise over 2, fall over 8
        triangle(-2, 0, 8),
        [(-3, 0), (-2, 0), (-1, 0.5), (0, 1), (2, 0.75), (6, 0.25), (8, 0), (9, 0)],
    ),
    (  # a == b: vertical left edge, 1 at the edge itself, 0 left of it
        triangle(0, 0, 10),
        [(-1, 0), (-1e-9, 0), (0, 1), (2.5, 0.75), (5, 0.5), (10, 0), (11, 0)],
    ),
    (  # b == c: vertical right edge
        triangle(0, 10, 10),
        [(-1, 0), (0, 0), (2.5, 0.25), (7.5, 0.75), (10, 1), (10 + 1e-9, 0), (11, 0)],
    ),
    (  # a vertical edge away from 0
        triangle(5, 5, 7),
        [(4.999, 0), (5, 1), (6, 0.5), (7, 0), (math.nextafter(5, 0), 0)],
    ),
    (
        Trapezoid(0, 2, 6, 10),
        [(-1, 0), (0, 0), (1, 0.5), (2, 1), (4, 1), (6, 1), (7, 0.75), (8, 0.5), (10, 0)]
        + [(11, 0)],
    ),
    (  # rectangle: both edges vertical
        Trapezoid(1, 1, 3, 3),
        [(0.999, 0), (1, 1), (2, 1), (3, 1), (3.001, 0)],
    ),
    (
        left_shoulder(2, 6),
        [(-1e300, 1), (-100, 1), (0, 1), (2, 1), (3, 0.75), (4, 0.5), (5, 0.25), (6, 0)]
        + [(7, 0), (1e300, 0)],
    ),
    (
        right_shoulder(2, 6),
        [(-1e300, 0), (0, 0), (2, 0), (3, 0.25), (4, 0.5), (5, 0.75), (6, 1), (100, 1)]
        + [(1e300, 1)],
    ),
    (  # a shoulder with a vertical edge
        left_shoulder(3, 3),
        [(-5, 1), (3, 1), (3.0001, 0), (10, 0)],
    ),
    (
        right_shoulder(3, 3),
        [(-5, 0), (2.9999, 0), (3, 1), (10, 1)],
    ),
]

SHAPES = [shape for shape, _ in HAND_CASES]
SHAPE_IDS = [shape.describe() for shape in SHAPES]


@pytest.mark.parametrize(("shape", "cases"), HAND_CASES, ids=SHAPE_IDS)
def test_hand_computed_values(shape: Trapezoid, cases: list[tuple[float, float]]) -> None:
    xs = np.array([x for x, _ in cases], dtype=float)
    expected = np.array([y for _, y in cases], dtype=float)
    np.testing.assert_allclose(shape(xs), expected, rtol=0, atol=1e-12)
    for x, y in cases:
        assert shape.scalar(float(x)) == pytest.approx(y, abs=1e-12), (shape, x)


def test_constructors_give_the_documented_corners() -> None:
    assert triangle(1, 2, 3) == Trapezoid(1, 2, 2, 3, "triangle")
    assert left_shoulder(2, 6) == Trapezoid(-math.inf, -math.inf, 2, 6, "left_shoulder")
    assert right_shoulder(2, 6) == Trapezoid(2, 6, math.inf, math.inf, "right_shoulder")
    assert left_shoulder(2, 6).peak == (-math.inf, 2)
    assert right_shoulder(2, 6).breakpoints() == [2, 6]
    assert Trapezoid(0, 2, 6, 10).breakpoints() == [0, 2, 6, 10]


def test_slopes() -> None:
    t = Trapezoid(0, 2, 6, 10)
    assert t.rise_slope == pytest.approx(0.5)
    assert t.fall_slope == pytest.approx(0.25)
    assert left_shoulder(2, 6).rise_slope == 0.0
    assert right_shoulder(2, 6).fall_slope == 0.0
    assert triangle(0, 0, 1).rise_slope > 1e20  # a vertical edge is a huge slope


def test_describe_names_the_shape() -> None:
    assert triangle(0, 10, 20).describe() == "triangle [0, 10, 20]"
    assert Trapezoid(0, 2, 6, 10).describe() == "trapezoid [0, 2, 6, 10]"
    assert "1 up to 2" in left_shoulder(2, 6).describe()
    assert "1 from 6" in right_shoulder(2, 6).describe()


@pytest.mark.parametrize("shape", SHAPES, ids=SHAPE_IDS)
def test_output_keeps_the_input_shape(shape: Trapezoid) -> None:
    assert shape(3.0).shape == ()
    assert shape(np.zeros((3, 4))).shape == (3, 4)
    assert shape(np.zeros(0)).shape == (0,)
    x = np.linspace(-20, 20, 24).reshape(2, 3, 4)
    np.testing.assert_array_equal(shape(x).ravel(), shape(x.ravel()))


def _probe_points(shapes: list[Trapezoid], rng: np.random.Generator) -> np.ndarray:
    """Every breakpoint, its float neighbours, midpoints and random points."""
    pts = {p for s in shapes for p in s.breakpoints()}
    near = {math.nextafter(p, d) for p in pts for d in (-math.inf, math.inf)}
    lo, hi = min(pts) - 5, max(pts) + 5
    return np.array(sorted(pts | near) + list(rng.uniform(lo, hi, 500)))


@pytest.mark.parametrize("shape", SHAPES, ids=SHAPE_IDS)
def test_scalar_equals_vectorised(shape: Trapezoid) -> None:
    xs = _probe_points([shape], np.random.default_rng(1))
    vec = shape(xs)
    scal = np.array([shape.scalar(float(x)) for x in xs])
    np.testing.assert_array_equal(scal, vec)
    assert np.all((vec >= 0) & (vec <= 1))


def test_term_bank_agrees_with_each_term() -> None:
    """The bank (vectorised, all terms at once) and its scalar ``active`` list agree with the
    single shapes."""
    bank = TermBank(SHAPES)
    xs = _probe_points(SHAPES, np.random.default_rng(2))
    table = bank.evaluate(xs)
    assert table.shape == (len(SHAPES), xs.size)
    for k, shape in enumerate(SHAPES):
        np.testing.assert_array_equal(table[k], shape(xs))
    for x in xs[::7]:
        expected = [(k, s.scalar(float(x))) for k, s in enumerate(SHAPES) if s.scalar(float(x))]
        assert bank.active(float(x)) == expected
        assert bank.evaluate_scalar(float(x)) == [s.scalar(float(x)) for s in SHAPES]


def test_term_bank_without_plateau_terms() -> None:
    """A bank of triangles and shoulders skips the clip at 1; the values must not exceed 1."""
    terms = list(even_terms(["a", "b", "c", "d"], 0, 3).values())
    bank = TermBank(terms)
    xs = np.linspace(-1, 4, 101)
    table = bank.evaluate(xs)
    assert table.max() == 1.0
    np.testing.assert_allclose(table.sum(axis=0), 1.0, atol=1e-12)


FLOATS = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
# breakpoints on a 1/64 grid, so that points land exactly on breakpoints and vertical edges too
GRID_FLOATS = st.integers(-6400, 6400).map(lambda k: k / 64)


@settings(max_examples=200, deadline=None)
@given(pts=st.lists(FLOATS, min_size=4, max_size=4), x=st.floats(-1e6, 1e6))
def test_random_trapezoids_scalar_equals_vectorised(pts: list[float], x: float) -> None:
    a, b, c, d = sorted(pts)
    shape = Trapezoid(a, b, c, d)
    m = shape.scalar(x)
    assert 0.0 <= m <= 1.0
    assert float(shape(x)) == m


@settings(max_examples=200, deadline=None)
@given(
    pts=st.lists(GRID_FLOATS, min_size=4, max_size=4),
    x=GRID_FLOATS | st.floats(-1e3, 1e3).filter(lambda v: v == 0 or abs(v) > 1e-20),
)
def test_random_trapezoids_plateau_and_outside(pts: list[float], x: float) -> None:
    a, b, c, d = sorted(pts)
    shape = Trapezoid(a, b, c, d)
    m = shape.scalar(x)
    if b <= x <= c:
        assert m == 1.0
    if x < a or x > d:
        assert m == 0.0
    if a < x < b:
        assert m == pytest.approx((x - a) / (b - a), abs=1e-12)
    if c < x < d:
        assert m == pytest.approx((d - x) / (d - c), abs=1e-12)


def test_vertical_edge_at_zero_is_zero_just_left_of_it() -> None:
    shape = triangle(0, 0, 10)
    assert shape.scalar(-1e-31) == 0.0
    assert float(shape(-1e-31)) == 0.0
    right = Trapezoid(-1, -1, 0, 0)  # the same on a vertical right edge (found by hypothesis)
    assert right.scalar(1e-31) == 0.0


# ---------------------------------------------------------------------- even_terms
def test_even_terms_with_shoulders() -> None:
    terms = even_terms(["VB", "B", "N", "G", "VG"], 0, 40)
    assert list(terms) == ["VB", "B", "N", "G", "VG"]
    assert terms["VB"] == left_shoulder(0, 10)
    assert terms["B"] == triangle(0, 10, 20)
    assert terms["N"] == triangle(10, 20, 30)
    assert terms["G"] == triangle(20, 30, 40)
    assert terms["VG"] == right_shoulder(30, 40)
    assert terms["VB"].scalar(-5) == 1.0
    assert terms["VG"].scalar(45) == 1.0


def test_even_terms_without_shoulders() -> None:
    terms = even_terms(["lo", "mid", "hi"], -1, 1, shoulders=False)
    assert terms["lo"] == triangle(-1, -1, 0)
    assert terms["mid"] == triangle(-1, 0, 1)
    assert terms["hi"] == triangle(0, 1, 1)
    assert terms["lo"].scalar(-1.0) == 1.0
    assert terms["lo"].scalar(-1.5) == 0.0  # no shoulder: 0 outside the universe
    assert terms["hi"].scalar(1.5) == 0.0


def test_even_terms_two_levels() -> None:
    terms = even_terms(["s", "l"], 0, 4)
    assert terms["s"] == left_shoulder(0, 4)
    assert terms["l"] == right_shoulder(0, 4)
    assert terms["s"].scalar(1.0) == pytest.approx(0.75)


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(2, 9),
    lo=st.floats(-1e3, 1e3),
    width=st.floats(1e-3, 1e3),
    shoulders=st.booleans(),
)
def test_even_terms_partition_of_unity(n: int, lo: float, width: float, shoulders: bool) -> None:
    """Inside the universe the memberships of even terms sum to 1, and each peak is 1."""
    hi = lo + width
    terms = even_terms([f"t{i}" for i in range(n)], lo, hi, shoulders)
    xs = np.linspace(lo, hi, 57)
    total = sum(t(xs) for t in terms.values())
    np.testing.assert_allclose(total, 1.0, atol=1e-9)
    for t, peak in zip(terms.values(), np.linspace(lo, hi, n), strict=True):
        assert t.scalar(float(peak)) == 1.0


def test_vertical_edges_are_exact_in_every_path() -> None:
    from mddpg.fuzzy.membership import TermBank

    left, right = triangle(0, 0, 10), triangle(-10, 0, 0)
    xs = np.array([-1e-300, -1e-31, 0.0, 1e-31, 5.0, -5.0])
    bank = TermBank([left, right])
    got = bank.evaluate(xs)
    np.testing.assert_allclose(got[0], [0, 0, 1, 1, 0.5, 0], atol=1e-15)
    np.testing.assert_allclose(got[1], [1, 1, 1, 0, 0, 0.5], atol=1e-15)
    for k, shape in enumerate((left, right)):
        np.testing.assert_allclose(shape(xs), got[k], atol=1e-15)
        assert [shape.scalar(float(x)) for x in xs] == pytest.approx(got[k].tolist(), abs=1e-15)
        active = dict(bank.active(0.0))
        assert active == {0: 1.0, 1: 1.0}


def test_active_terms_equal_testing_every_term() -> None:
    """TermBank.active looks only at the terms positive between two breakpoints: it must give
    exactly what testing every term gives, on and between the breakpoints and outside."""
    from mddpg.fuzzy.membership import TermBank, left_shoulder, right_shoulder

    terms = [
        left_shoulder(1.0, 3.0),
        triangle(0.0, 2.0, 4.0),
        triangle(2.0, 2.0, 5.0),
        Trapezoid(3.0, 4.0, 6.0, 6.0),
        right_shoulder(5.0, 7.0),
    ]
    bank = TermBank(terms)
    rng = np.random.default_rng(0)
    xs = [*rng.uniform(-2, 9, 500), *(p + d for p in range(-1, 9) for d in (-1e-12, 0, 1e-12))]
    for x in xs:
        full = [(i, t.scalar(float(x))) for i, t in enumerate(terms) if t.scalar(float(x)) > 0]
        assert bank.active(float(x)) == full, x


# ---------------------------------------------------------------------- against scikit-fuzzy
def _skfuzzy_corners(shape: Trapezoid, lo: float, hi: float) -> list[float]:
    """The shape's corners for ``skfuzzy.trapmf``, a shoulder's infinite ones moved to the grid's
    ends (there the shoulder is 1, as trapmf is on its plateau)."""
    return [min(max(v, lo), hi) for v in (shape.a, shape.b, shape.c, shape.d)]


@pytest.mark.parametrize("shape", SHAPES, ids=SHAPE_IDS)
def test_triangles_and_trapezoids_equal_scikit_fuzzy(shape: Trapezoid) -> None:
    """Our piecewise-linear shapes, both paths, against scikit-fuzzy's trimf / trapmf (1e-12) on
    a grid holding every breakpoint, its float neighbours and random points."""
    import skfuzzy

    xs = _probe_points([shape], np.random.default_rng(5))
    lo, hi = float(xs.min()), float(xs.max())
    corners = _skfuzzy_corners(shape, lo, hi)
    if shape.kind == "triangle":
        theirs = skfuzzy.membership.trimf(xs, [shape.a, shape.b, shape.d])
        np.testing.assert_array_equal(
            theirs, skfuzzy.membership.trapmf(xs, [shape.a, shape.b, shape.b, shape.d])
        )
    else:
        theirs = skfuzzy.membership.trapmf(xs, corners)
    np.testing.assert_allclose(shape(xs), theirs, rtol=0, atol=1e-12)
    scalar = np.array([shape.scalar(float(x)) for x in xs])
    np.testing.assert_allclose(scalar, theirs, rtol=0, atol=1e-12)
    bank = TermBank([shape]).evaluate(xs)[0]
    np.testing.assert_allclose(bank, theirs, rtol=0, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(GRID_FLOATS, min_size=4, max_size=4).map(sorted))
def test_random_trapezoids_equal_scikit_fuzzy(pts: list[float]) -> None:
    import skfuzzy

    shape = Trapezoid(*pts)
    xs = np.array(sorted({*np.linspace(-110, 110, 881), *pts}))
    theirs = skfuzzy.membership.trapmf(xs, pts)
    np.testing.assert_allclose(shape(xs), theirs, rtol=0, atol=1e-12)
    np.testing.assert_allclose([shape.scalar(float(x)) for x in xs], theirs, rtol=0, atol=1e-12)
    tri = triangle(pts[0], pts[1], pts[3])
    theirs = skfuzzy.membership.trimf(xs, [pts[0], pts[1], pts[3]])
    np.testing.assert_allclose(tri(xs), theirs, rtol=0, atol=1e-12)
