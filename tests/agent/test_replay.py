import numpy as np
import pytest

from mddpg.agent.replay import ReplayBuffer


def _t(i):
    return np.full(2, i), np.full(1, -i), float(i), np.full(2, i + 0.5), i % 2 == 1


def test_fifo_at_capacity_single_adds():
    buf = ReplayBuffer(obs_dim=2, act_dim=1, capacity=3)
    for i in range(5):
        buf.add(*_t(i))
    assert len(buf) == 3
    # slots 0, 1 were overwritten by transitions 3, 4; slot 2 still holds transition 2
    np.testing.assert_array_equal(buf.reward, [3.0, 4.0, 2.0])
    np.testing.assert_array_equal(buf.obs[:, 0], [3.0, 4.0, 2.0])
    np.testing.assert_array_equal(buf.next_obs[:, 1], [3.5, 4.5, 2.5])
    np.testing.assert_array_equal(buf.action[:, 0], [-3.0, -4.0, -2.0])
    np.testing.assert_array_equal(buf.terminated, [1.0, 0.0, 0.0])


def test_batched_add_wraps_like_single_adds():
    a = ReplayBuffer(obs_dim=2, act_dim=1, capacity=4)
    b = ReplayBuffer(obs_dim=2, act_dim=1, capacity=4)
    items = [_t(i) for i in range(7)]
    for it in items:
        a.add(*it)
    b.add(*(np.stack([it[k] for it in items[:2]]) for k in range(5)))
    b.add(*(np.stack([it[k] for it in items[2:]]) for k in range(5)))
    for f in ("obs", "action", "reward", "next_obs", "terminated"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    np.testing.assert_array_equal(b.reward, [4.0, 5.0, 6.0, 3.0])


def test_sample_uses_rng_indices_and_state_round_trip():
    buf = ReplayBuffer(obs_dim=2, act_dim=1, capacity=10)
    for i in range(6):
        buf.add(*_t(i))
    idx = np.random.default_rng(3).integers(0, 6, size=4)
    batch = buf.sample(4, np.random.default_rng(3))
    np.testing.assert_array_equal(batch.reward, idx.astype(np.float32))
    assert batch.obs.dtype == np.float32 and batch.obs.shape == (4, 2)

    other = ReplayBuffer(obs_dim=2, act_dim=1, capacity=10)
    other.load_state_dict(buf.state_dict())
    other.add(*_t(9))
    buf.add(*_t(9))
    np.testing.assert_array_equal(other.reward, buf.reward)
    assert len(other) == 7
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(2, 1, capacity=5).load_state_dict(buf.state_dict())


def test_empty_sample_raises():
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer().sample(1, np.random.default_rng(0))


def test_sample_into_draws_and_writes_what_sample_returns():
    buf = ReplayBuffer(obs_dim=2, act_dim=1, capacity=10)
    for i in range(7):
        buf.add(*_t(i))
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    rows = [np.full((3, 4, 2), -1.0, np.float32), np.full((3, 4, 1), -1.0, np.float32)]
    rows += [np.full((3, 4), -1.0, np.float32)]
    rows += [np.full((3, 4, 2), -1.0, np.float32), np.full((3, 4), -1.0, np.float32)]
    from mddpg.agent.replay import Batch

    for _ in range(3):  # each call the next draw of the generator, as sample's
        expected = buf.sample(4, rng_a)
        buf.sample_into(4, rng_b, Batch(*(r[1] for r in rows)))
        fields = ("obs", "action", "reward", "next_obs", "terminated")
        for field, r in zip(fields, rows, strict=True):
            np.testing.assert_array_equal(r[1], getattr(expected, field))
            assert (r[0] == -1.0).all() and (r[2] == -1.0).all()  # other rows untouched
    assert rng_a.bit_generator.state == rng_b.bit_generator.state


def test_sample_into_an_empty_buffer_is_refused():
    from mddpg.agent.replay import Batch

    out = Batch(*(np.zeros((2, 2), np.float32) for _ in range(5)))
    with pytest.raises(ValueError, match="empty replay"):
        ReplayBuffer(obs_dim=2, act_dim=1, capacity=3).sample_into(2, np.random.default_rng(0), out)
