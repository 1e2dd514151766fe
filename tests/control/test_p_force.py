"""The P force controller (Eqs. 6-7) and the direct action map (mddpg/control/p_force.py)."""

import numpy as np
import pytest

from mddpg.control import DirectActionMap, PForceController


def test_eq6_eq7_and_clamp():
    c = PForceController("paper_sim")
    fm = np.array([[10.0, -20.0, 50.0, 1.0, -2.0, 0.5]])
    a = np.array([[0.1, -0.2, 0.0, 0.2, 0.0, -0.1]])
    ex, ae = c.map(a, fm)
    ae_ref = np.array([0.003 * 10, 0.003 * -20, 0.02 * (50 - 100), 0.01, -0.02, 0.005])
    np.testing.assert_allclose(ae[0], ae_ref)
    np.testing.assert_allclose(ex[0], ae_ref * (1 + a[0]))
    ex, _ = c.map(np.zeros((1, 6)), np.array([[0, 0, -1000.0, 500.0, 0, 0]]))
    assert ex[0, 2] == -3.0 and ex[0, 3] == 0.5  # step limits
    ex1, ae1 = c.map_one(a[0].tolist(), fm[0].tolist())
    np.testing.assert_allclose(ex1, c.map(a, fm)[0][0], rtol=1e-15)


def test_free_peg_descends_2mm():
    c = PForceController("paper_sim")
    ex, _ = c.map(np.zeros((1, 6)), np.zeros((1, 6)))
    assert ex[0, 2] == pytest.approx(-2.0)


def test_controller_from_a_mapping_and_a_loaded_table():
    c = PForceController("authors_code")
    assert c.table.name == "authors_code" and c.kp[2] == 0.015
    np.testing.assert_array_equal(c.low, -0.2)
    np.testing.assert_array_equal(c.high, 0.2)
    again = PForceController(c.table)
    assert again.table is c.table


def test_direct_action_map_passes_the_action_through():
    d = DirectActionMap(2.0, 0.25)
    np.testing.assert_array_equal(d.high, [2, 2, 2, 0.25, 0.25, 0.25])
    a = np.array([[0.5, -1.0, 2.0, 0.1, 0.0, -0.2]])
    ex, expert = d.map(a, np.ones((1, 6)))
    np.testing.assert_array_equal(ex, a)
    np.testing.assert_array_equal(expert, 0.0)
    assert d.map_one(a[0].tolist(), [0.0] * 6) == (a[0].tolist(), [0.0] * 6)

    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="translation: found"):
            DirectActionMap(bad)
