"""The two reward tables (rules/reward/paper.yaml, authors_code.yaml) on hand-known values, the
authors' formula re-implemented from facts.md, and the evaluation interface (shapes, names,
out-of-range and non-finite inputs)."""

from __future__ import annotations

import copy
import itertools
import math
import warnings
from typing import Any

import numpy as np
import pytest

from mddpg.fuzzy import RuleSystem, load_rule_system

from ._oracle import AUTHORS, PAPER, read_table

RAW = {"paper": read_table(PAPER), "authors": read_table(AUTHORS)}
SYSTEMS = {"paper": load_rule_system(PAPER), "authors": load_rule_system(AUTHORS)}

# Term peaks by hand: five levels at 0, max/4, max/2, 3max/4, max of each universe (facts.md and
# the tables' comments); "bad" is small depth and dz but large force and moment.
PEAKS = {
    "paper": {
        "depth": {"VB": 0, "B": 10, "N": 20, "G": 30, "VG": 40},
        "dz": {"VB": 0, "B": 0.6, "N": 1.2, "G": 1.8, "VG": 2.4},
        "force": {"VG": 0, "G": 25, "N": 50, "B": 75, "VB": 100},
        "moment": {"VG": 0, "G": 1.25, "N": 2.5, "B": 3.75, "VB": 5},
    },
    "authors": {
        "depth": {"VB": 0, "B": 25, "N": 50, "G": 75, "VG": 100},
        "dz": {"VB": 0, "B": 0.75, "N": 1.5, "G": 2.25, "VG": 3},
        "force": {"VG": 0, "G": 25, "N": 50, "B": 75, "VB": 100},
        "moment": {"VG": 0, "G": 1.25, "N": 2.5, "B": 3.75, "VB": 5},
    },
}
# Terms that are 1 at a term's peak besides the term itself. In the authors' force-moment set the
# smallest level (VG) stays 1 up to max/4, the peak of G; every other neighbour is 0 at a peak.
ALSO_ONE = {("authors", "force", "G"): ["VG"], ("authors", "moment", "G"): ["VG"]}
FIRST_LAYER = [(t, s) for t in ("paper", "authors") for s in ("translation_depth", "force_moment")]

# facts.md section 3, as printed (rounded), in facts.md's orientation
FACTS_FM = [
    [4, 4, 2.83, 2, 1.41],
    [4, 2.83, 2.83, 2, 1.41],
    [2, 1.41, 1, 0.707, 0.5],
    [1, 0.707, 0.5, 0.707, 0.707],
    [0.707, 0.707, 0.707, 0.25, 0.25],
]
FACTS_TD = [
    [4, 4, 2, 1, 0.707],
    [2.83, 2, 1.41, 1.41, 0.5],
    [2, 1.41, 1, 0.5, 0.707],
    [0.707, 0.5, 0.5, 0.707, 0.25],
    [0.707, 0.707, 0.707, 0.25, 0.25],
]
FACTS_L2 = [
    [0.33, 0.48, 0.69, 1, 1.44],
    [0.33, 0.48, 1, 1, 1.44],
    [0.48, 0.69, 1, 1.44, 2.07],
    [0.48, 0.69, 1.44, 2.07, 3],
    [0.69, 1, 1.44, 2.07, 3],
]
# cells (row, column, from 1) that the code wrote as 0.707 but meant 0.354 (facts.md)
SLIPS = {
    "force_moment": [(4, 4), (4, 5), (5, 3)],
    "translation_depth": [(3, 5), (4, 4), (5, 1), (5, 2), (5, 3)],
}
FACTS = {"force_moment": FACTS_FM, "translation_depth": FACTS_TD, "reward": FACTS_L2}


def random_inputs(system: RuleSystem, n: int, seed: int, widen: float = 0.3) -> dict:
    rng = np.random.default_rng(seed)
    out = {}
    for name in system.inputs:
        lo, hi = system.variables[name].universe
        w = hi - lo
        out[name] = rng.uniform(lo - widen * w, hi + widen * w, n)
    return out


def middle_inputs(system: RuleSystem) -> dict[str, float]:
    return {n: float(np.mean(system.variables[n].universe)) for n in system.inputs}


