"""The internal torch kernels of the fast update against their public stand-ins, and the
fallback paths (public kernels, Optimizer.step, non-fused Adam) against the fast path."""

import copy
import dataclasses

import numpy as np
import pytest
import torch

from mddpg.agent import kernels
from mddpg.agent.backprop import ActorPass, CriticPass, FusedAdam
from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.kernels import INTERNAL, PUBLIC, default_kernels, torch_is_tested
from mddpg.agent.networks import NetworkConfig
from mddpg.agent.replay import ReplayBuffer

CONFIGS = {
    "default": DDPGConfig(),
    "no_bn": DDPGConfig(net=NetworkConfig(batch_norm=False)),
    "l2": DDPGConfig(critic_l2=1e-2),
    "deep_narrow": DDPGConfig(
        net=NetworkConfig(actor_hidden=(32, 16, 8), critic_state_width=24, critic_hidden=(16, 12))
    ),
}


def _batches(cfg, k, n=64, seed=0):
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


def _state(agent):
    """Every tensor of the agent (networks, targets, optimiser state), by name."""
    state = agent.state_dict()
    out = {}
    for net in ("actor", "critic", "actor_target", "critic_target"):
        out.update({f"{net}.{k}": v for k, v in state[net].items()})
    for opt in ("actor_opt", "critic_opt"):
        for i, s in state[opt]["state"].items():
            out.update({f"{opt}.{i}.{k}": v for k, v in s.items()})
    return out


def _grads(agent):
    return [p.grad.clone() for p in [*agent.actor.parameters(), *agent.critic.parameters()]]


def _close_grads(got, ref):
    """Equal to float32 rounding; the tolerance scales with the network's largest gradient
    (the biases before a batch norm have a true gradient of 0 and get rounding noise)."""
    scale = max(float(r.abs().max()) for r in ref)
    for g, r in zip(got, ref, strict=True):
        torch.testing.assert_close(g, r, rtol=1e-4, atol=1e-5 * scale)


# ---------------------------------------------------------------------- the kernels one by one
def test_internal_kernels_exist_on_the_tested_torch():
    assert torch_is_tested()  # this suite runs on a tested release (see TESTED_TORCH)
    assert INTERNAL is not None and INTERNAL.direct_adam


@pytest.mark.parametrize("train", [True, False])
def test_public_batch_norm_equals_aten(train):
    g = torch.Generator().manual_seed(0)
    z = torch.randn(64, 32, generator=g) * 3 + 1
    w, b = torch.rand(32, generator=g) + 0.5, torch.randn(32, generator=g)
    stats = [torch.randn(32, generator=g), torch.rand(32, generator=g) + 0.5]
    mine = [t.clone() for t in stats]
    out, mean, invstd = PUBLIC.batch_norm(z, w, b, *mine, train, 0.1, 1e-5)
    ref, ref_mean, ref_invstd = INTERNAL.batch_norm(z, w, b, *stats, train, 0.1, 1e-5)
    torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-6)
    for t, r in zip(mine, stats, strict=True):  # running statistics updated alike
        torch.testing.assert_close(t, r, rtol=1e-6, atol=1e-7)
    if train:
        torch.testing.assert_close(mean, ref_mean, rtol=1e-6, atol=1e-7)
        torch.testing.assert_close(invstd, ref_invstd, rtol=1e-5, atol=0)
    dh = torch.randn(64, 32, generator=g)
    mask = [True, True, True]
    got = PUBLIC.batch_norm_backward(dh, z, w, *stats, mean, invstd, train, 1e-5, mask)
    ref = INTERNAL.batch_norm_backward(dh, z, w, *stats, ref_mean, ref_invstd, train, 1e-5, mask)
    for x, r in zip(got, ref, strict=True):
        torch.testing.assert_close(x, r, rtol=1e-4, atol=1e-5 * float(r.abs().max()))
    only_input = PUBLIC.batch_norm_backward(
        dh, z, w, *stats, mean, invstd, train, 1e-5, [True, False, False]
    )
    assert only_input[1] is None and only_input[2] is None


def test_public_activation_backwards_equal_aten():
    g = torch.Generator().manual_seed(1)
    grad = torch.randn(64, 48, generator=g)
    a = torch.relu(torch.randn(64, 48, generator=g))
    assert torch.equal(PUBLIC.relu_backward(grad, a, 0), INTERNAL.relu_backward(grad, a, 0))
    t = torch.tanh(torch.randn(64, 6, generator=g) * 2)
    torch.testing.assert_close(
        PUBLIC.tanh_backward(grad[:, :6], t), INTERNAL.tanh_backward(grad[:, :6], t)
    )


