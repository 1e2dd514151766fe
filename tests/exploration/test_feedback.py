import math

import numpy as np
import pytest

from mddpg.exploration.bounds import parse_bounds
from mddpg.exploration.feedback import (
    ActionNoiseFeedback,
    FeedbackParamSigma,
    StepFeedback,
    action_distance,
    episode_score,
    feedback_threshold,
    mu_z,
    sigma_step,
)
from mddpg.exploration.ou import OUNoise


def test_eq11_rms_distance():
    a_e = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    a_t = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 4.0])
    assert action_distance(a_e, a_t) == pytest.approx(math.sqrt(25 / 6))  # (9 + 16) / 6


def test_eq13_both_readings():
    # dr = 0.5, d_s = 1.5: x = 0.2, sigmoid(0.2) = 0.549834
    assert sigma_step(0.2, 0.5, 1.5, 0.005, "centred") == pytest.approx(
        0.2 - 0.005 * 0.049834, abs=1e-8
    )
    assert sigma_step(0.2, 0.5, 1.5, 0.005, "as_written") == pytest.approx(
        0.2 - 0.005 * 0.549834, abs=1e-8
    )
    # worse than the expert: centred grows, as written still shrinks
    assert sigma_step(0.2, -0.5, 1.5, 0.005, "centred") == pytest.approx(
        0.2 + 0.005 * 0.049834, abs=1e-8
    )
    assert sigma_step(0.2, -0.5, 1.5, 0.005, "as_written") == pytest.approx(
        0.2 - 0.005 * 0.450166, abs=1e-8
    )
    assert sigma_step(0.2, 0.0, 0.0, 0.005, "centred") == 0.2
    with pytest.raises(ValueError, match="sigma_rule"):
        sigma_step(0.2, 0.0, 0.0, 0.005, "centered")


def test_eq14_sign_convention():
    # project frame: Z up, insertion along -z. Expert steps -1.0 mm, executed only -0.8 mm (slower)
    m = mu_z(dz_t=-0.8, dz_e=-1.0, b_mu=0.05)
    assert m == pytest.approx(0.05 * math.tanh(0.2))  # Eq. 14 as printed: tanh(dz_t - dz_e)
    assert m > 0  # a_z > 0 scales the expert's step up (Eq. 7): a_bar_z = -1 * (1 + a_z), deeper
    # the same situation in a frame with insertion along +z gives the same push
    assert mu_z(dz_t=0.8, dz_e=1.0, b_mu=0.05) == pytest.approx(m)
    # faster than the expert pulls the mean back; expert standing still: no push
    assert mu_z(dz_t=-1.2, dz_e=-1.0, b_mu=0.05) == pytest.approx(-m)
    assert mu_z(dz_t=0.3, dz_e=0.0, b_mu=0.05) == 0.0


def test_action_feedback_updates_ou_and_clips(table):
    bounds = parse_bounds(table).action_noise  # b_sigma 0.005, b_mu 0.05, sigma in [0.01, 0.4]
    noise = OUNoise(rng=np.random.default_rng(0))
    rule = ActionNoiseFeedback(bounds)
    a_e = np.array([0.1, 0.0, -1.0, 0.0, 0.0, 0.0])
    a_t = np.array([0.1, 0.0, -0.8, 0.0, 0.0, 0.0])
    rule.update(noise, StepFeedback(a_e, a_t, reward=-0.5, expert_reward=-0.3))
    d_s = math.sqrt(0.04 / 6)
    x = -0.2 / (d_s + 1)
    assert rule.d_s == pytest.approx(d_s) and rule.dr == pytest.approx(-0.2)
    assert noise.sigma == pytest.approx(0.2 - 0.005 * (1 / (1 + math.exp(-x)) - 0.5))
    assert noise.sigma > 0.2  # worse than the expert: more exploration
    np.testing.assert_allclose(noise.mu, [0, 0, 0.05 * math.tanh(0.2), 0, 0, 0])
    noise.sigma = 0.4  # at the upper bound, worse again: stays there
    rule.update(noise, StepFeedback(a_e, a_t, reward=-1.0, expert_reward=0.0))
    assert noise.sigma == 0.4


def test_as_written_eq13_shrinks_to_lower_bound(table):
    table["action_noise"]["sigma_rule"] = "as_written"
    rule = ActionNoiseFeedback(parse_bounds(table).action_noise)
    noise = OUNoise(rng=np.random.default_rng(0))
    fb = StepFeedback(np.zeros(6), np.zeros(6), reward=-1.0, expert_reward=0.0)  # much worse
    for _ in range(200):
        rule.update(noise, fb)
    assert noise.sigma == 0.01  # sigma_min: the printed equation can only shrink sigma


def test_eq16_discounts_backwards_from_the_end():
    # weights gamma^(T-t) = 0.25, 0.5, 1 for t = 0, 1, 2; plus r1
    assert episode_score([-1.0, -0.5, -0.25], gamma=0.5, success_bonus=0.3) == pytest.approx(-0.45)
    assert episode_score([2.0], gamma=0.9, success_bonus=0.0) == 2.0


def test_eq19_both_readings():
    better = dict(score=-10.0, average=-12.0, update_rate=0.1, epsilon=0.01)
    worse = dict(score=-12.0, average=-10.0, update_rate=0.1, epsilon=0.01)
    assert feedback_threshold(**better, rule="as_written") == pytest.approx(0.19)
    assert feedback_threshold(**better, rule="prose") == 0.0
    assert feedback_threshold(**worse, rule="as_written") == 0.0
    assert feedback_threshold(**worse, rule="prose") == pytest.approx(0.19)
    with pytest.raises(ValueError, match="delta_rule"):
        feedback_threshold(**worse, rule="written")


@pytest.mark.parametrize(
    ("rule", "deltas"), [("as_written", [0.0, 0.165, 0.0]), ("prose", [0.0, 0.0, 0.1025])]
)
def test_feedback_param_sigma_sequence(table, rule, deltas):
    table["param_noise"].update(update_rate=0.1, epsilon=0.01, delta_rule=rule)
    fb = FeedbackParamSigma(parse_bounds(table).param_noise, gamma=0.5)
    episodes = [([-1.0, -1.0], 0.0), ([-0.5, 0.0], 0.5), ([-1.0, -1.0, -1.0], 0.0)]
    scores, averages = [-1.5, 0.25, -1.75], [-1.5, -0.625, -1.0]
    for (rewards, bonus), score, avg, delta in zip(episodes, scores, averages, deltas, strict=True):
        assert fb.threshold(rewards, bonus) == pytest.approx(delta)
        assert fb.score == pytest.approx(score) and fb.average == pytest.approx(avg)
    # Eq. 17 with the last delta and the bounds
    fb.sigma = 0.15
    fb.update(distance=0.1, threshold=fb.delta)
    assert fb.sigma == pytest.approx(0.15 * 1.01 if deltas[-1] > 0.1 else 0.15 / 1.01)


def test_action_distance_lists_equal_arrays():
    from mddpg.exploration.feedback import action_distance

    a_e, a_t = [0.1, -0.2, -2.0, 0.01, 0.0, 0.3], [0.0, -0.1, -2.4, 0.0, 0.02, 0.3]
    expected = math.sqrt(sum((x - y) ** 2 for x, y in zip(a_e, a_t, strict=True)) / 6)
    assert action_distance(a_e, a_t) == pytest.approx(expected, rel=1e-15)
    assert action_distance(np.array(a_e), np.array(a_t)) == pytest.approx(expected, rel=1e-15)
