"""Flat parameter/gradient/optimiser buffers (mddpg.agent.flat) and how DDPG uses them."""

import copy
import io
import math

import numpy as np
import pytest
import torch
from test_backprop import CONFIGS, _batches, _tensors

from mddpg.agent.adam import public_adam_step
from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.flat import UNIT, FlatLayout
from mddpg.exploration.param_noise import PerturbedActor

ADAM = dict(
    amsgrad=False,
    lr=1e-2,
    beta1=0.9,
    beta2=0.999,
    weight_decay=0.0,
    eps=1e-8,
    maximize=False,
    grad_scale=None,
    found_inf=None,
)


def _inside(t, flat):
    start = flat.data_ptr()
    end = start + flat.numel() * flat.element_size()
    return start <= t.data_ptr() < end


def _flat_invariants(agent):
    """Every parameter, normalisation statistic, gradient and Adam moment is a flat view."""
    n_actor = agent._actor_layout.numel
    for net, flat in [
        (agent.actor, agent._online[:n_actor]),
        (agent.critic, agent._online[n_actor:]),
        (agent.actor_target, agent._target[:n_actor]),
        (agent.critic_target, agent._target[n_actor:]),
    ]:
        layout = agent._actor_layout if net in (agent.actor, agent.actor_target) else None
        layout = layout or agent._critic_layout
        for p, v in zip(net.parameters(), layout.views(flat), strict=True):
            assert p.data_ptr() == v.data_ptr() and p.shape == v.shape
    for net, bufs in [
        (agent.actor, agent._online_buf),
        (agent.critic, agent._online_buf),
        (agent.actor_target, agent._target_buf),
        (agent.critic_target, agent._target_buf),
    ]:
        for name, b in net.named_buffers():
            if name != "action_bound":
                assert _inside(b, bufs[b.dtype]), name
    for net, grad in [(agent.actor, agent._actor_grad), (agent.critic, agent._critic_grad)]:
        for p in net.parameters():
            if p.grad is not None:
                assert _inside(p.grad, grad)
    if agent._adams is not None:
        for adam, opt in zip(agent._adams, (agent.actor_opt, agent.critic_opt), strict=True):
            assert adam.flat
            for p in opt.param_groups[0]["params"]:
                for key in ("exp_avg", "exp_avg_sq"):
                    assert any(_inside(opt.state[p][key], t) for t in getattr(adam, key + "s"))


def test_layout_segments_keep_each_tensors_vector_tail_split():
    layout = FlatLayout([(64, 12), (64,), (6, 64), (6,), (5, 3), (64,), (2,)])
    # full multiples of UNIT merge; a tail closes the segment, the next starts aligned
    assert layout.offsets == [0, 768, 832, 1216, 1280, 1344, 1408]
    assert layout.segments == [(0, 1222), (1280, 1295), (1344, 1410)]
    assert layout.numel % UNIT == 0 and layout.numel == 1472
    flat = layout.zeros()
    views = layout.views(flat)
    assert [tuple(v.shape) for v in views] == [tuple(s) for s in layout.shapes]
    views[3].fill_(1.0)
    assert flat[1216:1222].eq(1).all() and flat.sum() == 6