# ---------------------------------------------------------------------- whole updates
@pytest.mark.parametrize("name", list(CONFIGS))
def test_public_kernels_give_the_same_passes(name):
    """Both passes of one update from the same networks, internal against public kernels:
    critic regression (train mode) and actor loss through the critic in eval mode."""
    cfg = CONFIGS[name]
    agent = DDPG(copy.deepcopy(cfg), seed=3)
    (batch,) = _batches(cfg, 1)
    obs, act = torch.from_numpy(batch.obs), torch.from_numpy(batch.action)
    n = len(obs)
    dq = torch.from_numpy(np.random.default_rng(1).normal(size=(n, 1)).astype(np.float32))
    out = {}
    for k in (INTERNAL, PUBLIC):
        actor, critic = copy.deepcopy(agent.actor), copy.deepcopy(agent.critic)
        ap, cp = ActorPass(actor, kernels=k), CriticPass(critic, kernels=k)
        with torch.no_grad():
            q, cache = cp.forward(obs, act, train=True)
            cp.backward(dq, cache)
            pi, actor_cache = ap.forward(obs, train=True)
            q_pi, cache = cp.forward(obs, pi, train=False)
            ap.backward(cp.action_grad(-1.0 / n, cache), actor_cache)
        stats = [b for net in (actor, critic) for b in net.buffers() if b.is_floating_point()]
        out[k.name] = (q, q_pi, [g.clone() for g in cp.grads], [g.clone() for g in ap.grads], stats)
    for got, ref in zip(out["public"], out["internal"], strict=True):
        if isinstance(got, torch.Tensor):
            torch.testing.assert_close(got, ref, rtol=1e-5, atol=1e-7)
        else:
            _close_grads(got, ref)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_public_kernels_give_the_fast_paths_critic_step(name):
    """Whole updates on the fallback path (public API only) against the internal kernels and
    autograd, each from the internal agent's state: the same critic loss, Q, critic gradients
    and batch-norm statistics. (The actor part follows the updated critic, in which Adam has
    turned the rounding noise of the zero gradients of biases before batch norm into steps of
    +-lr; it is compared pass by pass above.)"""
    cfg = CONFIGS[name]
    fast = DDPG(copy.deepcopy(cfg), seed=3, kernels=INTERNAL)
    public = DDPG(copy.deepcopy(cfg), seed=3, kernels=PUBLIC)
    reference = DDPG(dataclasses.replace(copy.deepcopy(cfg), manual_gradients=False), seed=3)
    n_critic = len(list(fast.critic.parameters()))
    for batch in _batches(cfg, 4):
        for other in (public, reference):
            other.load_state_dict(fast.state_dict())
        lf, lp, lr = fast.update(batch), public.update(batch), reference.update(batch)
        for key in ("critic_loss", "q_mean"):
            assert lp[key] == pytest.approx(lf[key], rel=1e-5, abs=1e-7), key
            assert lr[key] == pytest.approx(lf[key], rel=1e-5, abs=1e-7), key
        critic_grads = _grads(fast)[-n_critic:]
        _close_grads(_grads(public)[-n_critic:], critic_grads)
        _close_grads(_grads(reference)[-n_critic:], critic_grads)
        sf, sp = _state(fast), _state(public)
        for key in sf:
            if "running" in key or "num_batches" in key:
                torch.testing.assert_close(sp[key], sf[key], rtol=1e-5, atol=1e-7, msg=key)


def test_public_path_keeps_state_usable_and_acting_current():
    """Catches, on the fallback path: Optimizer.step run inside the update's inference mode, so
    that Adam's first step creates its state as inference tensors (autograd and in-place use
    outside inference mode then fail), and the folded numpy policy not seeing the updates."""
    agent = DDPG(kernels=PUBLIC, seed=4)
    obs = np.random.default_rng(3).uniform(-1, 1, (9, 12)).astype(np.float32)
    for bt in _batches(agent.cfg, 3):
        agent.act(obs)
        agent.update(bt)
        np.testing.assert_allclose(agent.act(obs), agent.act_reference(obs), rtol=0, atol=1e-6)
    for opt in (agent.actor_opt, agent.critic_opt):
        assert len(opt.state) > 0
        for state in opt.state.values():
            assert not any(t.is_inference() for t in state.values())
    agent.update_reference(_batches(agent.cfg, 1, seed=1)[0])  # autograd works on them
    agent.update(_batches(agent.cfg, 1, seed=2)[0])


