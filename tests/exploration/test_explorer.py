import ast
import math
import pathlib

import numpy as np
import pytest
import torch

from mddpg.agent.networks import Actor, NetworkConfig
from mddpg.exploration import KINDS, OUNoise, StepFeedback, make_exploration

OBS = np.random.default_rng(0).uniform(-1, 1, (64, 12)).astype(np.float32)


def _actor():
    torch.manual_seed(0)
    actor = Actor(NetworkConfig()).eval()
    with torch.no_grad():
        actor.out.weight.mul_(100)  # not almost zero, so perturbations show
    return actor


def _make(kind, table, actor=None, seed=1):
    return make_exploration(
        kind,
        table,
        actor=actor or _actor(),
        action_bound=0.2,
        gamma=0.95,
        rng=np.random.default_rng(seed),
    )


def _fb(scale=1.0):
    a_e = np.array([0.01, -0.02, -1.0, 0.0, 0.01, 0.0])
    return StepFeedback(a_e, a_e * (1 + 0.1 * scale), reward=-0.5, expert_reward=-0.4)


@pytest.mark.parametrize("kind", KINDS)
def test_uniform_interface(kind, table):
    ex = _make(kind, table)
    ex.reset_episode()
    actions = [ex.act(OBS[i]) for i in range(5)]
    for a in actions:
        assert a.shape == (6,) and np.abs(a).max() <= np.float32(0.2)
        ex.after_step(_fb())
    ex.end_episode([-0.5] * 5, success_bonus=0.0, obs_batch=OBS)
    stats = ex.stats()
    assert set(stats) == {
        "ou_sigma",
        "ou_mu_z",
        "d_s",
        "dr",
        "param_sigma",
        "d_p",
        "delta",
        "r_m",
        "r_avg",
    }
    has_ou, has_param = (
        kind in ("ou", "feedback_ou", "feedback"),
        kind in ("param", "feedback_param", "feedback"),
    )
    assert math.isnan(stats["ou_sigma"]) != has_ou
    assert math.isnan(stats["param_sigma"]) != has_param
    assert math.isnan(stats["d_s"]) != (kind in ("feedback_ou", "feedback"))
    assert math.isnan(stats["r_m"]) != (kind in ("feedback_param", "feedback"))


def test_none_and_ou_actions(table):
    actor = _actor()
    with torch.no_grad():
        pi = actor(torch.from_numpy(OBS[:3])).numpy()
    none = _make("none", table, actor)
    np.testing.assert_allclose(np.stack([none.act(o) for o in OBS[:3]]), pi, rtol=1e-5, atol=1e-7)
    ou = _make("ou", table, actor, seed=5)
    ref = OUNoise(6, 0.2, 0.15, 0.01, np.random.default_rng(5))
    for i in range(3):
        np.testing.assert_allclose(ou.act(OBS[i]), np.clip(pi[i] + ref(), -0.2, 0.2), atol=1e-7)
    ou.after_step(_fb())
    assert ou.stats()["ou_sigma"] == 0.2  # plain OU is not tuned


def test_param_acts_with_perturbed_actor(table):
    actor = _actor()
    ex = _make("param", table, actor)
    a = ex.act(OBS[0])
    np.testing.assert_array_equal(a, ex.perturbed.act(OBS[0]))
    with torch.no_grad():
        assert not np.allclose(a, actor(torch.from_numpy(OBS[:1]))[0].numpy())


def test_plain_param_noise_adapts_to_target(table):
    ex = _make("param", table)
    sigma0 = ex.stats()["param_sigma"]
    ex.end_episode([-1.0], 0.0, obs_batch=OBS)
    d_p, sigma1 = ex.stats()["d_p"], ex.stats()["param_sigma"]
    assert d_p > 0
    assert sigma1 == pytest.approx(sigma0 * 1.01 if d_p < 0.05 else sigma0 / 1.01)
    ex.end_episode([-1.0], 0.0, obs_batch=None)  # replay too small: sigma unchanged
    assert ex.stats()["param_sigma"] == sigma1 and math.isnan(ex.stats()["d_p"])


@pytest.mark.parametrize("rule", ["prose", "as_written"])
def test_feedback_param_readings_move_sigma_opposite_ways(table, rule):
    table["param_noise"].update(delta_rule=rule, update_rate=1.0, epsilon=0.01)
    ex = _make("feedback_param", table)
    ex.end_episode([-1.0] * 10, 0.0, obs_batch=OBS)  # first episode: delta = 0 -> shrink
    assert ex.stats()["param_sigma"] == pytest.approx(0.15 / 1.01)
    ex.end_episode([0.0] * 10, 1.0, obs_batch=OBS)  # far better than the average
    s_better = ex.stats()["param_sigma"]
    ex.end_episode([-100.0] * 10, 0.0, obs_batch=OBS)  # far worse than the average
    s_worse = ex.stats()["param_sigma"]
    d_p_bound = 0.4  # |pi - pi_tilde| <= 2 b, so delta >= 1 always exceeds d_p
    assert ex.stats()["delta"] > d_p_bound or rule == "as_written"
    if rule == "prose":  # better -> less exploration, worse -> more
        assert s_better == pytest.approx(0.15 / 1.01**2)
        assert s_worse == pytest.approx(0.15 / 1.01)
    else:  # as printed: better -> more, worse -> less
        assert s_better == pytest.approx(0.15)
        assert s_worse == pytest.approx(0.15 / 1.01)


def test_feedback_ou_resets_mu_each_episode(table):
    ex = _make("feedback_ou", table)
    ex.after_step(_fb(scale=-1.0))  # executed step 10 % shorter than the expert's
    assert ex.stats()["ou_mu_z"] == pytest.approx(0.05 * math.tanh(0.1))
    sigma = ex.stats()["ou_sigma"]
    ex.reset_episode()
    assert ex.stats()["ou_mu_z"] == 0.0 and ex.stats()["ou_sigma"] == sigma


def test_state_dict_round_trip_repeats_everything(table):
    actor = _actor()

    def run(ex, n):
        out = []
        for ep in range(n):
            ex.reset_episode()
            for i in range(4):
                out.append(ex.act(OBS[i + ep]))
                ex.after_step(_fb(scale=(-1) ** i))
            ex.end_episode([-0.5, -0.4, -0.3, -0.2], 0.1 * ep, obs_batch=OBS)
            out.append(np.array(list(ex.stats().values())))
        return np.concatenate(out)

    a = _make("feedback", table, actor, seed=1)
    run(a, 2)
    state = a.state_dict()
    expected = run(a, 3)
    b = _make("feedback", table, actor, seed=77)
    b.load_state_dict(state)
    np.testing.assert_array_equal(run(b, 3), expected)
    with pytest.raises(ValueError, match="checkpoint is for exploration 'feedback'"):
        _make("ou", table, actor).load_state_dict(state)


def test_unknown_kind_suggests(table):
    with pytest.raises(ValueError, match="did you mean 'feedback_ou'"):
        _make("feedback-ou", table)


def test_actor_in_train_mode_is_used_in_eval_mode(table):
    actor = _actor().train()
    ex = _make("none", table, actor)
    assert ex.act(OBS[0]).shape == (6,)  # batch norm on one sample would fail in train mode
    assert actor.training


def test_exploration_imports_only_upstream_code():
    root = pathlib.Path(__file__).parents[2] / "mddpg" / "exploration"
    banned = ("mddpg.agent", "mddpg.envs", "mddpg.control", "mddpg.rewards", "mddpg.train")
    for path in root.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith(banned), (path, node.module)
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith(banned) for a in node.names), path
