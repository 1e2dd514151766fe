import math

import numpy as np

from mddpg.exploration.ou import OUNoise


def test_two_steps_by_hand():
    noise = OUNoise(size=3, sigma=0.2, theta=0.15, dt=0.01, rng=np.random.default_rng(7))
    n = np.random.default_rng(7).standard_normal((2, 3))
    x1 = 0.2 * 0.1 * n[0]  # x0 = 0; sigma sqrt(dt) = 0.02
    x2 = x1 * (1 - 0.15 * 0.01) + 0.02 * n[1]
    np.testing.assert_allclose(noise(), x1, rtol=1e-12)
    np.testing.assert_allclose(noise(), x2, rtol=1e-12)


def test_mu_is_an_immediate_offset_and_reset():
    a = OUNoise(size=2, rng=np.random.default_rng(1))
    b = OUNoise(size=2, rng=np.random.default_rng(1))
    b.mu[:] = [0.05, -0.1]
    np.testing.assert_allclose(b() - a(), [0.05, -0.1], atol=1e-15)
    b.reset()
    assert np.all(b._x == 0) and b.mu[0] == 0.05  # mu and sigma survive reset


def test_stationary_std():
    # x is AR(1) with phi = 1 - theta dt and innovation std sigma sqrt(dt)
    noise = OUNoise(size=1, sigma=0.2, theta=0.15, dt=0.01, rng=np.random.default_rng(0))
    noise.theta = 15.0  # faster reversion so 20k samples mix; phi = 0.85
    xs = np.array([noise()[0] for _ in range(20000)])
    expected = 0.2 * 0.1 / math.sqrt(1 - 0.85**2)
    assert abs(xs[1000:].std() / expected - 1) < 0.05


def test_state_round_trip_repeats_stream():
    a = OUNoise(rng=np.random.default_rng(3))
    for _ in range(5):
        a()
    a.sigma, a.mu[2] = 0.11, 0.02
    state = a.state_dict()
    expected = [a() for _ in range(4)]
    b = OUNoise(rng=np.random.default_rng(99))
    b.load_state_dict(state)
    np.testing.assert_array_equal(np.array([b() for _ in range(4)]), np.array(expected))
    assert b.sigma == 0.11
