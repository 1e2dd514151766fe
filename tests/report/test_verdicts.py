"""Claims against synthetic runs with known numbers: pairing, hand-checked aggregates,
every verdict, the rule's edge cases, and mistakes the runs reveal."""

from __future__ import annotations

import pytest

from mddpg.report.claims import ClaimsFile
from mddpg.report.discovery import discover
from mddpg.report.stats import Bootstrap, Estimate
from mddpg.report.variants import DEFAULT_POOL, group
from mddpg.report.verdicts import Settings, combine, evaluate, verdict
from mddpg.schema import ConfigError

from .runs import config, make_run

SETTINGS = Settings(last_n=3, min_runs=5, bootstrap=Bootstrap(reps=300))

# steps of each run (every episode the same), per (reward, exploration): IQM of five runs is
# the mean of the middle three
STEPS = {
    ("fuzzy", "ou"): [15, 16, 17, 18, 19],  # IQM 17
    ("time_force", "ou"): [25, 26, 27, 28, 29],  # IQM 27: fuzzy better by 10
    ("fuzzy", "param"): [20, 21, 22, 23, 24],  # IQM 22
    ("time_force", "param"): [10, 11, 12, 13, 14],  # IQM 12: fuzzy worse by 10
    ("fuzzy", "feedback_ou"): [15, 16, 17, 18, 19],  # the same as fuzzy ou
    ("fuzzy", "feedback"): [16, 17],  # two runs only
}


@pytest.fixture(scope="module")
def variants(tmp_path_factory: pytest.TempPathFactory) -> list:
    root = tmp_path_factory.mktemp("sweep")
    k = 0
    for (reward, exploration), steps in STEPS.items():
        for seed, s in enumerate(steps):
            cfg = config(seed=seed, **{"reward.kind": reward, "exploration.kind": exploration})
            evals = {
                "random": {
                    "mddpg": {"steps": [s - 3] * 3, "peak_force": [5.0] * 3},
                    "p_controller": {"steps": [20] * 3, "peak_force": [8.0] * 3},
                }
            }
            make_run(root / str(k), cfg, steps=[s] * 6, evals=evals)
            k += 1
    runs, skipped = discover([root])
    assert not skipped and len(runs) == 27
    return group(runs, DEFAULT_POOL)


def claims(*comparisons: dict, metrics: dict | None = None) -> ClaimsFile:
    steps = {"source": "train", "column": "steps", "better": "lower"}
    return ClaimsFile.model_validate(
        {
            "metrics": metrics or {"final_steps": steps},
            "claims": [{"id": "C", "statement": "s", "comparisons": list(comparisons)}],
        }
    )


def run(variants: list, *comparisons: dict, metrics: dict | None = None) -> list:
    (result,) = evaluate(claims(*comparisons, metrics=metrics), "c.yaml", variants, SETTINGS)
    return result


def test_pairs_per_exploration_with_hand_checked_numbers(variants: list) -> None:
    res = run(
        variants,
        {
            "metric": "final_steps",
            "where": {"exploration.kind": ["ou", "param"]},
            "a": {"reward.kind": "fuzzy"},
            "b": {"reward.kind": "time_force"},
        },
    )
    ou, param = res.rows
    assert (ou.a_variant.label, ou.b_variant.label) == (
        "reward=fuzzy exploration=ou",
        "reward=time_force exploration=ou",
    )
    assert (ou.a.point, ou.b.point, ou.diff.point) == pytest.approx((17.0, 27.0, 10.0))
    assert ou.diff.lo > 0 and ou.poi.point == pytest.approx(1.0) and ou.verdict == "supported"
    assert not ou.paired and ou.a.n == ou.b.n == 5
    assert (param.a.point, param.b.point, param.diff.point) == pytest.approx((22.0, 12.0, -10.0))
    assert param.diff.hi < 0 and param.poi.point == pytest.approx(0.0)
    assert param.verdict == "contradicted"
    assert res.verdict == "contradicted"  # one contradicted comparison is enough
    assert res.counts() == "1 supported, 1 contradicted"


