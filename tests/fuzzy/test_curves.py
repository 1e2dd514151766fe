"""The curved membership functions (mddpg/fuzzy/curves.py): the scalar formulas against
scikit-fuzzy (the vectorised path) on grids, hand-known values, supports and peaks, banks that mix
curves with triangles, whole tables using curves, and the lazy import of scikit-fuzzy."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest
import skfuzzy

from mddpg.fuzzy import load_rule_system, triangle
from mddpg.fuzzy.curves import CURVES, Curve, Gauss, Gauss2, GBell, Pi, S, Sigmoid, Z
from mddpg.fuzzy.membership import TermBank, left_shoulder

from ._oracle import PAPER, read_table

CURVE_CASES: list[Curve] = [
    Gauss(2.0, 1.5),
    Gauss(-3.0, 0.01),
    Gauss2(1.0, 0.5, 3.0, 2.0),
    Gauss2(1.0, 0.5, 1.0, 0.5),
    GBell(2.0, 3.0, 5.0),
    GBell(0.5, 0.1, 5.0),
    GBell(1e-3, 50.0, 0.0),
    Sigmoid(5.0, 2.0),
    Sigmoid(5.0, -0.7),
    Sigmoid(0.0, 1000.0),
    S(1.0, 4.0),
    Z(1.0, 4.0),
    Pi(0.0, 2.0, 2.0, 5.0),
    Pi(0.0, 1.0, 3.0, 5.0),
]
IDS = [c.describe() for c in CURVE_CASES]


def grid_for(curve: Curve) -> np.ndarray:
    """A dense grid, every breakpoint and its float neighbours, and far-away points."""
    pts = curve.breakpoints()
    near = [math.nextafter(p, d) for p in pts for d in (-math.inf, math.inf)]
    far = [-1e300, -1e10, -1e3, 1e3, 1e10, 1e300]
    return np.array(sorted([*pts, *near, *np.linspace(-20, 20, 4001), *far]))


@pytest.mark.parametrize("curve", CURVE_CASES, ids=IDS)
def test_scalar_equals_scikit_fuzzy(curve: Curve) -> None:
    xs = grid_for(curve)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warnings leak out of the vectorised path
        vec = curve(xs)
    scal = np.array([curve.scalar(float(x)) for x in xs])
    np.testing.assert_allclose(scal, vec, rtol=0, atol=1e-12)
    assert np.all((vec >= 0) & (vec <= 1))
    assert np.all((scal >= 0) & (scal <= 1))


@pytest.mark.parametrize("curve", CURVE_CASES, ids=IDS)
def test_vectorised_path_is_scikit_fuzzy_and_keeps_shapes(curve: Curve) -> None:
    fn = getattr(skfuzzy.membership, curve.skfuzzy_name)
    xs = np.linspace(-10, 10, 201)
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(curve(xs), fn(xs, *curve.params))
    assert curve(3.0).shape == ()
    assert curve(np.zeros((2, 3))).shape == (2, 3)
    np.testing.assert_array_equal(curve(xs.reshape(3, 67)).ravel(), curve(xs))


# (curve, [(x, membership worked out by hand), ...])
HAND = [
    (Gauss(2, 1.5), [(2, 1.0), (3.5, math.exp(-0.5)), (-1, math.exp(-2.0))]),
    (
        Gauss2(1, 0.5, 3, 2),
        [(0.5, math.exp(-0.5)), (1, 1.0), (2, 1.0), (3, 1.0), (5, math.exp(-0.5))],
    ),
    (GBell(2, 3, 5), [(5, 1.0), (3, 0.5), (7, 0.5), (9, 1 / 65)]),
    (Sigmoid(5, 2), [(5, 0.5), (5.5, 1 / (1 + math.exp(-1))), (1e6, 1.0), (-1e6, 0.0)]),
    (Sigmoid(5, -2), [(5, 0.5), (1e6, 0.0), (-1e6, 1.0)]),
    (S(1, 5), [(0, 0.0), (1, 0.0), (2, 0.125), (3, 0.5), (4, 0.875), (5, 1.0), (9, 1.0)]),
    (Z(1, 5), [(0, 1.0), (1, 1.0), (2, 0.875), (3, 0.5), (4, 0.125), (5, 0.0), (9, 0.0)]),
    (Pi(0, 2, 4, 8), [(-1, 0), (0, 0), (1, 0.5), (2, 1), (3, 1), (4, 1), (6, 0.5), (8, 0), (9, 0)]),
]


@pytest.mark.parametrize(("curve", "cases"), HAND, ids=[c.describe() for c, _ in HAND])
def test_hand_computed_values(curve: Curve, cases: list[tuple[float, float]]) -> None:
    xs = np.array([x for x, _ in cases], dtype=float)
    expected = np.array([y for _, y in cases])
    np.testing.assert_allclose(curve(xs), expected, rtol=0, atol=1e-12)
    for x, y in cases:
        assert curve.scalar(float(x)) == pytest.approx(y, abs=1e-12), (curve, x)


@pytest.mark.parametrize("curve", CURVE_CASES, ids=IDS)
def test_support_is_where_the_value_is_above_zero(curve: Curve) -> None:
    lo, hi = curve.support
    for end, inward in ((lo, 1.0), (hi, -1.0)):
        if not math.isfinite(end):
            continue
        reach = abs(end - (curve.peak[0] if inward > 0 else curve.peak[1]))
        if not math.isfinite(reach):  # a sigmoid: measure from its centre
            reach = abs(end - curve.breakpoints()[0])
        inside = end + inward * 1e-2 * reach
        outside = end - inward * 1e-2 * reach
        assert curve.scalar(inside) > 0.0, (curve, inside)
        assert curve.scalar(outside) == 0.0, (curve, outside)
        assert float(curve(np.array([outside]))[0]) == 0.0


def test_peaks() -> None:
    assert Gauss(2, 1).peak == (2, 2)
    assert Gauss2(1, 1, 3, 1).peak == (1, 3)
    assert S(1, 4).peak == (4, math.inf)
    assert Z(1, 4).peak == (-math.inf, 1)
    assert Sigmoid(0, -1).peak == (-math.inf, -math.inf)
    assert Pi(0, 1, 2, 3).peak == (1, 2)
    for curve in CURVE_CASES:
        lo, hi = curve.peak
        if math.isfinite(lo):
            assert curve.scalar(lo) == pytest.approx(1.0, abs=1e-12)


def test_every_table_key_is_a_curve_class() -> None:
    from mddpg.fuzzy.loader import CURVE_KEYS

    assert set(CURVES) == {"gauss", "gauss2", "gbell", "sigmoid", "smf", "zmf", "pimf"}
    assert tuple(CURVES) == CURVE_KEYS  # the loader's copy of the keys (it imports curves lazily)
    for kind, cls in CURVES.items():
        assert cls.kind == kind
        assert callable(getattr(skfuzzy.membership, cls.skfuzzy_name))


def test_describe_names_the_parameters() -> None:
    assert Gauss(20, 5).describe() == "gauss (mean 20, sigma 5)"
    assert GBell(2, 3, 5).describe() == "gbell (width 2, slope 3, centre 5)"
    assert Sigmoid(5, -2).describe() == "sigmoid (centre 5, slope -2)"


# ---------------------------------------------------------------------- banks and tables
MIXED = [left_shoulder(0, 3), Gauss(3, 1), triangle(2, 5, 8), Sigmoid(7, 3), Pi(6, 8, 9, 10)]


def test_bank_mixing_curves_and_lines_equals_each_term() -> None:
    bank = TermBank(MIXED)
    xs = np.linspace(-1, 11, 1201)
    mus = bank.evaluate(xs)
    assert mus.shape == (len(MIXED), xs.size)
    for k, term in enumerate(MIXED):
        np.testing.assert_allclose(mus[k], term(xs), rtol=0, atol=1e-15)
    for x in [*xs[::7], 0.0, 3.0, 5.0, 8.0, 10.0]:
        expected = [(k, t.scalar(float(x))) for k, t in enumerate(MIXED) if t.scalar(float(x)) > 0]
        got = bank.active(float(x))
        assert [k for k, _ in got] == [k for k, _ in expected], x
        np.testing.assert_allclose([m for _, m in got], [m for _, m in expected], atol=1e-12)


def test_bank_of_curves_only() -> None:
    terms = [Z(0, 5), Gauss(5, 2), S(5, 10)]
    bank = TermBank(terms)
    xs = np.linspace(0, 10, 101)
    np.testing.assert_array_equal(bank.evaluate(xs), np.stack([t(xs) for t in terms]))
    assert [k for k, _ in bank.active(2.5)] == [0, 1]  # S is 0 up to its foot
    assert [k for k, _ in bank.active(5.0)] == [1]  # Z is 0 from its foot, S at its foot


def curve_table(and_op: str = "product") -> dict:
    """Two inputs with curved terms -> a grid set -> a rule-list set (a cascade)."""
    return {
        "variables": {
            "x": {
                "universe": [0, 10],
                "terms": {
                    "low": {"zmf": [0, 5]},
                    "mid": {"gauss": [5, 1.5]},
                    "high": {"smf": [5, 10]},
                },
            },
            "y": {
                "universe": [-1, 1],
                "terms": {
                    "neg": {"sigmoid": [0, -6]},
                    "zero": {"gbell": [0.4, 2, 0]},
                    "pos": {"sigmoid": [0, 6]},
                },
            },
            "z": {
                "universe": [0, 1],
                "terms": {
                    "small": {"gauss2": [0, 0.1, 0.2, 0.2]},
                    "big": {"pimf": [0.2, 0.6, 1, 1.2]},
                },
            },
            "inner": {"universe": [-1, 1], "terms": {"even": ["lo", "hi"]}},
        },
        "sets": {
            "inner": {
                "and": and_op,
                "grid": {
                    "rows": "x",
                    "cols": "y",
                    "values": [[-1, -0.5, 0], [-0.5, 0, 0.5], [0, 0.5, 1]],
                },
            },
            "out": {
                "and": and_op,
                "scale": 2.0,
                "inputs": ["inner", "z"],
                "rules": [
                    {"if": {"inner": "lo", "z": "small"}, "then": -1},
                    {"if": {"inner": "lo", "z": "big"}, "then": -0.25},
                    {"if": {"inner": "hi", "z": "small"}, "then": 0.5},
                    {"if": {"inner": "hi", "z": "big"}, "then": 1},
                ],
            },
        },
    }


def by_hand(t: dict, x: float, y: float, z: float, and_op: str) -> float:
    """The cascade written out with scikit-fuzzy's memberships (independent of our engine)."""
    m = skfuzzy.membership
    combine = (lambda a, b: a * b) if and_op == "product" else min
    ax = np.array([x])
    mx = [float(m.zmf(ax, 0, 5)[0]), float(m.gaussmf(ax, 5, 1.5)[0]), float(m.smf(ax, 5, 10)[0])]
    ay = np.array([y])
    my = [
        float(m.sigmf(ay, 0, -6)[0]),
        float(m.gbellmf(ay, 0.4, 2, 0)[0]),
        float(m.sigmf(ay, 0, 6)[0]),
    ]
    grid = t["sets"]["inner"]["grid"]["values"]
    w = [combine(mx[i], my[j]) for i in range(3) for j in range(3)]
    c = [grid[i][j] for i in range(3) for j in range(3)]
    inner = float(np.dot(w, c) / np.sum(w))
    mi = [1 - (inner + 1) / 2, (inner + 1) / 2]  # 'lo', 'hi': even triangles on [-1, 1]
    az = np.array([z])
    mz = [float(m.gauss2mf(az, 0, 0.1, 0.2, 0.2)[0]), float(m.pimf(az, 0.2, 0.6, 1, 1.2)[0])]
    cons = {(0, 0): -1, (0, 1): -0.25, (1, 0): 0.5, (1, 1): 1}
    w2 = {k: combine(mi[k[0]], mz[k[1]]) for k in cons}
    return 2.0 * sum(w2[k] * cons[k] for k in cons) / sum(w2.values())


