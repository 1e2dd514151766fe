"""The P force controller (Eqs. 6-7) and controller tables."""

import numpy as np
import pytest

from mddpg.control import ControllerConfigError, PForceController, load_controller


def test_tables_load():
    t = load_controller("paper_sim")
    assert t.kp == (0.003, 0.003, 0.02, 0.01, 0.01, 0.01) and t.b == 0.2
    assert t.f_ref[2] == 100.0
    assert load_controller("authors_code").kp[2] == 0.015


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


def test_bad_tables():
    good = {
        "kp": dict.fromkeys(["x", "y", "z", "rx", "ry", "rz"], 0.1),
        "f_ref": dict.fromkeys(["x", "y", "z", "rx", "ry", "rz"], 0.0),
        "b": 0.2,
        "step_limit": {"translation": 1.0, "rotation": 1.0},
    }
    load_controller(good)
    bad = {**good, "kp": {**good["kp"], "zz": 1.0}}
    with pytest.raises(ControllerConfigError, match="did you mean"):
        load_controller(bad)
    with pytest.raises(ControllerConfigError, match="'b'.*positive number"):
        load_controller({**good, "b": -1})
    with pytest.raises(ControllerConfigError, match="did you mean 'paper_sim'"):
        load_controller("paper_sm")
