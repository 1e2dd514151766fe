"""The P force controller (Eqs. 6-7) and the direct action map (mddpg/control/p_force.py)."""

from dataclasses import replace

import numpy as np
import pytest

from mddpg.control import AXES, DirectActionMap, PForceController, load_controller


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


# ---------------------------------------------------------------- action composition (modes)
FM = np.array([[10.0, -20.0, 50.0, 1.0, -2.0, 0.5]])  # N, Nm
A = np.array([[0.1, -0.2, 0.05, 0.2, 0.0, -0.1]])
# paper_sim: kp = [0.003, 0.003, 0.02, 0.01, 0.01, 0.01], f_ref_z = 100 N
AE = [0.03, -0.06, -1.0, 0.01, -0.02, 0.005]  # 0.003*10, 0.003*-20, 0.02*(50-100), ...
# shipped residual_scale c = [0.25, 0.25, 10, 0.5, 0.5, 0.5]: c * a
CA = [0.025, -0.05, 0.5, 0.1, 0.0, -0.05]


def controller(mode: str, **scale) -> PForceController:
    table = load_controller("paper_sim")
    c = dict(zip(AXES, table.residual_scale, strict=True)) | scale
    return PForceController(replace(table, mode=mode, residual_scale=tuple(c.values())))


def test_shipped_default_is_multiplicative_eq7_by_hand():
    c = PForceController("paper_sim")
    assert c.mode == "multiplicative"
    ex, ae = c.map(A, FM)
    np.testing.assert_allclose(ae[0], AE, rtol=1e-12)
    # a_e (1 + a): 0.03*1.1, -0.06*0.8, -1*1.05, 0.01*1.2, -0.02*1, 0.005*0.9
    np.testing.assert_allclose(ex[0], [0.033, -0.048, -1.05, 0.012, -0.02, 0.0045], rtol=1e-12)
    assert c.p_controller() is c


def test_residual_by_hand():
    c = controller("residual")
    ex, ae = c.map(A, FM)
    np.testing.assert_allclose(ae[0], AE, rtol=1e-12)
    # a_e + c a: 0.03+0.025, -0.06-0.05, -1+0.5, 0.01+0.1, -0.02+0, 0.005-0.05
    np.testing.assert_allclose(ex[0], [0.055, -0.11, -0.5, 0.11, -0.02, -0.045], atol=1e-15)
    # the zero action is the P controller alone; the lateral revision acts where a_e = 0
    ex0, _ = c.map(np.zeros((1, 6)), np.zeros((1, 6)))
    np.testing.assert_allclose(ex0[0], [0, 0, -2.0, 0, 0, 0], atol=1e-15)  # free descent 2 mm
    ex1, _ = c.map(np.full((1, 6), 0.2), np.zeros((1, 6)))
    np.testing.assert_allclose(ex1[0], [0.05, 0.05, 0.0, 0.1, 0.1, 0.1], atol=1e-15)
    # the clamp applies to a_bar: a_e_z = 0.02 (-1000 - 100) = -22 mm; -22 + 10 * 0.2 -> -3
    ex2, ae2 = c.map(np.full((1, 6), 0.2), np.array([[0, 0, -1000.0, 100.0, 0, 0]]))
    assert ae2[0, 2] == pytest.approx(-22.0) and ex2[0, 2] == -3.0
    assert ex2[0, 3] == 0.5  # 0.01 * 100 + 0.5 * 0.2 = 1.1 deg -> 0.5


def test_direct_by_hand():
    c = controller("direct")
    ex, ae = c.map(A, FM)
    np.testing.assert_allclose(ex[0], CA, atol=1e-15)  # c a, no P controller
    np.testing.assert_allclose(ae[0], AE, rtol=1e-12)  # a_e still given as the expert estimate
    ex0, ae0 = c.map(np.zeros((1, 6)), np.zeros((1, 6)))
    np.testing.assert_array_equal(ex0, 0.0)  # the zero action stands still
    assert ae0[0, 2] == pytest.approx(-2.0)  # ... where the P controller would descend 2 mm
    exb, _ = c.map(np.full((1, 6), -0.2), 1e4 * np.ones((1, 6)))  # forces do not matter
    np.testing.assert_allclose(exb[0], [-0.05, -0.05, -2.0, -0.1, -0.1, -0.1], atol=1e-15)


def test_p_controller_of_a_direct_map_is_eq7_with_the_same_clamp():
    d = controller("direct")
    p = d.p_controller()
    assert p.mode == "multiplicative" and p.table.step_translation == d.table.step_translation
    np.testing.assert_allclose(p.map(np.zeros((1, 6)), FM)[0][0], AE, rtol=1e-12)
    assert d.mode == "direct"  # unchanged


@pytest.mark.parametrize("mode", ["multiplicative", "residual", "direct"])
def test_batched_and_scalar_agree_on_random_inputs(mode):
    c = controller(mode)
    rng = np.random.default_rng(3)
    a = rng.uniform(-0.2, 0.2, (500, 6))
    fm = rng.normal(0, 1, (500, 6)) * [50, 50, 200, 5, 5, 5]  # some hit the clamp
    ex, ae = c.map(a, fm)
    assert np.any(np.abs(ex[:, 2]) == 3.0) or mode == "direct"
    for i in range(len(a)):
        ex1, ae1 = c.map_one(a[i].tolist(), fm[i].tolist())
        np.testing.assert_allclose(ex1, ex[i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ae1, ae[i], rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", ["multiplicative", "residual", "direct"])
def test_modes_in_the_gymnasium_env(mode):
    import gymnasium

    import mddpg  # noqa: F401  (registers the env)

    table = replace(load_controller("paper_sim"), mode=mode)
    env = gymnasium.make("mddpg/PegInHole-v0", controller=table, reward_fn="zero")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6))
    expected_z = 0.0 if mode == "direct" else info["expert_action"][2]
    # executed = a_bar + the task's action noise (sigma 0.005 mm)
    assert info["executed_action"][2] == pytest.approx(expected_z, abs=0.05)
    assert info["expert_action"][2] < -1.0  # the P controller's descent, in every mode
    np.testing.assert_array_equal(env.action_space.high, 0.2)
