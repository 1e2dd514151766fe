"""StackedDDPG against S ordinary DDPG agents: the same numbers, bit for bit, per seed.

The stacked update computes, per seed, the same kernel calls on the same shapes as
:meth:`mddpg.agent.ddpg.DDPG.update` (``bmm`` over seeds of the single agent's ``mm``/``addmm``,
batch norm over the ``(n, S * C)`` view, reductions per seed in the single agent's order, Adam
and the soft update on each row's layout segments), so an update from the same weights and
batches gives identical bits; these tests assert that (max difference 0).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.kernels import PUBLIC
from mddpg.agent.networks import NetworkConfig
from mddpg.agent.replay import ReplayBuffer
from mddpg.agent.stacked import StackedBatch, StackedDDPG

CONFIGS = {
    "default": DDPGConfig(),
    "no_bn_l2": DDPGConfig(net=NetworkConfig(batch_norm=False), critic_l2=1e-2),
    "deep_narrow": DDPGConfig(
        net=NetworkConfig(
            actor_hidden=(32, 16, 8),
            critic_state_width=24,
            critic_action_width=8,
            critic_hidden=(16, 12),
        ),
        critic_l2=3e-3,
        batch_size=20,
    ),
    "no_critic_hidden": DDPGConfig(
        net=NetworkConfig(
            obs_dim=5, act_dim=2, actor_hidden=(96,), critic_state_width=40, critic_hidden=()
        ),
        tau=0.05,
    ),
}


def _buffers(cfg: DDPGConfig, s: int, seed: int = 0) -> list[ReplayBuffer]:
    rng = np.random.default_rng(seed)
    o, a = cfg.net.obs_dim, cfg.net.act_dim
    out = []
    for _ in range(s):
        buf = ReplayBuffer(obs_dim=o, act_dim=a, capacity=300)
        buf.add(
            rng.uniform(-1, 1, (300, o)),
            rng.uniform(-0.2, 0.2, (300, a)),
            rng.uniform(-1, 0, 300),
            rng.uniform(-1, 1, (300, o)),
            rng.random(300) < 0.1,
        )
        out.append(buf)
    return out


def _flat(state: dict) -> dict[str, torch.Tensor]:
    """Every tensor of a DDPG state dict, by name."""
    out = {}
    for net in ("actor", "critic", "actor_target", "critic_target"):
        out.update({f"{net}.{k}": v for k, v in state[net].items()})
    for opt in ("actor_opt", "critic_opt"):
        for i, s in state[opt]["state"].items():
            out.update({f"{opt}.{i}.{k}": v for k, v in s.items()})
    return out


def _max_difference(a: dict, b: dict) -> float:
    fa, fb = _flat(a), _flat(b)
    assert fa.keys() == fb.keys()
    assert a["n_updates"] == b["n_updates"]
    return max((fa[k].double() - fb[k].double()).abs().max().item() for k in fa)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_update_rounds_equal_single_agents_bit_for_bit(name: str) -> None:
    cfg = CONFIGS[name]
    s, rng = 3, np.random.default_rng(1)
    agents = [DDPG(copy.deepcopy(cfg), seed=10 + k) for k in range(s)]
    stacked = StackedDDPG.from_agents(agents)
    buffers = _buffers(cfg, s)
    for _ in range(4):  # a round, from fresh optimiser states on
        batches = [b.sample(cfg.batch_size, rng) for b in buffers]
        losses = stacked.update(StackedBatch.from_batches(batches))
        single = [a.update(b) for a, b in zip(agents, batches, strict=True)]
        expected = [[h["critic_loss"], h["actor_loss"], h["q_mean"]] for h in single]
        np.testing.assert_array_equal(losses, np.array(expected))
    for a, st in zip(agents, stacked.state_dicts(agents), strict=True):
        assert _max_difference(a.state_dict(), st) == 0.0


def test_public_kernels_equal_single_agents_with_public_kernels() -> None:
    cfg, s, rng = DDPGConfig(), 2, np.random.default_rng(2)
    agents = [DDPG(DDPGConfig(), seed=k, kernels=PUBLIC) for k in range(s)]
    stacked = StackedDDPG.from_agents(agents)
    assert stacked.kernels is PUBLIC
    buffers = _buffers(cfg, s)
    for _ in range(3):
        batches = [b.sample(cfg.batch_size, rng) for b in buffers]
        stacked.update(StackedBatch.from_batches(batches))
        for a, b in zip(agents, batches, strict=True):
            a.update(b)
    for a, st in zip(agents, stacked.state_dicts(agents), strict=True):
        assert _max_difference(a.state_dict(), st) == 0.0


def test_inactive_seeds_are_left_exactly_alone() -> None:
    cfg, s, rng = DDPGConfig(), 3, np.random.default_rng(3)
    agents = [DDPG(DDPGConfig(), seed=k) for k in range(s)]
    stacked = StackedDDPG.from_agents(agents)
    before = stacked.state_dicts(agents)
    buffers = _buffers(cfg, s)
    batches = [b.sample(cfg.batch_size, rng) for b in buffers]
    active = np.array([True, False, True])
    losses = stacked.update(StackedBatch.from_batches(batches), active)
    assert np.isnan(losses[1]).all() and np.isfinite(losses[[0, 2]]).all()
    after = stacked.state_dicts(agents)
    assert _max_difference(before[1], after[1]) == 0.0
    for k in (0, 2):
        agents[k].update(batches[k])
        assert _max_difference(agents[k].state_dict(), after[k]) == 0.0
    # the skipped seed catches up later with its own step counts (Adam bias correction)
    batches = [b.sample(cfg.batch_size, rng) for b in buffers]
    stacked.update(StackedBatch.from_batches(batches))
    for a, b in zip(agents, batches, strict=True):
        a.update(b)
    for a, st in zip(agents, stacked.state_dicts(agents), strict=True):
        assert _max_difference(a.state_dict(), st) == 0.0


def test_state_dicts_round_trip_and_export() -> None:
    cfg, s, rng = DDPGConfig(), 2, np.random.default_rng(4)
    agents = [DDPG(DDPGConfig(), seed=k) for k in range(s)]
    stacked = StackedDDPG.from_agents(agents)
    buffers = _buffers(cfg, s)
    for _ in range(2):
        stacked.update(StackedBatch.from_batches([b.sample(cfg.batch_size, rng) for b in buffers]))
    states = stacked.state_dicts(agents)
    assert set(states[0]) == set(agents[0].state_dict())  # DDPG.state_dict() layout
    fresh = [DDPG(DDPGConfig(), seed=100 + k) for k in range(s)]
    for a, st in zip(fresh, states, strict=True):
        a.load_state_dict(st)  # an ordinary agent loads it
    again = StackedDDPG.from_agents(fresh)
    for st, st2 in zip(states, again.state_dicts(fresh), strict=True):
        assert _max_difference(st, st2) == 0.0
    stacked.export(agents)  # into the live agents: their next updates continue the stacked run
    batches = [b.sample(cfg.batch_size, rng) for b in buffers]
    stacked.update(StackedBatch.from_batches(batches))
    for a, b in zip(agents, batches, strict=True):
        a.update(b)
    for a, st in zip(agents, stacked.state_dicts(agents), strict=True):
        assert _max_difference(a.state_dict(), st) == 0.0


def test_export_actors_moves_only_the_acting_networks() -> None:
    cfg, s, rng = DDPGConfig(), 2, np.random.default_rng(5)
    agents = [DDPG(DDPGConfig(), seed=k) for k in range(s)]
    stacked = StackedDDPG.from_agents(agents)
    buffers = _buffers(cfg, s)
    stacked.update(StackedBatch.from_batches([b.sample(cfg.batch_size, rng) for b in buffers]))
    critic_before = copy.deepcopy(agents[0].critic.state_dict())
    obs = rng.uniform(-1, 1, (5, 12)).astype(np.float32)
    acted = agents[0].act(obs)
    stacked.export_actors(agents)
    expected = stacked.state_dicts(agents)[0]["actor"]
    for k, v in agents[0].actor.state_dict().items():
        assert torch.equal(v, expected[k]), k
    for k, v in agents[0].critic.state_dict().items():
        assert torch.equal(v, critic_before[k]), k
    assert not np.array_equal(agents[0].act(obs), acted)  # the folded policy saw the change


def test_load_refuses_mismatched_agents() -> None:
    a = DDPG(DDPGConfig(), seed=0)
    b = DDPG(DDPGConfig(net=NetworkConfig(actor_hidden=(32,))), seed=1)
    with pytest.raises(ValueError, match="network config"):
        StackedDDPG(DDPGConfig(), 2).load_state_dicts([a.state_dict(), b.state_dict()])
    with pytest.raises(ValueError, match="1 state dicts for 2"):
        StackedDDPG(DDPGConfig(), 2).load_state_dicts([a.state_dict()])
    c = DDPG(DDPGConfig(actor_lr=5e-4), seed=2)
    with pytest.raises(ValueError, match="actor_opt hyper-parameters"):
        StackedDDPG(DDPGConfig(), 2).load_state_dicts([a.state_dict(), c.state_dict()])