def grid_spec(table: str, set_name: str) -> dict[str, Any]:
    g = RAW[table]["sets"][set_name]["grid"]
    variables = RAW[table]["variables"]
    return {
        "rows": g["rows"],
        "cols": g["cols"],
        "row_terms": g.get("row_terms") or list(variables[g["rows"]]["terms"]),
        "col_terms": g.get("col_terms") or list(variables[g["cols"]]["terms"]),
        "values": g["values"],
        "scale": 1.0 / RAW[table]["sets"][set_name]["divide_by"],
    }


# ---------------------------------------------------------------------- values at term peaks
@pytest.mark.parametrize(("table", "set_name"), FIRST_LAYER)
def test_cell_value_at_term_peaks(table: str, set_name: str) -> None:
    """At a row term's peak and a column term's peak the output is that cell times the scale
    (or, where a neighbour is also 1 there, the plain average of the cells involved)."""
    system, g = SYSTEMS[table], grid_spec(table, set_name)
    rows, cols = g["rows"], g["cols"]
    index_r = {t: i for i, t in enumerate(g["row_terms"])}
    index_c = {t: j for j, t in enumerate(g["col_terms"])}
    points, expected = [], []
    for rt, ct in itertools.product(g["row_terms"], g["col_terms"]):
        r_on = [rt, *ALSO_ONE.get((table, rows, rt), [])]
        c_on = [ct, *ALSO_ONE.get((table, cols, ct), [])]
        cells = [g["values"][index_r[a]][index_c[b]] for a in r_on for b in c_on]
        expected.append(g["scale"] * sum(cells) / len(cells))
        point = middle_inputs(system)
        point[rows] = float(PEAKS[table][rows][rt])
        point[cols] = float(PEAKS[table][cols][ct])
        points.append(point)
    batch = {n: np.array([p[n] for p in points]) for n in system.inputs}
    got = system.evaluate_all(batch)[set_name]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
    for point, want in zip(points, expected, strict=True):
        assert float(system.evaluate_all(point)[set_name]) == pytest.approx(want, abs=1e-14)


@pytest.mark.parametrize("table", ["paper", "authors"])
def test_variable_peaks_are_the_term_peaks(table: str) -> None:
    """``Variable.peaks`` (tick positions for plots) equals the peaks worked out by hand."""
    for name, peaks in PEAKS[table].items():
        assert SYSTEMS[table].variables[name].peaks == pytest.approx(peaks), name
    # the shoulders sit at the ends of the universe, the inner terms at their peaks
    assert SYSTEMS["paper"].variables["translation_depth"].peaks == pytest.approx(
        {"VB": -1, "B": -0.75, "N": -0.5, "G": -0.25, "VG": 0}
    )


def test_variable_peaks_of_plateaus_and_curves() -> None:
    from mddpg.fuzzy import Trapezoid, Variable
    from mddpg.fuzzy.curves import Gauss, S, Sigmoid

    terms = {
        "a": Trapezoid(-5, 1, 3, 4),
        "b": Gauss(5, 1),
        "c": Sigmoid(7, -1),
        "d": S(8, 9),
        "e": Trapezoid(8, 9, 12, 13),
    }
    var = Variable(name="v", unit="-", universe=(0.0, 10.0), terms=terms)
    assert var.peaks == {"a": 2.0, "b": 5.0, "c": 0.0, "d": 10.0, "e": 10.0}


def test_overlapping_shoulder_averages_by_hand() -> None:
    """Authors' table at force = 25 N (VG shoulder and G peak both 1) and moment = 5 Nm (VB):
    min AND gives weight 1 to (VB, VG) and (VB, G): (1.4142 + 2) / 2 / 4."""
    system = SYSTEMS["authors"]
    out = system.evaluate_all({"force": 25.0, "moment": 5.0, "depth": 0.0, "dz": 0.0})
    assert float(out["force_moment"]) == pytest.approx((math.sqrt(2) + 2) / 2 / 4, abs=1e-14)
    # halfway down the shoulder (force 37.5): VG 0.5, G 0.5, N 0.5
    out = system.evaluate_all({"force": 37.5, "moment": 5.0, "depth": 0.0, "dz": 0.0})
    want = (0.5 * math.sqrt(2) + 0.5 * 2 + 0.5 * 2 * math.sqrt(2)) / 1.5 / 4
    assert float(out["force_moment"]) == pytest.approx(want, abs=1e-14)


