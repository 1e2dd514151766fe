"""The hand-written update (mddpg.agent.backprop) against the autograd reference."""

import copy

import numpy as np
import pytest
import torch

from mddpg.agent.backprop import ActorPass, CriticPass
from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.networks import NetworkConfig
from mddpg.agent.replay import ReplayBuffer

CONFIGS = {
    "default": DDPGConfig(),
    "no_bn": DDPGConfig(net=NetworkConfig(batch_norm=False)),
    "l2": DDPGConfig(critic_l2=1e-2),
    "no_bn_l2": DDPGConfig(net=NetworkConfig(batch_norm=False), critic_l2=1e-2),
    "deep_narrow": DDPGConfig(
        net=NetworkConfig(
            actor_hidden=(32, 16, 8),
            critic_state_width=24,
            critic_action_width=8,
            critic_hidden=(16, 12),
        ),
        critic_l2=3e-3,
    ),
    "shallow_wide_small_dims": DDPGConfig(
        net=NetworkConfig(
            obs_dim=5, act_dim=2, actor_hidden=(96,), critic_state_width=40, critic_hidden=()
        ),
        tau=0.05,
    ),
}


def _batches(cfg, k, n, seed=0):
    rng = np.random.default_rng(seed)
    o, a = cfg.net.obs_dim, cfg.net.act_dim
    buf = ReplayBuffer(obs_dim=o, act_dim=a, capacity=400)
    buf.add(
        rng.uniform(-1, 1, (400, o)),
        rng.uniform(-0.2, 0.2, (400, a)),
        rng.uniform(-1, 0, 400),
        rng.uniform(-1, 1, (400, o)),
        rng.random(400) < 0.1,
    )
    return [buf.sample(n, rng) for _ in range(k)]


def _tensors(agent):
    """Every number an update touches, by name."""
    state = agent.state_dict()
    out = {}
    for net in ("actor", "critic", "actor_target", "critic_target"):
        out.update({f"{net}.{k}": v for k, v in state[net].items()})
    for opt in ("actor_opt", "critic_opt"):
        for i, s in state[opt]["state"].items():
            out.update({f"{opt}.{i}.{k}": v for k, v in s.items()})
    return out


@pytest.mark.parametrize("n", [64, 37])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_manual_update_equals_autograd(name, n):
    cfg = CONFIGS[name]
    manual = DDPG(copy.deepcopy(cfg), seed=3)
    reference = DDPG(copy.deepcopy(cfg), seed=3)
    reference.cfg.manual_gradients = False
    for batch in _batches(cfg, 5, n):
        lm, lr = manual.update(batch), reference.update(batch)
        for key in lr:
            assert lm[key] == pytest.approx(lr[key], rel=1e-5, abs=1e-7), key
    tm, tr = _tensors(manual), _tensors(reference)
    assert tm.keys() == tr.keys()
    for key, ref in tr.items():
        torch.testing.assert_close(tm[key], ref, rtol=1e-5, atol=1e-7, msg=key)
    exact = sum(torch.equal(tm[k], tr[k]) for k in tr)
    print(f"{name} n={n}: {exact}/{len(tr)} tensors bit-identical")
    for p, p_ref in zip(
        [*manual.actor.parameters(), *manual.critic.parameters()],
        [*reference.actor.parameters(), *reference.critic.parameters()],
        strict=True,
    ):
        torch.testing.assert_close(p.grad, p_ref.grad, rtol=1e-5, atol=1e-7)


def test_reference_and_manual_mix_in_one_agent():
    """update_reference drops the .grad buffers; the next manual update must re-bind them."""
    cfg = DDPGConfig()
    a, b = DDPG(cfg, seed=1), DDPG(DDPGConfig(manual_gradients=False), seed=1)
    batches = _batches(cfg, 4, 64)
    for i, batch in enumerate(batches):
        (a.update_reference if i % 2 else a.update)(batch)
        b.update(batch)
    for key, ref in _tensors(b).items():
        torch.testing.assert_close(_tensors(a)[key], ref, rtol=1e-5, atol=1e-7, msg=key)


def test_manual_update_after_load_state_dict():
    cfg = DDPGConfig()
    batches = _batches(cfg, 6, 64)
    a = DDPG(cfg, seed=0)
    for bt in batches[:3]:
        a.update(bt)
    b = DDPG(DDPGConfig(manual_gradients=False), seed=9)
    b.load_state_dict(a.state_dict())
    for bt in batches[3:]:
        a.update(bt)
        b.update(bt)
    for key, ref in _tensors(b).items():
        torch.testing.assert_close(_tensors(a)[key], ref, rtol=1e-5, atol=1e-7, msg=key)


def test_passes_match_modules_forward_and_running_stats():
    agent = DDPG(seed=2)
    rng = np.random.default_rng(0)
    obs = torch.from_numpy(rng.uniform(-1, 1, (64, 12)).astype(np.float32))
    act = torch.from_numpy(rng.uniform(-0.2, 0.2, (64, 6)).astype(np.float32))
    ref_actor, ref_critic = copy.deepcopy(agent.actor), copy.deepcopy(agent.critic)
    actor, critic = ActorPass(agent.actor), CriticPass(agent.critic)
    with torch.no_grad():
        for train in (False, True):
            ref_actor.train(train), ref_critic.train(train)
            assert torch.equal(actor.forward(obs, train)[0], ref_actor(obs))
            assert torch.equal(critic.forward(obs, act, train)[0], ref_critic(obs, act))
    for mine, ref in [(agent.actor, ref_actor), (agent.critic, ref_critic)]:
        for (k, v), v_ref in zip(mine.state_dict().items(), ref.state_dict().values(), strict=True):
            if "num_batches" not in k:  # the caller of the passes counts batches
                assert torch.equal(v, v_ref), k
