import pytest
import torch

from mddpg.agent.networks import Actor, Critic, NetworkConfig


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
