import math

import numpy as np
import pytest
import torch
from torch import nn

from mddpg.agent.networks import Actor, NetworkConfig, folded_policy
from mddpg.exploration.bounds import parse_bounds
from mddpg.exploration.param_noise import (
    AdaptiveParamSigma,
    PerturbedActor,
    _perturbable,
    adapt_sigma,
)


def test_distance_eq18_on_hand_made_network():
    actor = nn.Linear(2, 2)
    with torch.no_grad():
        actor.weight.copy_(torch.eye(2))
        actor.bias.zero_()
    pa = PerturbedActor(actor, torch.Generator().manual_seed(0))
    with torch.no_grad():
        pa.perturbed.weight.copy_(torch.tensor([[1.0, 0.5], [0.0, 1.0]]))
        pa.perturbed.bias.copy_(torch.tensor([0.0, 0.3]))
    obs = np.array([[1.0, 2.0], [3.0, -2.0]], np.float32)
    # differences (1.0, 0.3) and (-1.0, 0.3): mean of squares (1 + .09 + 1 + .09) / 4 = 0.545
    assert pa.distance(obs) == pytest.approx(math.sqrt(0.545), rel=1e-6)


def test_perturb_skips_batch_norm_and_has_sigma_std():
    actor = Actor(NetworkConfig(actor_hidden=(64, 64))).eval()
    bn = actor.body[0][1]
    with torch.no_grad():
        bn.running_mean.fill_(0.3)
        bn.weight.fill_(1.7)
    pa = PerturbedActor(actor, torch.Generator().manual_seed(0))
    pa.perturb(0.5)
    on, pe = actor.state_dict(), pa.perturbed.state_dict()
    bn_names = [n for n, m in actor.named_modules() if isinstance(m, nn.BatchNorm1d)]
    assert len(bn_names) == 2
    diffs = []
    for k in on:
        if k.rsplit(".", 1)[0] in bn_names:  # weight, bias and running statistics of batch norm
            assert torch.equal(on[k], pe[k]), k
        elif k != "action_bound":
            diffs.append((pe[k] - on[k]).flatten())
    d = torch.cat(diffs)
    assert len(d) > 5000
    assert abs(d.std().item() - 0.5) < 0.02 and abs(d.mean().item()) < 0.02
    assert torch.equal(pe["action_bound"], on["action_bound"])


def test_perturbation_repeatable_and_restorable():
    actor = Actor(NetworkConfig()).eval()
    a = PerturbedActor(actor, torch.Generator().manual_seed(4))
    b = PerturbedActor(actor, torch.Generator().manual_seed(4))
    a.perturb(0.1)
    b.perturb(0.1)
    obs = np.random.default_rng(0).uniform(-1, 1, (3, 12)).astype(np.float32)
    np.testing.assert_array_equal(a.act(obs), b.act(obs))
    state = a.state_dict()
    a.perturb(0.1)
    c = PerturbedActor(actor, torch.Generator().manual_seed(0))
    c.load_state_dict(state)
    np.testing.assert_array_equal(c.act(obs), b.act(obs))
    c.perturb(0.1)
    np.testing.assert_array_equal(c.act(obs), a.act(obs))


def test_adapt_sigma_rule():
    assert adapt_sigma(0.1, 0.02, 0.05) == pytest.approx(0.101)
    assert adapt_sigma(0.1, 0.05, 0.05) == pytest.approx(0.1 / 1.01)  # d_p >= threshold: shrink


def test_adaptive_sigma_clips_to_bounds(table):
    rule = AdaptiveParamSigma(parse_bounds(table).param_noise)
    rule.sigma = 0.999
    rule.update(distance=0.0, threshold=rule.threshold([], 0.0))
    assert rule.sigma == 1.0  # 0.999 * 1.01 clipped to sigma_max
    rule.sigma = 0.00100001
    rule.update(distance=1.0, threshold=0.05)
    assert rule.sigma == 0.001


def test_distance_eq18_is_the_rms_on_the_numpy_path():
    """Eq. 18 on the path training uses (numpy snapshots of both actors, folded_policy),
    hand-computed. Catches: d_p as a mean absolute difference (or a max, or without the square
    root) on that path. pi(s) = tanh(s) for s >= 0 (identity layers, b = 1); the perturbed
    output layer adds 0.5 s_2 to the first output and 0.3 to the second's bias."""
    cfg = NetworkConfig(obs_dim=2, act_dim=2, action_bound=1.0, actor_hidden=(2,), batch_norm=False)
    actor = Actor(cfg).eval()
    with torch.no_grad():
        for lin in (actor.body[0][0], actor.out):
            lin.weight.copy_(torch.eye(2))
            lin.bias.zero_()
    pa = PerturbedActor(actor, torch.Generator().manual_seed(0), snapshot=folded_policy)
    assert pa._actor_policy is not None  # the numpy path
    with torch.no_grad():
        pa.perturbed.out.weight.copy_(torch.tensor([[1.0, 0.5], [0.0, 1.0]]))
        pa.perturbed.out.bias.copy_(torch.tensor([0.0, 0.3]))
    obs = np.array([[0.5, 1.0], [1.0, 0.2]], np.float32)
    diffs = [
        math.tanh(0.5) - math.tanh(0.5 + 0.5),
        math.tanh(1.0) - math.tanh(1.0 + 0.3),
        math.tanh(1.0) - math.tanh(1.0 + 0.1),
        math.tanh(0.2) - math.tanh(0.2 + 0.3),
    ]
    rms = math.sqrt(sum(d * d for d in diffs) / 4)
    mad = sum(abs(d) for d in diffs) / 4
    assert abs(rms - mad) > 0.02  # the two readings differ clearly here
    assert pa.distance(obs) == pytest.approx(rms, rel=1e-6)
    torch_path = PerturbedActor(actor, torch.Generator().manual_seed(0))
    torch_path.perturbed.load_state_dict(pa.perturbed.state_dict())
    assert torch_path.distance(obs) == pytest.approx(rms, rel=1e-6)


def test_perturb_starts_from_the_current_actor():
    """Catches: pi_tilde perturbing its own previous weights (noise accumulating over
    episodes) instead of a fresh copy of the online actor."""
    actor = Actor(NetworkConfig()).eval()
    pa = PerturbedActor(actor, torch.Generator().manual_seed(1))
    pa.perturb(0.3)
    gen = torch.Generator()
    gen.set_state(pa.generator.get_state())
    pa.perturb(0.1)
    for p_tilde, p in zip(_perturbable(pa.perturbed), _perturbable(actor), strict=True):
        z = torch.randn(p.shape, generator=gen)
        assert torch.equal(p_tilde, torch.add(p.detach(), z, alpha=0.1))
