import numpy as np
import pytest

from mddpg.agent.normalizer import BoundsNormalizer


def test_maps_bounds_to_unit_interval_and_clips():
    norm = BoundsNormalizer(low=[0.0, -10.0], high=[10.0, 10.0])
    np.testing.assert_allclose(norm(np.array([5.0, 5.0])), [0.0, 0.5])
    np.testing.assert_allclose(norm(np.array([[0.0, 10.0], [20.0, -20.0]])), [[-1, 1], [1, -1]])
    assert norm(np.zeros(2)).dtype == np.float32


def test_rejects_bad_bounds():
    with pytest.raises(ValueError, match="indices \\[1\\]"):
        BoundsNormalizer(low=[0.0, 1.0], high=[1.0, 1.0])