@pytest.mark.parametrize(
    ("table", "point", "set_name", "value", "transposed"),
    [
        # depth VB (row 1), dz VG (column 5): 0.7071; the transposed cell holds 0.3536
        ("paper", {"depth": 0, "dz": 2.4}, "translation_depth", 0.7071 / -4, 0.3536 / -4),
        # moment VB (row 1), force VG (column 5): 1.414; the transposed cell holds 0.7071
        ("paper", {"moment": 5, "force": 0}, "force_moment", 1.414 / -4, 0.7071 / -4),
        # depth B (row 2), dz VB (column 1): 2.83; transposed: 4
        ("authors", {"depth": 25, "dz": 0}, "translation_depth", 2 * math.sqrt(2) / 4, 1.0),
        ("authors", {"moment": 5, "force": 0}, "force_moment", math.sqrt(2) / 4, 0.7071 / 4),
    ],
)
def test_grid_is_not_transposed(table, point, set_name, value, transposed) -> None:
    system = SYSTEMS[table]
    full = middle_inputs(system) | {k: float(v) for k, v in point.items()}
    got = float(system.evaluate_all(full)[set_name])
    assert got == pytest.approx(value, abs=1e-12)
    assert abs(got - transposed) > 0.05


def test_second_layer_is_not_transposed() -> None:
    """Paper table: force-moment -1 (its VB level; moment 5, force 100 -> 4 / -4) and
    translation-depth -0.5 (N; depth 0, dz 1.2 -> 2 / -4) select reward row VB, column N:
    1.44 / -3; the transposed inputs select 2.07 / -3."""
    system = SYSTEMS["paper"]
    out = system.evaluate_all({"moment": 5.0, "force": 100.0, "depth": 0.0, "dz": 1.2})
    assert float(out["force_moment"]) == -1.0
    assert float(out["translation_depth"]) == -0.5
    assert float(out["reward"]) == pytest.approx(1.44 / -3, abs=1e-14)
    out = system.evaluate_all({"moment": 2.5, "force": 100.0, "depth": 0.0, "dz": 0.0})
    assert float(out["force_moment"]) == -0.5
    assert float(out["translation_depth"]) == -1.0
    assert float(out["reward"]) == pytest.approx(2.07 / -3, abs=1e-14)


# ---------------------------------------------------------------------- output ranges
@pytest.mark.parametrize("table", ["paper", "authors"])
def test_outputs_stay_within_the_scaled_consequents(table: str) -> None:
    system = SYSTEMS[table]
    out = system.evaluate_all(random_inputs(system, 20000, seed=3))
    for set_name, spec in RAW[table]["sets"].items():
        scaled = np.array(spec["grid"]["values"], dtype=float) / spec["divide_by"]
        lo, hi = scaled.min(), scaled.max()
        assert out[set_name].min() >= lo - 1e-12, set_name
        assert out[set_name].max() <= hi + 1e-12, set_name
        assert out[set_name].max() - out[set_name].min() > 0.5 * (hi - lo)  # not stuck


def test_paper_table_structure_and_range() -> None:
    system = SYSTEMS["paper"]
    assert system.n_rules == 75
    assert system.output == "reward"
    assert set(system.inputs) == {"depth", "dz", "force", "moment"}
    for rule_set in system.sets.values():
        assert rule_set.n_rules == 25
        assert rule_set.and_op == "product"
    assert list(system.sets)[-1] == "reward"  # evaluated after the sets feeding it
    reward = system.evaluate(random_inputs(system, 20000, seed=4, widen=0.1))
    assert reward.min() >= -1.0 and reward.max() < 0.0
    # the worst corner reaches -1 exactly
    worst = system.evaluate({"depth": 0.0, "dz": 0.0, "force": 100.0, "moment": 5.0})
    assert float(worst) == -1.0


