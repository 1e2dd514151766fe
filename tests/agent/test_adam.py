"""mddpg.agent.adam.Adam against torch.optim.Adam, its checkpoint format, and what it saves: no
torch._dynamo import (the ~1.6 s a torch.optim optimiser costs at start-up)."""

import copy
import dataclasses
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch
from test_backprop import _batches, _tensors

from mddpg.agent import kernels
from mddpg.agent.adam import Adam
from mddpg.agent.ddpg import DDPG, DDPGConfig

SHAPES = [(7, 33), (33,), (3, 33), (3,), (64, 64), (64,), (1,), (130,)]  # tails and full vectors


def _problem(seed):
    """Parameters and a gradient generator: random values, mixed magnitudes (incl. zeros)."""
    g = torch.Generator().manual_seed(seed)
    params = [torch.nn.Parameter(torch.randn(s, generator=g)) for s in SHAPES]

    def grads():
        out = []
        for s in SHAPES:
            x = torch.randn(s, generator=g) * 10 ** float(torch.randint(-6, 2, (), generator=g))
            x[torch.rand(s, generator=g) < 0.05] = 0.0
            out.append(x)
        return out

    return params, grads


def _run_pair(mine, theirs, mine_params, their_params, grads, steps):
    for _ in range(steps):
        for p, q, x in zip(mine_params, their_params, grads(), strict=True):
            p.grad, q.grad = x.clone(), x.clone()
        mine.step()
        theirs.step()


def _assert_same_state(mine, theirs, mine_params, their_params):
    for p, q in zip(mine_params, their_params, strict=True):
        assert torch.equal(p, q)
    sm, st = mine.state_dict(), theirs.state_dict()
    assert sm["param_groups"] == st["param_groups"]
    assert sm["state"].keys() == st["state"].keys()
    for i, s in st["state"].items():
        assert list(sm["state"][i]) == list(s) == ["step", "exp_avg", "exp_avg_sq"]
        for k, v in s.items():
            assert torch.equal(sm["state"][i][k], v), (i, k)
            assert sm["state"][i][k].dtype == v.dtype, (i, k)


@pytest.mark.parametrize("fused", [False, True], ids=["public", "fused"])
@pytest.mark.parametrize(
    ("seed", "lr", "betas", "eps"),
    [(0, 1e-3, (0.9, 0.999), 1e-8), (1, 1e-2, (0.8, 0.99), 1e-6), (2, 0.3, (0.5, 0.9), 1e-3)],
)
def test_steps_are_bit_identical_to_torch_adam(fused, seed, lr, betas, eps):
    """Catches any change of Adam's arithmetic or its order (bias corrections, eps placement,
    lerp vs mul+add): 12 steps on random problems equal torch.optim.Adam's to the last bit,
    fused kernel against Adam(fused=True), public ops against Adam's default CPU path."""
    params, grads = _problem(seed)
    ref = [torch.nn.Parameter(p.detach().clone()) for p in params]
    mine = Adam(params, lr=lr, betas=betas, eps=eps, fused=fused)
    theirs = torch.optim.Adam(ref, lr=lr, betas=betas, eps=eps, fused=fused)
    _run_pair(mine, theirs, params, ref, grads, 12)
    _assert_same_state(mine, theirs, params, ref)
    assert float(mine.state[params[0]]["step"]) == 12


@pytest.mark.parametrize("fused", [False, True], ids=["public", "fused"])
def test_state_dicts_load_both_ways_and_continue_identically(fused):
    """A torch.optim.Adam state dict (what checkpoints held before) loads into Adam and the two
    continue alike; Adam's state dict loads into torch.optim.Adam."""
    params, grads = _problem(3)
    ref = [torch.nn.Parameter(p.detach().clone()) for p in params]
    theirs = torch.optim.Adam(ref, lr=2e-3, fused=fused)
    mine_first = Adam(params, lr=2e-3, fused=fused)
    _run_pair(mine_first, theirs, params, ref, grads, 4)
    mine = Adam(params, lr=0.5, betas=(0.1, 0.2), eps=1.0, fused=fused)  # overwritten by the load
    mine.load_state_dict(copy.deepcopy(theirs.state_dict()))
    assert mine.param_groups[0]["lr"] == 2e-3 and mine.param_groups[0]["betas"] == (0.9, 0.999)
    _run_pair(mine, theirs, params, ref, grads, 3)
    _assert_same_state(mine, theirs, params, ref)
    back = torch.optim.Adam(ref, lr=0.5, fused=fused)
    back.load_state_dict(copy.deepcopy(mine.state_dict()))
    _run_pair(mine, back, params, ref, grads, 2)
    _assert_same_state(mine, back, params, ref)