def test_not_worse_margin_and_min_runs(variants: list) -> None:
    base = {"metric": "final_steps", "b": {"exploration.kind": "ou"}, "expect": "not_worse"}
    same = run(variants, {**base, "a": {"exploration.kind": "feedback_ou"}, "margin": 0.5})
    (row,) = same.rows
    assert row.diff.point == 0 and row.diff.lo < -0.5 < row.diff.hi
    assert row.verdict == "inconclusive"  # equal runs, wide interval: not shown within 0.5
    wide = run(variants, {**base, "a": {"exploration.kind": "feedback_ou"}, "margin": 100})
    assert wide.rows[0].verdict == "supported"  # the interval lies above -100
    few = run(variants, {**base, "a": {"exploration.kind": "feedback"}, "margin": 100})
    assert few.rows[0].a.n == 2 and few.rows[0].verdict == "inconclusive"
    assert "fewer than 5 runs (min_runs)" in few.rows[0].note


def test_policies_in_the_same_runs_are_paired_and_constants_compare(variants: list) -> None:
    metrics = {
        "test_steps": {"source": "eval", "column": "steps", "better": "lower"},
        "test_success": {
            "source": "eval",
            "column": "success",
            "better": "higher",
            "aggregate": "mean",
        },
    }
    where = {"reward.kind": "fuzzy", "exploration.kind": "ou"}
    res = run(
        variants,
        {
            "metric": "test_steps",
            "where": where,
            "a": {"policy": "mddpg"},
            "b": {"policy": "p_controller"},
        },
        {
            "metric": "test_success",
            "where": where,
            "a": {"policy": "mddpg"},
            "b": {"value": 1.0},
            "expect": "not_worse",
            "margin": 0.02,
        },
        {
            "metric": "test_success",
            "where": where,
            "a": {"policy": "p_controller"},
            "b": {"value": 1.0},
        },
        metrics=metrics,
    )
    steps, success, p_success = res.rows
    assert steps.paired and steps.a_variant is steps.b_variant
    assert (steps.a.point, steps.b.point) == pytest.approx((14.0, 20.0))  # IQM of s - 3; 20
    assert (steps.diff.point, steps.diff.lo, steps.diff.hi) == pytest.approx((6.0, 3.0, 9.0), abs=3)
    assert steps.verdict == "supported" and "paired" in steps.note
    assert success.constant == 1.0 and success.diff.point == 0.0 and success.verdict == "supported"
    assert p_success.verdict == "inconclusive"  # equal to the constant: d = 0 exactly
    assert res.verdict == "inconclusive"


def test_absent_variants_are_not_run_with_the_reason(variants: list) -> None:
    res = run(
        variants,
        {"metric": "final_steps", "a": {"reward.kind": "fuzzy"}, "b": {"reward.kind": "time"}},
    )
    (row,) = res.rows
    assert row.verdict == "not run" and res.verdict == "not run"
    assert row.note == "no run has reward.kind=time (side b; values in the runs: fuzzy, time_force)"
    res = run(
        variants,
        {
            "metric": "final_steps",
            "where": {"exploration.kind": "feedback"},
            "a": {"reward.kind": "fuzzy"},
            "b": {"reward.kind": "time_force"},
        },
    )
    (row,) = res.rows  # fuzzy feedback exists, no time_force with feedback
    assert row.verdict == "not run"
    assert row.note == "no run has reward.kind=time_force (side b; values in the runs: fuzzy)"


def test_an_item_of_a_where_list_that_no_run_has_is_a_not_run_row(variants: list) -> None:
    """``exploration.kind: [ou, none]`` with no ``none`` runs: the ou row is supported, and
    the claim is not (before: supported on the ou row alone, the missing part silent)."""
    res = run(
        variants,
        {
            "metric": "final_steps",
            "where": {"exploration.kind": ["ou", "none"]},
            "a": {"reward.kind": "fuzzy"},
            "b": {"reward.kind": "time_force"},
        },
    )
    ou, missing = res.rows
    assert ou.verdict == "supported" and missing.verdict == "not run"
    assert missing.note == (
        "no run has exploration.kind=none (where covers exploration.kind = ou, none; values in "
        "the runs: feedback, feedback_ou, ou, param)"
    )
    assert res.verdict == "inconclusive"
    side = run(
        variants,
        {
            "metric": "final_steps",
            "a": {"exploration.kind": ["feedback_ou", "feedback_param"]},
            "b": {"exploration.kind": "ou"},
            "expect": "not_worse",
            "margin": 100,
        },
    )
    assert [r.verdict for r in side.rows] == ["supported", "not run"]
    assert side.rows[1].note.startswith("no run has exploration.kind=feedback_param (side a")


