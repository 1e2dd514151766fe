import copy

import numpy as np
import pytest
import torch

from mddpg.agent.networks import Actor, Critic, NetworkConfig, folded_policy


def test_shapes_and_branch_widths():
    cfg = NetworkConfig(critic_state_width=48, critic_action_width=16, critic_hidden=(32, 8))
    actor, critic = Actor(cfg).eval(), Critic(cfg).eval()
    obs, act = torch.zeros(5, 12), torch.zeros(5, 6)
    assert actor(obs).shape == (5, 6)
    assert critic(obs, act).shape == (5, 1)
    assert critic.state_branch[0].out_features == 48
    assert critic.action_branch[0].out_features == 16
    assert critic.body[0][0].in_features == 64  # 48 + 16 concatenated
    assert [m[0].out_features for m in critic.body] == [32, 8]
    assert isinstance(actor.body[0][1], torch.nn.BatchNorm1d)


def test_output_bounded_by_b_and_reaches_it():
    cfg = NetworkConfig(action_bound=0.2)
    actor = Actor(cfg).eval()
    with torch.no_grad():
        actor.out.weight.fill_(50.0)
    out = actor(torch.randn(256, 12, generator=torch.Generator().manual_seed(0)) * 5)
    assert out.abs().max() <= 0.2
    assert out.abs().max() > 0.199  # saturated tanh times b


def test_small_last_layers():
    cfg = NetworkConfig(final_init=3e-3)
    actor, critic = Actor(cfg), Critic(cfg)
    for layer in (actor.out, critic.out):
        assert layer.weight.abs().max() <= 3e-3
        assert layer.bias.abs().max() <= 3e-3
    # hidden layers keep torch's default (much larger) initialisation
    assert actor.body[0][0].weight.abs().max() > 0.1


def test_single_state_needs_eval_mode():
    actor = Actor(NetworkConfig())
    with pytest.raises(ValueError):
        actor.train()(torch.zeros(1, 12))  # batch norm cannot use statistics of one sample
    assert actor.eval()(torch.zeros(1, 12)).shape == (1, 6)


def test_no_batch_norm_option():
    actor = Actor(NetworkConfig(batch_norm=False, actor_hidden=(8,)))
    assert not any(isinstance(m, torch.nn.BatchNorm1d) for m in actor.modules())
    assert actor.train()(torch.zeros(1, 12)).shape == (1, 6)


@pytest.mark.parametrize("batch_norm", [True, False])
def test_folded_policy_equals_eval_actor_and_follows_changes(batch_norm):
    cfg = NetworkConfig(batch_norm=batch_norm, actor_hidden=(32, 16), action_bound=0.3)
    torch.manual_seed(0)
    actor = Actor(cfg)
    with torch.no_grad():
        actor.out.weight.normal_(0, 0.5)  # out of tanh's linear range
        actor.train()(torch.randn(64, 12) * 2 + 0.5)  # non-trivial running statistics
        actor.eval()
    policy = folded_policy(actor)
    obs = np.random.default_rng(0).uniform(-1, 1, (50, 12)).astype(np.float32)

    def ref(x):
        with torch.no_grad():
            return actor.eval()(torch.from_numpy(x)).numpy()

    np.testing.assert_allclose(policy(obs), ref(obs), rtol=0, atol=1e-6)
    assert policy(obs[3]).shape == (6,) and policy(obs[3]).dtype == np.float32
    np.testing.assert_allclose(policy(obs[3]), ref(obs)[3], rtol=0, atol=1e-6)
    before = policy(obs)
    with torch.no_grad():  # an in-place edit (as an optimiser step or a perturbation does)
        actor.body[0][0].weight.add_(0.1)
    assert not np.allclose(policy(obs), before)
    np.testing.assert_allclose(policy(obs), ref(obs), rtol=0, atol=1e-6)
    other = copy.deepcopy(actor)
    with torch.no_grad():
        other.out.bias.fill_(0.05)
    actor.load_state_dict(other.state_dict())
    np.testing.assert_allclose(policy(obs), ref(obs), rtol=0, atol=1e-6)
    actor.train()  # the snapshot is the eval-mode policy whatever the module's mode
    np.testing.assert_allclose(policy(obs), ref(obs), rtol=0, atol=1e-6)


def test_folded_policy_rejects_other_modules():
    with pytest.raises(TypeError, match="Actor-shaped"):
        folded_policy(torch.nn.Linear(3, 3))