@pytest.mark.parametrize(
    "shapes",
    [
        [(64, 12), (64,), (64,), (64,), (64, 64), (64,), (64,), (64,), (6, 64), (6,)],
        [(5,), (7,), (3,), (1,), (100,), (33,), (17,), (1000,), (2,), (999,)],
        [(24, 12), (24,), (8, 6), (8,), (16, 32), (16,), (12, 16), (12,), (1, 12), (1,)],
    ],
)
def test_segment_ops_equal_per_tensor_ops(shapes):
    """Fused Adam and lerp_ over the layout's segments == over the tensors, bit for bit (a
    plain concatenation is not: vector and scalar loops round differently)."""
    g = torch.Generator().manual_seed(0)
    layout = FlatLayout(shapes)
    sizes = [math.prod(s) for s in shapes]
    flats = [layout.zeros() for _ in range(5)]  # param, grad, exp_avg, exp_avg_sq, lerp end
    views = [layout.views(f) for f in flats]
    for v in views[0]:
        v.copy_(torch.randn(v.shape, generator=g))
    for v in views[4]:
        v.copy_(torch.randn(v.shape, generator=g))
    tensors = [[v.clone() for v in vs] for vs in views]
    step, steps = torch.zeros(()), [torch.zeros(()) for _ in shapes]
    segs = [layout.segment_views(f) for f in flats]
    for k in range(30):
        scale = 10.0 ** (k % 5 - 2)
        for v, t in zip(views[1], tensors[1], strict=True):
            v.copy_(torch.randn(v.shape, generator=g) * scale)
            t.copy_(v)
        step += 1
        torch._foreach_add_(steps, 1)
        p, gr, m, s, _ = segs
        torch._fused_adam_(p, gr, m, s, [], [step] * len(p), **ADAM)
        torch._fused_adam_(*tensors[:4], [], steps, **ADAM)
        torch._foreach_lerp_(segs[4], segs[0], 0.05)
        torch._foreach_lerp_(tensors[4], tensors[0], 0.05)
    for vs, ts in zip(views, tensors, strict=True):
        for v, t, n in zip(vs, ts, sizes, strict=True):
            assert torch.equal(v, t), n


@pytest.mark.parametrize(
    "shapes",
    [
        [(64, 12), (64,), (64,), (64,), (64, 64), (64,), (64,), (64,), (6, 64), (6,)],
        [(5,), (7,), (3,), (1,), (100,), (33,), (17,), (1000,), (2,), (999,)],
    ],
)
def test_public_adam_over_segments_equals_per_tensor(shapes):
    """The public-op Adam step (the fallback's) over the layout's segments == per tensor."""
    g = torch.Generator().manual_seed(1)
    layout = FlatLayout(shapes)
    flats = [layout.zeros() for _ in range(4)]  # param, grad, exp_avg, exp_avg_sq
    views = [layout.views(f) for f in flats]
    for v in views[0]:
        v.copy_(torch.randn(v.shape, generator=g))
    tensors = [[v.clone() for v in vs] for vs in views]
    segs = [layout.segment_views(f) for f in flats]
    for k in range(1, 31):
        scale = 10.0 ** (k % 5 - 2)
        for v, t in zip(views[1], tensors[1], strict=True):
            v.copy_(torch.randn(v.shape, generator=g) * scale)
            t.copy_(v)
        public_adam_step(*segs, float(k), 1e-2, 0.9, 0.999, 1e-8)
        public_adam_step(*tensors, float(k), 1e-2, 0.9, 0.999, 1e-8)
    for vs, ts in zip(views, tensors, strict=True):
        for v, t in zip(vs, ts, strict=True):
            assert torch.equal(v, t), tuple(t.shape)


def test_parameters_are_flat_views_after_construction_update_and_load():
    cfg = DDPGConfig()
    batches = _batches(cfg, 6, 64)
    a = DDPG(cfg, seed=0)
    _flat_invariants(a)
    for bt in batches[:3]:
        a.update(bt)
    _flat_invariants(a)
    b = DDPG(cfg, seed=5)
    b.load_state_dict(a.state_dict())
    _flat_invariants(b)
    for bt in batches[3:]:
        b.update(bt)
    _flat_invariants(b)
    # a checkpoint goes through torch.save / torch.load
    fh = io.BytesIO()
    torch.save({"agent": b.state_dict()}, fh)
    fh.seek(0)
    c = DDPG(cfg, seed=7)
    c.load_state_dict(torch.load(fh, weights_only=False)["agent"])
    _flat_invariants(c)
    c.update(batches[0])
    _flat_invariants(c)


def test_update_state_is_not_inference_tensors():
    agent = DDPG(seed=1)
    for bt in _batches(agent.cfg, 2, 64):
        agent.update(bt)
    state = agent.state_dict()
    for opt in ("actor_opt", "critic_opt"):
        for s in state[opt]["state"].values():
            assert not any(t.is_inference() for t in s.values())
    tensors = [agent._online, agent._target, agent._actor_grad, agent._critic_grad]
    tensors += [*agent._online_buf.values(), *agent._target_buf.values()]
    assert not any(t.is_inference() for t in tensors)
    agent.update_reference(_batches(agent.cfg, 1, 64)[0])  # autograd still works on them