def test_load_copies_and_accepts_an_old_numeric_step():
    params, _ = _problem(4)
    mine = Adam(params, lr=1e-3)
    saved = {
        "state": {
            0: {"step": 5, "exp_avg": torch.ones(SHAPES[0]), "exp_avg_sq": torch.ones(SHAPES[0])}
        },
        "param_groups": [
            {"lr": 1e-3, "betas": (0.9, 0.999), "eps": 1e-8, "params": list(range(8))}
        ],
    }
    mine.load_state_dict(saved)
    state = mine.state[params[0]]
    assert state["step"].dtype == torch.float32 and float(state["step"]) == 5
    state["exp_avg"].add_(1)  # a copy: the checkpoint is untouched
    assert torch.equal(saved["state"][0]["exp_avg"], torch.ones(SHAPES[0]))
    assert len(mine.state_dict()["state"]) == 1


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s["param_groups"].append(dict(s["param_groups"][0])), "2 parameter groups"),
        (
            lambda s: s["param_groups"][0].update(params=[0, 1]),
            r"adam: param_groups\[0\].params: 2 parameters; allowed: 8",
        ),
        (
            lambda s: s["param_groups"][0].update(amsgrad=True),
            r"param_groups\[0\].amsgrad: True; allowed: False \(plain Adam only\)",
        ),
        (
            lambda s: s["param_groups"][0].update(weight_decay=0.01),
            r"param_groups\[0\].weight_decay: 0.01; allowed: 0.0",
        ),
        (
            lambda s: s["state"][1].update(exp_avg=torch.zeros(4)),
            r"state\[1\].exp_avg: shape \(4,\); allowed: \(33,\)",
        ),
        (lambda s: s["state"][1].pop("exp_avg_sq"), r"state\[1\]: keys \['exp_avg', 'step'\]"),
    ],
)
def test_load_refuses_a_state_it_cannot_continue(edit, message):
    params, grads = _problem(5)
    theirs = torch.optim.Adam(params, lr=1e-3)
    for p, x in zip(params, grads(), strict=True):
        p.grad = x
    theirs.step()
    saved = copy.deepcopy(theirs.state_dict())
    edit(saved)
    mine = Adam(params, lr=1e-3)
    with pytest.raises(ValueError, match=message):
        mine.load_state_dict(saved)
    assert len(mine.state) == 0  # nothing half-loaded


def test_zero_grad():
    params, grads = _problem(6)
    opt = Adam(params, lr=1e-3)
    for p, x in zip(params, grads(), strict=True):
        p.grad = x
    opt.zero_grad(set_to_none=False)
    assert all(p.grad is not None and not p.grad.any() for p in params)
    opt.zero_grad()
    assert all(p.grad is None for p in params)


def _with_torch_adams(agent):
    """The agent as it was before mddpg.agent.adam: torch.optim.Adam(fused=True) optimisers."""
    agent.actor_opt = torch.optim.Adam(agent.actor.parameters(), lr=agent.cfg.actor_lr, fused=True)
    agent.critic_opt = torch.optim.Adam(
        agent.critic.parameters(), lr=agent.cfg.critic_lr, fused=True
    )
    agent._adams = None
    return agent


