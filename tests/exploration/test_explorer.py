import ast
import copy
import math
import pathlib

import numpy as np
import pytest
import torch

from mddpg.agent.networks import Actor, NetworkConfig, folded_policy
from mddpg.exploration import (
    KINDS,
    ExplorationConfigError,
    ExplorationGroup,
    OUNoise,
    StepFeedback,
    make_exploration,
)
from mddpg.exploration.param_noise import _perturbable
from mddpg.schema import ConfigError

OBS = np.random.default_rng(0).uniform(-1, 1, (64, 12)).astype(np.float32)


def _actor():
    torch.manual_seed(0)
    actor = Actor(NetworkConfig()).eval()
    with torch.no_grad():
        actor.out.weight.mul_(100)  # not almost zero, so perturbations show
    return actor


def _make(kind, table, actor=None, seed=1, gamma=0.95, snapshot=None):
    return make_exploration(
        kind,
        table,
        actor=actor or _actor(),
        action_bound=0.2,
        gamma=gamma,
        rng=np.random.default_rng(seed),
        snapshot=snapshot,
    )


def _pi(actor, obs):
    with torch.no_grad():
        return actor(torch.from_numpy(np.atleast_2d(obs))).numpy().squeeze(0)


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


def test_unknown_kind_is_one_line_with_a_suggestion(table):
    with pytest.raises(ExplorationConfigError) as info:
        make_exploration(
            "feedback-ou",
            table,
            actor=_actor(),
            action_bound=0.2,
            gamma=0.95,
            rng=np.random.default_rng(0),
            kind_source="conf/exploration/feedback.yaml",
        )
    assert isinstance(info.value, ConfigError)
    assert str(info.value) == (
        "conf/exploration/feedback.yaml: kind: found the text 'feedback-ou'; allowed: none | ou "
        "| param | feedback_ou | feedback_param | feedback (did you mean 'feedback_ou'?)"
    )


def test_the_exploration_group_is_checked_whole(table):
    ex = _make({"kind": "ou"}, table)
    assert ex.kind == "ou" and ex.noise is not None
    assert _make(ExplorationGroup(kind="param"), table).perturbed is not None
    with pytest.raises(ExplorationConfigError, match=r"^exploration: sigma: unknown key; allowed"):
        _make({"kind": "ou", "sigma": 0.3}, table)
    with pytest.raises(ExplorationConfigError, match=r"^exploration: kind: missing key$"):
        _make({}, table)


def test_a_bad_table_names_its_source(table):
    table["action_noise"]["dt"] = 0.0
    with pytest.raises(ExplorationConfigError, match=r"^rules/exploration/x.yaml: action_noise.dt"):
        make_exploration(
            "ou",
            table,
            actor=_actor(),
            action_bound=0.2,
            gamma=0.95,
            rng=np.random.default_rng(0),
            source="rules/exploration/x.yaml",
        )


def test_reset_episode_restarts_the_ou_state(table):
    """Catches: OU noise not reset at episode starts (Explorer.reset_episode skipping
    ``noise.reset()``, so the correlated state x of the last episode carries over), and mu kept.
    After a reset the first action is pi(s) + sigma sqrt(dt) z, with sigma the adapted one."""
    actor = _actor()
    ex = _make("feedback_ou", table, actor, seed=3)
    for i in range(30):
        ex.act(OBS[i])
        ex.after_step(_fb(scale=-1.0))  # worse than the expert: sigma grows, mu_z > 0
    sigma = ex.noise.sigma
    assert sigma > 0.2 and np.abs(ex.noise._x).max() > 0.01 and ex.noise.mu[2] > 0
    rng = copy.deepcopy(ex.noise.rng)
    ex.reset_episode()
    z = rng.standard_normal(6)
    expected = np.clip(_pi(actor, OBS[0]) + sigma * math.sqrt(0.01) * z, -0.2, 0.2)
    np.testing.assert_allclose(ex.act(OBS[0]), expected, rtol=0, atol=1e-7)
    assert ex.noise.sigma == sigma  # the adapted sigma survives the episode boundary


@pytest.mark.parametrize(
    ("r_t", "r_e"),
    [(-0.2, -0.5), (-0.5, -0.2)],
    ids=["better_than_expert", "worse_than_expert"],
)
def test_after_step_moves_sigma_and_mu_as_the_paper_says(table, r_t, r_e):
    """Eqs. 11-14 through Explorer.after_step, hand-computed. Catches: action-space feedback
    disconnected (after_step a no-op), dr of Eq. 12 with its sign flipped (r_e - r_t), the rule
    changing a noise the explorer does not act with. Better than the expert (r_t > r_e): sigma
    shrinks; worse: it grows (centred reading of Eq. 13). The executed dz (-0.8 mm) lags the
    expert's (-1.0 mm): mu_z = B_mu sign(dz_e) tanh(dz_e - dz_t) > 0 pushes deeper."""
    actor = _actor()
    ex = _make("feedback_ou", table, actor, seed=4)
    ex.reset_episode()
    a_e = np.array([0.1, 0.0, -1.0, 0.0, 0.0, 0.0])
    a_t = np.array([0.1, 0.0, -0.8, 0.0, 0.0, 0.0])
    ex.after_step(StepFeedback(a_e, a_t, reward=r_t, expert_reward=r_e))
    d_s = math.sqrt(0.2**2 / 6)  # Eq. 11
    dr = r_t - r_e  # Eq. 12
    sigma = 0.2 - 0.005 * (1.0 / (1.0 + math.exp(-dr / (d_s + 1.0))) - 0.5)  # Eq. 13
    mu_z = 0.05 * -1.0 * math.tanh(-1.0 - -0.8)  # Eq. 14
    stats = ex.stats()
    assert stats["d_s"] == pytest.approx(d_s, rel=1e-12)
    assert stats["dr"] == pytest.approx(dr, rel=1e-12)
    assert stats["ou_sigma"] == pytest.approx(sigma, rel=1e-12)
    assert (sigma < 0.2) == (r_t > r_e)
    assert stats["ou_mu_z"] == pytest.approx(mu_z, rel=1e-12) and mu_z > 0
    # the next action uses them: x starts at 0, so a = pi + mu + sigma sqrt(dt) z
    rng = copy.deepcopy(ex.noise.rng)
    noise = sigma * math.sqrt(0.01) * rng.standard_normal(6)
    noise[2] += mu_z
    expected = np.clip(_pi(actor, OBS[1]) + noise, -0.2, 0.2)
    np.testing.assert_allclose(ex.act(OBS[1]), expected, rtol=0, atol=1e-7)