@pytest.mark.parametrize("name", list(CONFIGS))
def test_manual_update_is_bit_identical_to_autograd(name):
    cfg = CONFIGS[name]
    manual = DDPG(copy.deepcopy(cfg), seed=3)
    reference = DDPG(copy.deepcopy(cfg), seed=3)
    for batch in _batches(cfg, 8, 64):
        lm, lr = manual.update(batch), reference.update_reference(batch)
        assert (lm["actor_loss"], lm["q_mean"]) == (lr["actor_loss"], lr["q_mean"])
        # reported only: a dot product here, F.mse_loss's reduction there
        assert lm["critic_loss"] == pytest.approx(lr["critic_loss"], rel=1e-6)
    tm, tr = _tensors(manual), _tensors(reference)
    for key, ref in tr.items():
        assert torch.equal(tm[key], ref), key


@pytest.mark.parametrize("name", ["default", "no_bn", "deep_narrow"])
def test_optimiser_state_round_trip_and_bit_identical_continuation(name):
    cfg = CONFIGS[name]
    batches = _batches(cfg, 10, 64)
    a = DDPG(copy.deepcopy(cfg), seed=0)
    for bt in batches[:4]:
        a.update(bt)
    snap = a.state_dict()
    b = DDPG(copy.deepcopy(cfg), seed=11)
    b.load_state_dict(snap)
    for opt in ("actor_opt", "critic_opt"):
        sa, sb = snap[opt], b.state_dict()[opt]
        assert sa["param_groups"] == sb["param_groups"]
        assert sa["state"].keys() == sb["state"].keys()
        for i, s in sa["state"].items():
            assert list(s) == list(sb["state"][i]) == ["step", "exp_avg", "exp_avg_sq"]
            for k, v in s.items():
                assert torch.equal(v, sb["state"][i][k]), (opt, i, k)
    for bt in batches[4:]:
        assert a.update(bt) == b.update(bt)
    ta, tb = _tensors(a), _tensors(b)
    for key, ref in ta.items():
        assert torch.equal(tb[key], ref), key
    assert a.n_updates == b.n_updates == 10


def test_folded_policy_sees_every_update_and_load():
    agent = DDPG(seed=4)
    obs = np.random.default_rng(3).uniform(-1, 1, (9, 12)).astype(np.float32)
    tracked = [*agent.actor.parameters(), *agent.actor.buffers()]
    tracked = [t for t in tracked if t is not agent.actor.action_bound]  # a constant
    stats = [agent.actor.body[0][1].running_mean, agent.actor.body[0][1].running_var]
    for bt in _batches(agent.cfg, 3, 64):
        agent.act(obs)
        before = [t._version for t in tracked]
        stat_values = [s.clone() for s in stats]
        agent.update(bt)
        assert all(t._version != v for t, v in zip(tracked, before, strict=True))
        assert not any(torch.equal(s, v) for s, v in zip(stats, stat_values, strict=True))
        np.testing.assert_allclose(agent.act(obs), agent.act_reference(obs), rtol=0, atol=1e-6)
    other = DDPG(seed=9)
    other.act(obs)
    other.load_state_dict(agent.state_dict())
    np.testing.assert_array_equal(other.act(obs), agent.act(obs))


def test_parameter_noise_pairs_the_flat_actor_tensors():
    agent = DDPG(seed=2)
    for bt in _batches(agent.cfg, 3, 64):
        agent.update(bt)
    noisy = PerturbedActor(agent.actor, torch.Generator().manual_seed(0))
    # the copy is independent of the agent's flat buffers
    for p in [*noisy.perturbed.parameters(), *noisy.perturbed.buffers()]:
        assert not _inside(p, agent._online)
    agent.update(_batches(agent.cfg, 1, 64, seed=4)[0])
    noisy.perturb(0.0)
    ref = agent.actor.state_dict()
    for k, v in noisy.perturbed.state_dict().items():
        assert torch.equal(v, ref[k]), k
    noisy.perturb(0.1)
    pert = noisy.perturbed.state_dict()
    for k, v in ref.items():
        same = torch.equal(pert[k], v)
        is_norm = k.startswith("body.") and k.split(".")[2] == "1"  # body.<i>.1 = BatchNorm1d
        assert same == (is_norm or k == "action_bound"), k
