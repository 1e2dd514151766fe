"""The engine against pyfuzzylite (an independent Takagi-Sugeno implementation) on the reward
tables and on a small 3-input rule-list cascade, with product and with min AND, on random inputs,
inputs exactly at breakpoints and inputs outside the universes (clamped)."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mddpg.fuzzy import NoRuleFiredError, RuleSystem, load_rule_system

from ._oracle import AUTHORS, PAPER, FuzzyliteCascade, read_table, term_corners

TOL = 1e-12

# A small cascade of our own: a 3x3 grid feeds a 3-input rule list (2 x 3 x 3 = 18 rules), with a
# trapezoid, shoulders, vertical-edge triangles, uneven spacing and a scaled output.
SMALL: dict[str, Any] = {
    "description": "3-input rule list fed by a grid",
    "output": "final",
    "variables": {
        "angle": {
            "unit": "deg",
            "universe": [-2, 2],
            "terms": {
                "lo": {"left_shoulder": [-1, 0]},
                "mid": [-1, 0, 0.5, 1.5],
                "hi": {"right_shoulder": [0.5, 2]},
            },
        },
        "speed": {"unit": "mm/s", "universe": [0, 10], "terms": {"even": ["s", "m", "l"]}},
        "load": {
            "unit": "N",
            "universe": [0, 1],
            "terms": {"p": [0, 0, 0.6], "q": [0.2, 0.5, 0.8], "r": [0.4, 1, 1]},
        },
        "first": {
            "unit": "-",
            "universe": [-1, 1],
            "terms": {"even": ["neg", "pos"], "shoulders": False},
        },
    },
    "sets": {
        "first": {
            "and": "product",
            "grid": {
                "rows": "angle",
                "cols": "speed",
                "values": [[-1, -0.5, 0.2], [-0.3, 0.1, 0.6], [0.25, 0.8, 1]],
            },
        },
        "final": {
            "and": "product",
            "scale": 0.5,
            "inputs": ["first", "speed", "load"],
            "rules": [
                {"if": {"first": f, "speed": s, "load": x}, "then": round(v, 3)}
                for (f, s, x), v in zip(
                    [(f, s, x) for f in ("neg", "pos") for s in ("s", "m", "l") for x in "pqr"],
                    np.linspace(-3, 2.5, 18).tolist(),
                    strict=True,
                )
            ],
        },
    },
}


def with_and(table: dict[str, Any], and_op: str) -> dict[str, Any]:
    """A copy of ``table`` with every set's AND operator set to ``and_op``."""
    out = copy.deepcopy(table)
    for spec in out["sets"].values():
        spec["and"] = and_op
    return out


def tables() -> dict[str, dict[str, Any]]:
    paper, authors = read_table(PAPER), read_table(AUTHORS)
    return {
        "paper-product": paper,
        "paper-min": with_and(paper, "min"),
        "authors-min": authors,
        "authors-product": with_and(authors, "product"),
        "small-product": SMALL,
        "small-min": with_and(SMALL, "min"),
    }


TABLES = tables()