def test_authors_table_structure() -> None:
    system = SYSTEMS["authors"]
    assert system.n_rules == 75
    assert {s.and_op for s in system.sets.values()} == {"min"}
    assert system.sets["force_moment"].scale == 0.25
    assert system.sets["reward"].scale == pytest.approx(-1 / 3)


def test_paper_table_has_the_0354_corrections() -> None:
    for set_name, cells in SLIPS.items():
        paper = RAW["paper"]["sets"][set_name]["grid"]
        authors = RAW["authors"]["sets"][set_name]["grid"]
        if set_name == "force_moment":  # facts.md: rows moment largest first, cols force too
            assert paper["row_terms"] == authors["row_terms"] == ["VB", "B", "N", "G", "VG"]
            assert paper["col_terms"] == authors["col_terms"] == ["VB", "B", "N", "G", "VG"]
        for r, c in cells:
            assert paper["values"][r - 1][c - 1] == pytest.approx(0.5 / math.sqrt(2), abs=1e-4)
            assert authors["values"][r - 1][c - 1] == pytest.approx(0.5 * math.sqrt(2), abs=1e-4)
        for r, c in itertools.product(range(5), range(5)):
            if (r + 1, c + 1) in cells:
                continue
            want = FACTS[set_name][r][c]
            assert paper["values"][r][c] == pytest.approx(want, rel=5e-3), (set_name, r, c)
    assert RAW["paper"]["sets"]["reward"]["grid"]["values"] == FACTS_L2


@pytest.mark.parametrize("set_name", ["force_moment", "translation_depth", "reward"])
def test_authors_yaml_equals_facts_tables(set_name: str) -> None:
    values = np.array(RAW["authors"]["sets"][set_name]["grid"]["values"], dtype=float)
    np.testing.assert_allclose(values, FACTS[set_name], rtol=5e-3)


# ---------------------------------------------------------------------- the authors' formula
def _levels(x: float, top: float, wide_first: bool = False) -> list[float]:
    """Memberships of five levels, small to large, peaks at 0, top/4, ..., top; the end levels
    are shoulders; ``wide_first``: the smallest stays 1 up to top/4 and is 0 from top/2."""
    q = top / 4
    x = min(max(x, 0.0), top)
    mu = []
    for k in range(5):
        p = k * q
        if (k == 0 and x <= p) or (k == 4 and x >= p):
            mu.append(1.0)
        else:
            mu.append(max(0.0, 1.0 - abs(x - p) / q))
    if wide_first:
        mu[0] = 1.0 if x <= q else max(0.0, (2 * q - x) / q)
    return mu


def _weighted(rows: list[float], cols: list[float], table: list[list[float]]) -> float:
    num = den = 0.0
    for r, c in itertools.product(range(5), range(5)):
        w = min(rows[r], cols[c])
        num += w * table[r][c]
        den += w
    return num / den


def authors_force_moment(force: float, moment: float) -> float:
    m = _levels(moment, 5.0, wide_first=True)[::-1]  # rows: largest moment first
    f = _levels(force, 100.0, wide_first=True)[::-1]  # cols: largest force first
    return _weighted(m, f, FACTS_FM) / 4


def authors_translation_depth(depth: float, dz: float) -> float:
    return _weighted(_levels(depth, 100.0), _levels(dz, 3.0), FACTS_TD) / 4


def authors_reward(fm: float, td: float) -> float:
    return _weighted(_levels(fm, 1.0), _levels(td, 1.0), FACTS_L2) / -3