def test_act_clips_to_the_action_bound(table):
    """Catches: exploratory actions not clipped to [-b, b] (or clipped to another bound)."""
    actor = _actor()
    ex = _make("ou", table, actor, seed=2)
    ex.noise.sigma = 50.0  # noise of ~5 per step: most components outside [-0.2, 0.2]
    rng = copy.deepcopy(ex.noise.rng)
    a = np.stack([ex.act(o) for o in OBS[:5]])
    x, ref = np.zeros(6), []
    for o in OBS[:5]:
        x = x * (1 - 0.15 * 0.01) + 50.0 * 0.1 * rng.standard_normal(6)
        ref.append(np.clip(_pi(actor, o) + x, -0.2, 0.2))
    np.testing.assert_allclose(a, np.stack(ref), rtol=0, atol=1e-7)
    assert np.sum(np.abs(a) == np.float32(0.2)) > 15


def test_end_episode_scores_eq16_with_r1_and_the_given_gamma(table):
    """Eq. 16 through Explorer.end_episode, hand-computed. Catches: r1 dropped from Eq. 16
    (success_bonus not passed on), gamma not the one given, the discount running forwards."""
    ex = _make("feedback_param", table, gamma=0.5)
    ex.end_episode([-1.0, -0.5, -0.25], success_bonus=0.3, obs_batch=OBS)
    # 0.25 * -1 + 0.5 * -0.5 + 1 * -0.25 + 0.3
    assert ex.stats()["r_m"] == pytest.approx(-0.45, rel=1e-12)
    assert ex.stats()["r_avg"] == pytest.approx(-0.45, rel=1e-12)
    ex.end_episode([-1.0], success_bonus=0.0, obs_batch=None)  # replay too small: still scored
    assert ex.stats()["r_m"] == -1.0
    assert ex.stats()["r_avg"] == pytest.approx((-0.45 - 1.0) / 2, rel=1e-12)


def test_adapted_param_sigma_scales_the_next_perturbation(table):
    """Catches: the parameter-noise scale never adapted (end_episode leaving sigma alone with a
    batch), or pi_tilde drawn with the initial instead of the adapted sigma. The first episode
    has delta = 0 <= d_p, so Eq. 17 divides sigma by 1.01; the next perturbation is exactly
    theta + sigma z for the generator's next draws z."""
    actor = _actor()
    ex = _make("feedback_param", table, actor)
    ex.end_episode([-1.0] * 10, 0.0, obs_batch=OBS)
    sigma = ex.stats()["param_sigma"]
    assert sigma == pytest.approx(0.15 / 1.01, rel=1e-12) and ex.stats()["d_p"] > 0
    gen = torch.Generator()
    gen.set_state(ex.perturbed.generator.get_state())
    ex.reset_episode()
    pairs = list(zip(_perturbable(ex.perturbed.perturbed), _perturbable(actor), strict=True))
    assert len(pairs) == 6  # weight and bias of three Linear layers
    for p_tilde, p in pairs:
        z = torch.randn(p.shape, generator=gen)
        assert torch.equal(p_tilde, torch.add(p.detach(), z, alpha=sigma))


def test_numpy_snapshot_path_equals_the_torch_path(table):
    """Training acts and measures d_p (Eq. 18) through numpy snapshots of the actors
    (folded_policy); the sequence of actions, d_p and sigma equals the torch modules' one."""
    actor = _actor()
    fast = _make("feedback", table, actor, seed=6, snapshot=folded_policy)
    slow = _make("feedback", table, actor, seed=6)
    for ep in range(3):
        for ex in (fast, slow):
            ex.reset_episode()
        for i in range(5):
            a_fast, a_slow = fast.act(OBS[i + ep]), slow.act(OBS[i + ep])
            np.testing.assert_allclose(a_fast, a_slow, rtol=0, atol=1e-6)
            for ex in (fast, slow):
                ex.after_step(_fb(scale=(-1) ** i))
        for ex in (fast, slow):
            ex.end_episode([-0.5, -0.4, -0.3 * ep], 0.1 * ep, obs_batch=OBS)
        sf, ss = fast.stats(), slow.stats()
        assert sf["d_p"] == pytest.approx(ss["d_p"], rel=1e-5)
        assert sf["param_sigma"] == ss["param_sigma"]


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