def test_partners_differ_only_under_the_groups_the_sides_name() -> None:
    from mddpg.report.variants import Variant, flatten
    from mddpg.report.verdicts import partners

    def v(name: str, **dotted: object) -> Variant:
        return Variant(name, name, flatten(config(**dotted)), [])

    fuzzy = v("V1")
    tf = v("V2", **{"reward.kind": "time_force", "reward.failure_penalty": 21900})
    other_task = v("V3", **{"reward.kind": "time_force", "task.name": "dual_peg_robot"})
    assert partners(fuzzy, [tf, other_task], ["reward"]) == [tf]
    assert partners(fuzzy, [other_task], ["reward"]) == []
    assert partners(fuzzy, [fuzzy], ["reward"]) == []


def test_config_keys_and_columns_are_checked_against_the_runs(variants: list) -> None:
    bad_key = {"metric": "final_steps", "a": {"reward.knd": "fuzzy"}, "b": {"reward.kind": "time"}}
    with pytest.raises(ConfigError) as err:
        run(variants, bad_key)
    assert str(err.value).startswith(
        "c.yaml: claims[0].comparisons[0].a.reward.knd: not a key of the runs' composed configs"
    )
    assert "(did you mean 'reward.kind'?)" in str(err.value)
    pooled = {
        "metric": "final_steps",
        "where": {"seed": 0},
        "a": {"reward.kind": "fuzzy"},
        "b": {"reward.kind": "time_force"},
    }
    with pytest.raises(ConfigError, match=r"where\.seed: found 'seed', a pooled key"):
        run(variants, pooled)
    column = {"source": "train", "column": "stepz", "better": "lower"}
    with pytest.raises(ConfigError) as err:
        run(
            variants,
            {"metric": "m", "a": {"reward.kind": "fuzzy"}, "b": {"reward.kind": "time_force"}},
            metrics={"m": column},
        )
    assert "metrics.m.column: found 'stepz', not a column of the runs' metrics.csv; allowed:" in (
        str(err.value)
    )
    assert "(did you mean 'steps'?)" in str(err.value)


def test_the_rule_at_its_edges() -> None:
    def e(lo: float, hi: float) -> Estimate:
        return Estimate((lo + hi) / 2, lo, hi, 10)

    assert verdict(e(0.1, 2), "better", 0) == "supported"
    assert verdict(e(0.0, 2), "better", 0) == "inconclusive"  # touching zero is not excluding it
    assert verdict(e(-2, -0.1), "better", 0) == "contradicted"
    assert verdict(e(-0.4, 1), "not_worse", 0.5) == "supported"
    assert verdict(e(-0.6, 1), "not_worse", 0.5) == "inconclusive"
    assert verdict(e(-2, -0.6), "not_worse", 0.5) == "contradicted"
    assert verdict(Estimate.none(), "better", 0) == "inconclusive"
    assert combine(["supported", "supported"]) == "supported"
    assert combine(["supported", "not run"]) == "inconclusive"
    assert combine(["not run", "not run"]) == "not run" and combine([]) == "not run"
    assert combine(["supported", "inconclusive", "contradicted"]) == "contradicted"


def test_a_paired_comparison_counts_the_runs_that_have_both_sides(tmp_path) -> None:
    """7 runs; the trained policy's metric missing in runs 0-1, the P controller's in 2-3:
    5 runs a side, 3 pairs. min_runs 5 makes it inconclusive (before: counted 5, verdict on
    3 pairs)."""
    nan = float("nan")
    for seed in range(7):
        mine = [nan] * 3 if seed in (0, 1) else [10.0 + seed] * 3
        theirs = [nan] * 3 if seed in (2, 3) else [20.0 + seed] * 3
        evals = {"random": {"mddpg": {"steps": mine}, "p_controller": {"steps": theirs}}}
        make_run(tmp_path / str(seed), config(seed=seed), evals=evals)
    runs, _ = discover([tmp_path])
    metrics = {"test_steps": {"source": "eval", "column": "steps", "better": "lower"}}
    res = run(
        group(runs, DEFAULT_POOL),
        {"metric": "test_steps", "a": {"policy": "mddpg"}, "b": {"policy": "p_controller"}},
        metrics=metrics,
    )
    (row,) = res.rows
    assert row.paired and row.a.n == row.b.n == 5
    assert row.verdict == "inconclusive" and "fewer than 5 runs (min_runs)" in row.note