def test_authors_table_equals_the_authors_formula() -> None:
    system = SYSTEMS["authors"]
    inputs = random_inputs(system, 400, seed=7, widen=0.1)
    # and every pair of level peaks of the first layer
    peaks = list(itertools.product([0, 25, 50, 75, 100], [0, 1.25, 2.5, 3.75, 5]))
    inputs["force"][: len(peaks)] = [p[0] for p in peaks]
    inputs["moment"][: len(peaks)] = [p[1] for p in peaks]
    peaks = list(itertools.product([0, 25, 50, 75, 100], [0, 0.75, 1.5, 2.25, 3]))
    inputs["depth"][-len(peaks) :] = [p[0] for p in peaks]
    inputs["dz"][-len(peaks) :] = [p[1] for p in peaks]
    out = system.evaluate_all(inputs)
    for k in range(400):
        f, m, d, z = (float(inputs[n][k]) for n in ("force", "moment", "depth", "dz"))
        fm, td = authors_force_moment(f, m), authors_translation_depth(d, z)
        # facts.md rounds 2.8284 to 2.83 and 1.4142 to 1.41: agreement to that rounding
        assert float(out["force_moment"][k]) == pytest.approx(fm, rel=5e-3), (f, m)
        assert float(out["translation_depth"][k]) == pytest.approx(td, rel=5e-3), (d, z)
        assert float(out["reward"][k]) == pytest.approx(authors_reward(fm, td), rel=1e-2)
        # the second layer holds exact two-digit values: fed the engine's own first-layer
        # outputs, the formula agrees to rounding error
        exact = authors_reward(float(out["force_moment"][k]), float(out["translation_depth"][k]))
        assert float(out["reward"][k]) == pytest.approx(exact, abs=1e-12)


# ---------------------------------------------------------------------- the interface
@pytest.mark.parametrize("table", ["paper", "authors"])
def test_scalar_path_equals_vectorised_path(table: str) -> None:
    system = SYSTEMS[table]
    inputs = random_inputs(system, 1000, seed=8)
    vec = system.evaluate_all(inputs)
    for k in range(1000):
        one = system.evaluate_all({n: float(v[k]) for n, v in inputs.items()})
        for name in vec:
            assert abs(float(one[name]) - vec[name][k]) <= 1e-14, (name, k)


def test_array_shapes_and_broadcasting() -> None:
    system = SYSTEMS["paper"]
    rng = np.random.default_rng(9)
    point = {"depth": 12.5, "dz": 0.7, "force": 33.0, "moment": 1.1}
    scalar = system.evaluate(point)
    assert isinstance(scalar, np.ndarray) and scalar.shape == ()
    zero_d = system.evaluate({n: np.asarray(v) for n, v in point.items()})
    assert zero_d.shape == () and float(zero_d) == pytest.approx(float(scalar), abs=1e-14)
    one = system.evaluate({n: np.full(5, v) for n, v in point.items()})
    assert one.shape == (5,)
    np.testing.assert_allclose(one, float(scalar), atol=1e-14)
    # (a, b) arrays
    grid = {n: rng.uniform(*system.variables[n].universe, size=(3, 4)) for n in system.inputs}
    out = system.evaluate(grid)
    assert out.shape == (3, 4)
    flat = system.evaluate({n: v.ravel() for n, v in grid.items()})
    np.testing.assert_array_equal(out.ravel(), flat)
    # a scalar broadcast against an array, and (3, 1) against (4,)
    mixed = system.evaluate({**point, "depth": grid["depth"]})
    assert mixed.shape == (3, 4)
    for idx in np.ndindex(3, 4):
        want = system.evaluate({**point, "depth": float(grid["depth"][idx])})
        assert mixed[idx] == pytest.approx(float(want), abs=1e-14)
    depth, dz = np.array([[0.0], [20.0], [40.0]]), np.array([0.0, 0.6, 1.2, 2.4])
    outer = system.evaluate({**point, "depth": depth, "dz": dz})
    assert outer.shape == (3, 4)
    want = system.evaluate({**point, "depth": float(depth[2, 0]), "dz": float(dz[1])})
    assert outer[2, 1] == pytest.approx(float(want), abs=1e-14)
    # lists and an empty batch
    assert system.evaluate({n: [v, v] for n, v in point.items()}).shape == (2,)
    assert system.evaluate({n: np.zeros(0) for n in system.inputs}).shape == (0,)


def test_evaluate_returns_the_output_set() -> None:
    system = SYSTEMS["paper"]
    inputs = random_inputs(system, 50, seed=10)
    np.testing.assert_array_equal(system.evaluate(inputs), system.evaluate_all(inputs)["reward"])