def test_optimizer_step_path_is_bit_identical_to_the_direct_kernel():
    """``direct_adam=False`` steps through Optimizer.step (public; the same fused kernel): the
    same numbers to the last bit as calling the kernel on the flat buffers."""
    cfg = CONFIGS["default"]
    direct = DDPG(copy.deepcopy(cfg), seed=1, kernels=INTERNAL)
    stepped = DDPG(
        copy.deepcopy(cfg), seed=1, kernels=dataclasses.replace(INTERNAL, direct_adam=False)
    )
    for batch in _batches(cfg, 6):
        assert direct.update(batch) == stepped.update(batch)
    assert not stepped._adams[0].fast and direct._adams[0].fast and direct._adams[0].flat
    sd, ss = _state(direct), _state(stepped)
    for key in sd:
        assert torch.equal(ss[key], sd[key]), key


def test_per_tensor_fused_adam_is_bit_identical_to_optimizer_step():
    """FusedAdam without a flat layout (one kernel call per parameter) against Adam.step()."""
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(7, 33), torch.nn.ReLU(), torch.nn.Linear(33, 3))
    ref = copy.deepcopy(net)
    opt = torch.optim.Adam(net.parameters(), lr=1e-2, fused=True)
    opt_ref = torch.optim.Adam(ref.parameters(), lr=1e-2, fused=True)
    grads = [torch.zeros_like(p) for p in net.parameters()]
    adam = FusedAdam(opt, grads)
    assert adam.fast and not adam.flat
    g = torch.Generator().manual_seed(0)
    for _ in range(5):
        for buf, p in zip(grads, ref.parameters(), strict=True):
            buf.copy_(torch.randn(buf.shape, generator=g))
            p.grad = buf.clone()
        with torch.no_grad():
            adam.step()
        opt_ref.step()
    for p, q in zip(net.parameters(), ref.parameters(), strict=True):
        assert torch.equal(p, q)
    assert opt.state_dict()["state"][0]["step"] == 5


def test_non_fused_adam_fallback_follows_the_fused_one():
    """Where this torch has no fused CPU Adam (``fused_adam=False``: what older torch gives),
    the default Adam runs instead: the same step to float32 rounding."""
    cfg = CONFIGS["default"]
    fused = DDPG(copy.deepcopy(cfg), seed=2, kernels=INTERNAL)
    plain = DDPG(
        copy.deepcopy(cfg), seed=2, kernels=dataclasses.replace(INTERNAL, fused_adam=False)
    )
    assert not plain.actor_opt.param_groups[0]["fused"]
    for batch in _batches(cfg, 4):
        plain.load_state_dict(fused.state_dict())
        fused.update(batch)
        plain.update(batch)
        sf, sp = _state(fused), _state(plain)
        for key in sf:
            torch.testing.assert_close(sp[key], sf[key], rtol=1e-5, atol=1e-7, msg=key)


# ---------------------------------------------------------------------- the choice
def test_default_kernels_follow_the_environment_variable(monkeypatch):
    monkeypatch.delenv(kernels.ENV_VAR, raising=False)
    assert default_kernels() is INTERNAL
    monkeypatch.setenv(kernels.ENV_VAR, "public")
    assert default_kernels() is PUBLIC
    assert DDPG().kernels is PUBLIC
    monkeypatch.setenv(kernels.ENV_VAR, " Internal ")
    assert default_kernels() is INTERNAL
    monkeypatch.setenv(kernels.ENV_VAR, "fast")
    with pytest.raises(RuntimeError, match="MDDPG_TORCH_KERNELS='fast'; allowed: internal, public"):
        default_kernels()


def test_an_untested_torch_gets_the_public_kernels(monkeypatch):
    monkeypatch.delenv(kernels.ENV_VAR, raising=False)
    monkeypatch.setattr(kernels, "torch_is_tested", lambda: False)
    assert default_kernels() is PUBLIC
    monkeypatch.setenv(kernels.ENV_VAR, "internal")  # forced on at the user's risk
    assert default_kernels() is INTERNAL
    monkeypatch.setattr(kernels, "INTERNAL", None)  # a torch without one of the kernels
    with pytest.raises(RuntimeError, match="lacks a kernel"):
        default_kernels()


@pytest.mark.parametrize(
    ("version", "tested"),
    [("2.13.0+cpu", True), ("2.13.1", True), ("2.12.1+cu121", False), ("2.14.0", False)],
)
def test_torch_is_tested(version, tested):
    assert torch_is_tested(version) is tested