def test_a_checkpoint_with_torch_optimisers_loads_and_continues_bit_identically():
    """Checkpoints written before hold torch.optim.Adam state dicts as actor_opt/critic_opt:
    they load, and the run continues as it would have with torch's optimisers."""
    cfg = DDPGConfig()
    batches = _batches(cfg, 7, 64)
    old = _with_torch_adams(DDPG(copy.deepcopy(cfg), seed=0))
    for bt in batches[:4]:
        old.update(bt)
    snap = old.state_dict()
    assert isinstance(old.actor_opt, torch.optim.Adam)
    new = DDPG(copy.deepcopy(cfg), seed=8)
    new.load_state_dict(snap)
    assert isinstance(new.actor_opt, Adam)
    for opt in ("actor_opt", "critic_opt"):
        assert new.state_dict()[opt]["param_groups"] == snap[opt]["param_groups"]
    for bt in batches[4:]:
        assert old.update(bt) == new.update(bt)
    ref, got = _tensors(old), _tensors(new)
    assert ref.keys() == got.keys()
    for key, value in ref.items():
        assert torch.equal(got[key], value), key
    # and back: a new checkpoint loads into an agent with torch's optimisers
    back = _with_torch_adams(DDPG(copy.deepcopy(cfg), seed=9))
    back.load_state_dict(new.state_dict())
    for key, value in _tensors(back).items():
        assert torch.equal(got[key], value), key


_NO_DYNAMO = textwrap.dedent(
    """
    import sys
    import numpy as np
    from mddpg.agent.ddpg import DDPG, DDPGConfig
    from mddpg.agent.replay import ReplayBuffer

    rng = np.random.default_rng(0)
    buf = ReplayBuffer(capacity=500)
    n = 200
    buf.add(rng.uniform(-1, 1, (n, 12)), rng.uniform(-0.2, 0.2, (n, 6)), rng.uniform(-1, 0, n),
            rng.uniform(-1, 1, (n, 12)), rng.random(n) < 0.1)
    agent = DDPG()
    for _ in range(3):
        agent.update(buf.sample(64, rng))
    agent.update_reference(buf.sample(64, rng))
    other = DDPG(DDPGConfig(manual_gradients=False), seed=1)
    other.load_state_dict(agent.state_dict())
    other.update(buf.sample(64, rng))
    agent.update(buf.sample(64, rng))
    print(agent.kernels.name, agent.n_updates, other.n_updates, "torch._dynamo" in sys.modules)
    """
)


@pytest.mark.parametrize("choice", ["internal", "public"])
def test_the_agent_never_imports_torch_dynamo(choice):
    """Catches a torch.optim optimiser (or anything else importing torch._dynamo, ~1.6 s) on
    the agent's paths: build, fast and reference updates, state_dict / load_state_dict."""
    env = {**os.environ, kernels.ENV_VAR: choice}
    out = subprocess.run(
        [sys.executable, "-c", _NO_DYNAMO], env=env, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [choice, "5", "5", "False"]


def test_public_kernels_step_adam_with_public_ops():
    agent = DDPG(kernels=kernels.PUBLIC)
    assert not agent.actor_opt.param_groups[0]["fused"]
    assert agent.critic_opt.param_groups[0]["fused"] is False
    assert DDPG(kernels=kernels.INTERNAL).actor_opt.param_groups[0]["fused"]
    agent.update(_batches(agent.cfg, 1, 64)[0])
    assert all(a.fast and a.flat and not a.fused for a in agent._adams)
    assert float(next(iter(agent.actor_opt.state.values()))["step"]) == 1
    assert np.isfinite(agent.act(np.zeros(12, np.float32))).all()


def test_public_adam_per_segment_equals_per_parameter_step():
    """The fallback's flat public-op steps (FusedAdam) == Adam.step() per parameter, bit for bit."""
    cfg = DDPGConfig()
    flat = DDPG(copy.deepcopy(cfg), seed=1, kernels=kernels.PUBLIC)
    stepped = DDPG(
        copy.deepcopy(cfg),
        seed=1,
        kernels=dataclasses.replace(kernels.PUBLIC, direct_adam=False),
    )
    for batch in _batches(cfg, 4, 64):
        assert flat.update(batch) == stepped.update(batch)
    assert flat._adams[0].fast and not stepped._adams[0].fast
    ref = _tensors(stepped)
    for key, value in _tensors(flat).items():
        assert torch.equal(value, ref[key]), key