def test_unknown_and_missing_inputs() -> None:
    system = SYSTEMS["paper"]
    point = {"depth": 1.0, "dz": 0.5, "force": 10.0, "moment": 1.0}
    with pytest.raises(ValueError, match=r"unknown input 'depht'.*did you mean 'depth'\?"):
        system.evaluate({**{k: v for k, v in point.items() if k != "depth"}, "depht": 1.0})
    with pytest.raises(ValueError, match=r"missing input\(s\) moment"):
        system.evaluate({k: v for k, v in point.items() if k != "moment"})
    with pytest.raises(ValueError, match="unknown input 'reward'"):
        system.evaluate({**point, "reward": 0.0})  # a set's output is not an input
    with pytest.raises(ValueError, match="depth, dz, force, moment"):
        system.evaluate({**point, "speed": np.zeros(3)})


def _paper_with(out_of_range: str) -> RuleSystem:
    table = copy.deepcopy(RAW["paper"])
    table["options"] = {"out_of_range": out_of_range}
    return load_rule_system(table, name="paper-copy")


def test_out_of_range_clamp_and_raise() -> None:
    clamp = SYSTEMS["paper"]
    base = {"depth": 10.0, "dz": 0.3, "force": 60.0, "moment": 2.0}
    for name, outside, end in [("depth", 55.0, 40.0), ("dz", -0.5, 0.0), ("force", 1e9, 100.0)]:
        assert float(clamp.evaluate({**base, name: outside})) == float(
            clamp.evaluate({**base, name: end})
        )
        arr = clamp.evaluate({**base, name: np.array([outside, end])})
        assert arr[0] == arr[1]
    strict = _paper_with("raise")
    assert strict.out_of_range == "raise"
    assert float(strict.evaluate({**base, "depth": 40.0})) == float(
        clamp.evaluate({**base, "depth": 40.0})
    )
    msg = r"paper-copy: input 'depth' = 55 is outside its universe \[0, 40\] mm"
    with pytest.raises(ValueError, match=msg):
        strict.evaluate({**base, "depth": 55.0})
    with pytest.raises(ValueError, match=msg):
        strict.evaluate({**base, "depth": np.array([1.0, 55.0, 3.0])})
    with pytest.raises(ValueError, match=r"'moment' = -0.1 is outside"):
        strict.evaluate({**base, "moment": -0.1})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_raise(bad: float) -> None:
    system = SYSTEMS["paper"]
    base = {"depth": 10.0, "dz": 0.3, "force": 60.0, "moment": 2.0}
    with pytest.raises(ValueError, match="'force'.*finite"):
        system.evaluate({**base, "force": bad})
    with pytest.raises(ValueError, match="'force'.*non-finite"):
        system.evaluate({**base, "force": np.array([1.0, bad])})


def test_size_one_arrays_keep_their_shape() -> None:
    """A size-1 array takes the scalar path; the result has the broadcast shape and the value
    of the vectorised path."""
    system = SYSTEMS["paper"]
    point = {"depth": 12.5, "dz": 0.7, "force": 33.0, "moment": 1.1}
    want = system.evaluate({n: np.full(3, v) for n, v in point.items()})[0]
    out = system.evaluate({**point, "depth": np.array([12.5]), "dz": np.array([[0.7]])})
    assert out.shape == (1, 1)
    assert float(out[0, 0]) == pytest.approx(want, abs=1e-14)


def test_size_one_arrays_do_not_warn() -> None:
    """``float()`` of a size-1 array with ndim > 0 is deprecated since NumPy 1.25."""
    system = SYSTEMS["paper"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        out = system.evaluate({"depth": np.array([1.0]), "dz": 0.5, "force": 3.0, "moment": 1.0})
    assert out.shape == (1,)


def test_evaluate_point_equals_evaluate() -> None:
    from mddpg.config import RULES_DIR

    system = load_rule_system(RULES_DIR / "reward" / "paper.yaml")
    rng = np.random.default_rng(5)
    for _ in range(200):
        point = {
            "depth": rng.uniform(-5, 45),
            "dz": rng.uniform(0, 3),
            "force": rng.uniform(0, 120),
            "moment": rng.uniform(0, 6),
        }
        assert system.evaluate_point(point) == float(system.evaluate(point))
    with pytest.raises(ValueError, match="missing input"):
        system.evaluate_point({"depth": 1.0})
