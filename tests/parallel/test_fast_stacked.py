"""FastStackedDDPG (``train.parallel_exact=false``): the single agent's update, rounded otherwise.

In float64 the rounding differences vanish below 1e-9, so there each seed's fast update must
equal the autograd reference (:meth:`DDPG.update_reference`) of its own agent on its own batch:
this pins the feature-major passes' math (Eqs. 4-5, batch norm with batch and running
statistics, the critic's action gradient, L2, Adam, soft update). In float32 the fast and the
exact stacked update agree to rounding after one update.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest
import torch

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.fast_stacked import FastStackedDDPG
from mddpg.agent.replay import Batch
from mddpg.agent.stacked import StackedBatch, StackedDDPG

from .test_stacked import CONFIGS, _flat, _max_difference


@pytest.fixture
def float64() -> Iterator[None]:
    before = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    try:
        yield
    finally:
        torch.set_default_dtype(before)


def _batches(cfg: DDPGConfig, s: int, rng: np.random.Generator, dtype=np.float64) -> list[Batch]:
    n, o, a = cfg.batch_size, cfg.net.obs_dim, cfg.net.act_dim
    b = cfg.net.action_bound
    return [
        Batch(
            rng.uniform(-1, 1, (n, o)).astype(dtype),
            rng.uniform(-b, b, (n, a)).astype(dtype),
            rng.uniform(-1, 0, n).astype(dtype),
            rng.uniform(-1, 1, (n, o)).astype(dtype),
            (rng.random(n) < 0.2).astype(dtype),
        )
        for _ in range(s)
    ]


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_fast_update_equals_autograd_reference_in_float64(name: str, float64: None) -> None:
    cfg = replace(CONFIGS[name], manual_gradients=False)  # float64 agents: autograd only
    torch.manual_seed(3)
    agents = [DDPG(cfg) for _ in range(3)]
    fast = FastStackedDDPG.from_agents(agents)
    refs = [copy.deepcopy(a) for a in agents]
    rng = np.random.default_rng(1)
    for _ in range(4):
        batches = _batches(cfg, 3, rng)
        out = fast.update(StackedBatch.from_batches(batches))
        for k, (ref, b) in enumerate(zip(refs, batches, strict=True)):
            info = ref.update_reference(b)
            want = [info["critic_loss"], info["actor_loss"], info["q_mean"]]
            np.testing.assert_allclose(out[k], want, rtol=1e-9, atol=1e-12)
    for k, st in enumerate(fast.state_dicts(agents)):
        _assert_close_states(st, refs[k].state_dict())


def _assert_close_states(a: dict, b: dict) -> None:
    """Every tensor within 1e-9, but a Linear bias followed by batch norm within 1e-7: its
    gradient is 0 in exact arithmetic (the normalisation removes it), so it is rounding noise
    that Adam scales up to steps of ~1e-9."""
    fa, fb = _flat(a), _flat(b)
    assert fa.keys() == fb.keys() and a["n_updates"] == b["n_updates"]
    for key in fa:
        prefix = key.removesuffix(".0.bias")
        tol = 1e-7 if prefix != key and f"{prefix}.1.weight" in fa else 1e-9
        assert (fa[key] - fb[key]).abs().max().item() < tol, key


def test_fast_and_exact_agree_to_float32_rounding_after_one_update() -> None:
    cfg = CONFIGS["default"]
    torch.manual_seed(0)
    agents = [DDPG(cfg) for _ in range(4)]
    exact, fast = StackedDDPG.from_agents(agents), FastStackedDDPG.from_agents(agents)
    batch = StackedBatch.from_batches(_batches(cfg, 4, np.random.default_rng(2), np.float32))
    a, b = exact.update(batch), fast.update(batch)
    # the critic loss and q_mean come before any step; the actor loss after the critic's
    np.testing.assert_allclose(a[:, [0, 2]], b[:, [0, 2]], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(a[:, 1], b[:, 1], rtol=1e-2)
    # the first Adam step moves every weight by about lr * sign(gradient); gradients that are
    # zero to rounding may take either sign, so compare the targets (tau = 1e-3 of that step)
    assert (exact.target - fast.target).abs().max().item() < 1e-4


def test_a_batch_of_one_gives_nan_running_variances_as_the_exact_update() -> None:
    cfg = replace(CONFIGS["default"], batch_size=1)
    torch.manual_seed(1)
    agents = [DDPG(cfg) for _ in range(2)]
    exact, fast = StackedDDPG.from_agents(agents), FastStackedDDPG.from_agents(agents)
    batch = StackedBatch.from_batches(_batches(cfg, 2, np.random.default_rng(3), np.float32))
    exact.update(batch)
    fast.update(batch)  # no ZeroDivisionError from the unbiased variance's n / (n - 1)
    assert torch.equal(exact.stats_online.isnan(), fast.stats_online.isnan())


def test_fast_inactive_seeds_are_left_exactly_alone(float64: None) -> None:
    cfg = replace(CONFIGS["default"], manual_gradients=False)
    torch.manual_seed(5)
    agents = [DDPG(cfg) for _ in range(3)]
    fast = FastStackedDDPG.from_agents(agents)
    rng = np.random.default_rng(0)
    fast.update(StackedBatch.from_batches(_batches(cfg, 3, rng)))
    before = fast.state_dicts(agents)
    out = fast.update(
        StackedBatch.from_batches(_batches(cfg, 3, rng)), active=np.array([True, False, True])
    )
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()
    after = fast.state_dicts(agents)
    assert _max_difference(before[1], after[1]) == 0.0
    assert after[0]["n_updates"] == 2 and after[1]["n_updates"] == 1
    assert not torch.equal(after[0]["actor"]["out.weight"], before[0]["actor"]["out.weight"])


def test_fast_seed_does_not_depend_on_the_other_seeds_batches(float64: None) -> None:
    cfg = replace(CONFIGS["deep_narrow"], manual_gradients=False)
    torch.manual_seed(7)
    agents = [DDPG(cfg) for _ in range(2)]
    one, two = FastStackedDDPG.from_agents(agents), FastStackedDDPG.from_agents(agents)
    rng = np.random.default_rng(4)
    b0, b1, b1_other = _batches(cfg, 3, rng)
    one.update(StackedBatch.from_batches([b0, b1]))
    two.update(StackedBatch.from_batches([b0, b1_other]))
    s1, s2 = one.state_dicts(agents), two.state_dicts(agents)
    assert _max_difference(s1[0], s2[0]) < 1e-12
    assert _max_difference(s1[1], s2[1]) > 1e-6
