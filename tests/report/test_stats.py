"""Statistics over runs with rliable: IQM, intervals, differences, improvement, bands.

The first test is the install check: the ``report`` extra must resolve to versions of rliable,
arch and pandas that import together (arch < 8, which rliable asks for, does not import with
pandas 3) and compute an interval.
"""

from __future__ import annotations

import numpy as np
import pytest

from mddpg.report.stats import Bootstrap, band, difference, estimate, estimates, improvement, iqm

BOOT = Bootstrap(reps=500, confidence=0.95, seed=0)


def test_rliable_imports_and_computes_an_interval() -> None:
    from rliable import library, metrics

    scores = np.array([[1.0], [2.0], [3.0], [4.0], [100.0]])
    point, interval = library.get_interval_estimates(
        {"x": scores},
        lambda s: np.array([metrics.aggregate_iqm(s)]),
        reps=200,
    )
    assert point["x"][0] == pytest.approx(3.0)  # middle three of five: (2 + 3 + 4) / 3
    assert interval["x"].shape == (2, 1) and interval["x"][0, 0] <= 3.0 <= interval["x"][1, 0]


def test_iqm_is_rliables_for_every_column() -> None:
    from rliable import metrics

    rng = np.random.default_rng(1)
    for n in (1, 4, 5, 8, 21):
        x = rng.normal(size=(n, 3))
        for j in range(3):
            assert iqm(x)[j] == pytest.approx(metrics.aggregate_iqm(x[:, j]))
    assert iqm(np.array([[1.0], [2.0], [3.0], [4.0], [100.0]]))[0] == pytest.approx(3.0)


def test_estimates_hand_values_nan_runs_and_determinism() -> None:
    x = np.array([10.0, 11, 12, 13, 14])
    e = estimate(x, "iqm", BOOT)
    assert e.point == pytest.approx(12.0) and e.n == 5 and 10 <= e.lo <= 12 <= e.hi <= 14
    assert estimate(x, "mean", BOOT).point == pytest.approx(12.0)
    assert estimate(x, "median", BOOT).point == pytest.approx(12.0)
    rng = np.random.default_rng(3)
    y = rng.normal(size=40)
    first = estimate(y, "iqm", BOOT)
    # the global state rliable draws from: seeded inside, then restored
    np.random.seed(99)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    assert estimate(y, "iqm", BOOT) == first
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    assert estimate(y, "iqm", Bootstrap(reps=500, seed=1)) != first
    const = estimate(np.full(6, 3.0), "iqm", BOOT)
    assert (const.point, const.lo, const.hi) == (3.0, 3.0, 3.0)
    both = estimates(np.array([[1.0, np.nan], [2.0, 5.0], [3.0, 7.0]]), "mean", BOOT)
    assert both[0].point == pytest.approx(2.0) and both[0].n == 3
    assert both[1].point == pytest.approx(6.0) and both[1].n == 2  # the NaN run left out
    empty = estimate(np.array([np.nan]), "iqm", BOOT)
    assert empty.n == 0 and np.isnan(empty.point)


def test_difference_paired_independent_and_its_sign() -> None:
    a = np.array([10.0, 11, 12, 13, 14])
    same = difference(a, a.copy(), "iqm", BOOT, paired=True)
    assert (same.point, same.lo, same.hi) == (0.0, 0.0, 0.0)  # the same indices on both sides
    loose = difference(a, a.copy(), "iqm", BOOT, paired=False)
    assert loose.point == 0.0 and loose.lo < 0 < loose.hi  # independent draws differ
    far = difference(a + 10, a, "iqm", BOOT)
    assert far.point == pytest.approx(10.0) and far.lo > 0 and far.excludes_zero() == 1
    assert difference(a, a + 10, "iqm", BOOT).excludes_zero() == -1
    assert loose.excludes_zero() == 0


def test_probability_of_improvement() -> None:
    a = np.array([10.0, 11, 12, 13, 14])
    assert improvement(a + 10, a, BOOT).point == pytest.approx(1.0)
    assert improvement(a, a + 10, BOOT).point == pytest.approx(0.0)
    tie = improvement(a, a.copy(), BOOT)
    assert tie.point == pytest.approx(0.5) and tie.lo <= 0.5 <= tie.hi
    # 3 of 5 runs above a constant 11.5: P = 0.6
    assert improvement(a, np.array([11.5]), BOOT).point == pytest.approx(0.6)


def test_band_of_curves() -> None:
    curves = np.array([[0.0, 1, 2], [2.0, 3, 4], [4.0, 5, 6]])
    mean, lo, hi = band(curves, BOOT)
    np.testing.assert_allclose(mean, [2.0, 3.0, 4.0])
    assert np.all(lo <= mean) and np.all(mean <= hi) and np.all(hi - lo > 0)
    assert np.all(lo >= curves.min(axis=0)) and np.all(hi <= curves.max(axis=0))
    again = band(curves, BOOT)
    np.testing.assert_array_equal(again[1], lo)  # seeded: the same band
    one = band(curves[:1], BOOT)
    np.testing.assert_allclose(one[1], curves[0])


def test_episodes_to_threshold_hand_computed():
    import numpy as np

    from mddpg.report.claims import MetricSpec
    from mddpg.report.scores import episodes_to_threshold

    steps = np.array([30, 28, 26, 20, 18, 18, 18], float)
    m = MetricSpec(source="train", column="steps", better="lower", episodes="to_threshold",
                   threshold=20.0, window=3)  # fmt: skip
    # 3-episode means: 28, 24.67, 21.33, 18.67 -> first <= 20 ends at episode 6 (index 5 + 1)
    assert episodes_to_threshold(steps, m) == 6.0
    never = MetricSpec(source="train", column="steps", better="lower", episodes="to_threshold",
                       threshold=10.0, window=3)  # fmt: skip
    assert episodes_to_threshold(steps, never) == 7.0  # censored at the run's length
    up = MetricSpec(source="train", column="success", better="lower", episodes="to_threshold",
                    threshold=0.5, window=2, reach="above")  # fmt: skip
    assert episodes_to_threshold(np.array([0, 0, 1, 1, 1], float), up) == 3.0


def test_threshold_needs_to_threshold():
    import pytest

    from mddpg.report.claims import MetricSpec
    from mddpg.schema import ConfigError, validate

    with pytest.raises(ConfigError, match="threshold: found the number 3.0 with episodes: last"):
        validate(MetricSpec, {"source": "train", "column": "steps", "better": "lower",
                              "threshold": 3}, "claims.yaml")  # fmt: skip


def test_pairwise_improvement_is_rliables_probability_of_improvement() -> None:
    """Catches: ties not counted half, the sides swapped, the tasks summed instead of averaged;
    against rliable's own (Mann-Whitney) function on integer scores with many ties."""
    from rliable.metrics import probability_of_improvement

    from mddpg.report.stats import pairwise_improvement

    rng = np.random.default_rng(5)
    for n, m, tasks in ((20, 20, 1), (7, 13, 1), (10, 6, 3), (20, 20, 1), (9, 11, 2)):
        x = rng.integers(15, 20, (n, tasks)).astype(float)
        y = rng.integers(16, 21, (m, tasks)).astype(float)
        got = pairwise_improvement(x, y)
        assert got.shape == (1,)
        assert got[0] == probability_of_improvement(x, y)  # the same float
    # hand-computed: x = [1, 2], y = [2]: pairs (1 < 2) and (2 == 2): 0 + 0.5 over 2 pairs
    assert pairwise_improvement(np.array([[1.0], [2.0]]), np.array([[2.0]]))[0] == 0.25