@pytest.mark.parametrize("and_op", ["product", "min"])
def test_a_table_of_curves_loads_and_evaluates(and_op: str) -> None:
    t = curve_table(and_op)
    system = load_rule_system(t, name="curves.yaml")
    assert system.inputs == ("x", "y", "z")
    rng = np.random.default_rng(3)
    pts = {"x": rng.uniform(0, 10, 300), "y": rng.uniform(-1, 1, 300), "z": rng.uniform(0, 1, 300)}
    vec = system.evaluate(pts)
    scal = np.array(
        [
            system.evaluate_point({"x": float(a), "y": float(b), "z": float(c)})
            for a, b, c in zip(pts["x"], pts["y"], pts["z"], strict=True)
        ]
    )
    np.testing.assert_allclose(scal, vec, rtol=0, atol=1e-12)
    hand = [
        by_hand(t, a, b, c, and_op) for a, b, c in zip(pts["x"], pts["y"], pts["z"], strict=True)
    ]
    np.testing.assert_allclose(vec, hand, rtol=0, atol=1e-12)
    assert np.all((vec >= -2) & (vec <= 2))


def test_curves_mixed_with_triangles_in_the_paper_table() -> None:
    """Replacing one of the paper's triangles by a Gaussian changes only the rows it touches."""
    t = read_table(PAPER)
    t["variables"]["depth"]["terms"]["N"] = {"gauss": [20, 4]}
    system = load_rule_system(t)
    plain = load_rule_system(PAPER)
    at = {"depth": 0.0, "dz": 1.0, "force": 30.0, "moment": 1.0}  # N is ~0 at depth 0
    assert system.evaluate_point(at) == pytest.approx(plain.evaluate_point(at), abs=1e-5)
    assert system.evaluate_point(at) != plain.evaluate_point(at)
    at["depth"] = 20.0
    xs = {k: np.full(4, v) for k, v in at.items()}
    assert float(system.evaluate(xs)[0]) == pytest.approx(system.evaluate_point(at), abs=1e-12)


def _run(code: str) -> str:
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    return out.stdout.strip()


def test_scikit_fuzzy_is_imported_only_for_curves_on_arrays() -> None:
    code = """
import sys
import numpy as np
from mddpg.fuzzy import load_rule_system
assert "mddpg.fuzzy.curves" not in sys.modules
seen = ["skfuzzy" in sys.modules]
paper = load_rule_system("reward/paper")
paper.evaluate({n: np.linspace(*paper.variables[n].universe, 9) for n in paper.inputs})
seen.append("skfuzzy" in sys.modules)
gauss = {"universe": [0, 1], "terms": {"a": {"gauss": [0, 0.5]}, "b": {"gauss": [1, 0.5]}}}
table = {"variables": {"x": gauss, "y": gauss},
         "sets": {"s": {"grid": {"rows": "x", "cols": "y", "values": [[0, 1], [2, 3]]}}}}
system = load_rule_system(table)
system.evaluate_point({"x": 0.3, "y": 0.6})
seen.append("skfuzzy" in sys.modules)
system.evaluate({"x": np.array([0.3, 0.4]), "y": 0.6})
seen.append("skfuzzy" in sys.modules)
print(seen)
"""
    assert _run(code) == "[False, False, False, True]"