def sample_inputs(table: dict[str, Any], n: int, seed: int) -> dict[str, np.ndarray]:
    """Per input: random points over the universe widened by 25 % each side, every breakpoint
    and its float neighbours, the universe's ends and far-out values, mixed across inputs."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, spec in table["variables"].items():
        if name in table["sets"]:
            continue
        lo, hi = (float(u) for u in spec["universe"])
        corners = term_corners(spec["terms"], lo, hi)
        special = {p for c in corners.values() for p in c if math.isfinite(p)} | {lo, hi}
        special |= {math.nextafter(p, d) for p in list(special) for d in (-math.inf, math.inf)}
        special |= {lo - 1e6, hi + 1e6, (lo + hi) / 2}
        width = hi - lo
        uniform = rng.uniform(lo - 0.25 * width, hi + 0.25 * width, n)
        picks = rng.choice(np.array(sorted(special)), n)
        out[name] = np.where(rng.random(n) < 0.35, picks, uniform)
    return out


def breakpoint_grid(table: dict[str, Any], set_name: str) -> dict[str, np.ndarray]:
    """Every pair of breakpoints (and midpoints) of a first-layer grid set's two inputs; the other
    inputs at random."""
    spec = table["sets"][set_name]["grid"]
    axes = []
    for name in (spec["rows"], spec["cols"]):
        var = table["variables"][name]
        lo, hi = (float(u) for u in var["universe"])
        corners = term_corners(var["terms"], lo, hi).values()
        pts = sorted({p for c in corners for p in c if lo <= p <= hi} | {lo, hi})
        mids = [(a + b) / 2 for a, b in zip(pts, pts[1:], strict=False)]
        axes.append(np.array([lo - 1, *pts, *mids, hi + 1]))
    rows, cols = np.meshgrid(*axes, indexing="ij")
    inputs = sample_inputs(table, rows.size, seed=5)
    inputs[spec["rows"]] = rows.ravel()
    inputs[spec["cols"]] = cols.ravel()
    return inputs


def assert_match(ours: dict[str, np.ndarray], theirs: dict[str, np.ndarray]) -> None:
    assert set(ours) == set(theirs)
    for name in ours:
        assert np.all(np.isfinite(theirs[name])), name
        np.testing.assert_allclose(ours[name], theirs[name], rtol=0, atol=TOL, err_msg=name)


@pytest.fixture(scope="module", params=list(TABLES))
def pair(request: pytest.FixtureRequest) -> tuple[dict[str, Any], RuleSystem, FuzzyliteCascade]:
    table = TABLES[request.param]
    return table, load_rule_system(copy.deepcopy(table)), FuzzyliteCascade(table)


def test_oracle_has_the_same_rules(pair) -> None:
    table, system, oracle = pair
    assert oracle.n_rules == system.n_rules
    assert set(oracle.inputs) == set(system.inputs)
    for name, spec in table["sets"].items():
        assert system.sets[name].and_op == spec["and"]


def test_vectorised_matches_fuzzylite(pair) -> None:
    table, system, oracle = pair
    inputs = sample_inputs(table, 4000, seed=11)
    assert_match(system.evaluate_all(inputs), oracle(inputs))


def test_scalar_path_matches_fuzzylite(pair) -> None:
    table, system, oracle = pair
    inputs = sample_inputs(table, 150, seed=12)
    theirs = oracle(inputs)
    for k in range(150):
        ours = system.evaluate_all({n: float(v[k]) for n, v in inputs.items()})
        for name, value in ours.items():
            assert value.shape == ()
            assert abs(float(value) - theirs[name][k]) <= TOL, (name, k)


def test_breakpoints_match_fuzzylite(pair) -> None:
    table, system, oracle = pair
    grids = [n for n, s in table["sets"].items() if "grid" in s]
    for set_name in grids:
        spec = table["sets"][set_name]["grid"]
        if spec["rows"] in table["sets"] or spec["cols"] in table["sets"]:
            continue  # a second-layer grid: its inputs are set outputs
        inputs = breakpoint_grid(table, set_name)
        assert_match(system.evaluate_all(inputs), oracle(inputs))


def test_out_of_range_inputs_are_clamped_like_fuzzylite(pair) -> None:
    table, system, oracle = pair
    inputs = sample_inputs(table, 500, seed=13)
    far = {}
    for name, x in inputs.items():
        lo, hi = system.variables[name].universe
        far[name] = np.where(x < (lo + hi) / 2, lo - 1e3 * (hi - lo), hi + 7.5)
    ours, theirs = system.evaluate_all(far), oracle(far)
    assert_match(ours, theirs)
    # and clamping really happened: the same as the universe's ends
    ends = {}
    for name, x in far.items():
        lo, hi = system.variables[name].universe
        ends[name] = np.clip(x, lo, hi)
    assert_match(system.evaluate_all(ends), ours)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_hypothesis_scalars_match_fuzzylite(data: st.DataObject) -> None:
    """Scalar calls on hypothesis-drawn points (near breakpoints, in and out of range)."""
    key = data.draw(st.sampled_from(sorted(TABLES)))
    table = TABLES[key]
    system, oracle = _cached(key)
    point = {}
    for name in system.inputs:
        lo, hi = system.variables[name].universe
        corners = {p for t in system.variables[name].terms.values() for p in t.breakpoints()}
        point[name] = data.draw(
            st.sampled_from(sorted(corners | {lo, hi}))
            | st.floats(lo - (hi - lo), hi + (hi - lo), allow_nan=False),
            label=name,
        )
    ours = system.evaluate_all(point)
    theirs = oracle({n: np.array([v]) for n, v in point.items()})
    for name in table["sets"]:
        assert abs(float(ours[name]) - float(theirs[name][0])) <= TOL, (key, name, point)


_CACHE: dict[str, tuple[RuleSystem, FuzzyliteCascade]] = {}


def _cached(key: str) -> tuple[RuleSystem, FuzzyliteCascade]:
    if key not in _CACHE:
        table = TABLES[key]
        _CACHE[key] = (load_rule_system(copy.deepcopy(table)), FuzzyliteCascade(table))
    return _CACHE[key]


def test_partial_rule_list_with_no_rule_fires_matches_fuzzylite() -> None:
    """Drop the rules of one level; where only that level fires, both give ``no_rule_fires``."""
    table = copy.deepcopy(SMALL)
    final = table["sets"]["final"]
    final["rules"] = [r for r in final["rules"] if r["if"]["load"] != "r"]
    final["partial"] = True
    final["no_rule_fires"] = 0.125
    system, oracle = load_rule_system(copy.deepcopy(table)), FuzzyliteCascade(table)
    inputs = sample_inputs(table, 3000, seed=21)
    ours, theirs = system.evaluate_all(inputs), oracle(inputs)
    assert_match(ours, theirs)
    only_r = np.clip(inputs["load"], 0, 1) >= 0.8  # 'r' alone is active there
    assert only_r.sum() > 100
    np.testing.assert_array_equal(ours["final"][only_r], 0.125)
    # without the fallback value the same inputs raise
    del final["no_rule_fires"]
    strict = load_rule_system(table)
    with pytest.raises(NoRuleFiredError, match="final"):
        strict.evaluate_all(inputs)


def test_a_changed_consequent_is_detected() -> None:
    """The oracle is sensitive: one cell changed by 1e-6 shows up at that cell's peak."""
    table = copy.deepcopy(TABLES["paper-product"])
    table["sets"]["translation_depth"]["grid"]["values"][2][2] += 1e-6
    changed = load_rule_system(table)
    oracle = FuzzyliteCascade(TABLES["paper-product"])
    point = {"depth": np.array([20.0]), "dz": np.array([1.2]), "force": [0.0], "moment": [0.0]}
    diff = changed.evaluate_all(point)["translation_depth"] - oracle(point)["translation_depth"]
    assert abs(float(diff[0]) - 1e-6 / -4) < 1e-15
