import ast
import copy
import pathlib

import numpy as np
import pytest
import torch

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.networks import NetworkConfig
from mddpg.agent.replay import Batch, ReplayBuffer


def _buffer(n=500, seed=0):
    rng = np.random.default_rng(seed)
    buf = ReplayBuffer(capacity=1000)
    buf.add(
        rng.uniform(-1, 1, (n, 12)),
        rng.uniform(-0.2, 0.2, (n, 6)),
        rng.uniform(-1, 0, n),
        rng.uniform(-1, 1, (n, 12)),
        rng.random(n) < 0.1,
    )
    return buf


def _batch(rewards, terminated, n_obs=12, n_act=6):
    n = len(rewards)
    rng = np.random.default_rng(1)
    f = np.float32
    return Batch(
        obs=rng.uniform(-1, 1, (n, n_obs)).astype(f),
        action=rng.uniform(-0.2, 0.2, (n, n_act)).astype(f),
        reward=np.asarray(rewards, f),
        next_obs=rng.uniform(-1, 1, (n, n_obs)).astype(f),
        terminated=np.asarray(terminated, f),
    )


def test_defaults_are_table_one():
    cfg = DDPGConfig()
    assert (cfg.batch_size, cfg.actor_lr, cfg.critic_lr) == (64, 1e-3, 1e-2)
    assert (cfg.tau, cfg.buffer_size, cfg.gamma, cfg.critic_l2) == (1e-3, 10_000, 0.95, 0.0)


def test_terminated_does_not_bootstrap_truncated_does():
    agent = DDPG()
    with torch.no_grad():  # make Q'(s', .) == 2 for every input
        agent.critic_target.out.weight.zero_()
        agent.critic_target.out.bias.fill_(2.0)
        agent.critic.out.weight.zero_()  # and Q(s, a) == 1 before the step
        agent.critic.out.bias.fill_(1.0)
    # row 0: ordinary, row 1: terminal (success), row 2: truncated by the step limit (stored as 0)
    batch = _batch(rewards=[0.5, -1.0, 0.25], terminated=[0, 1, 0])
    y = agent.td_target(
        torch.from_numpy(batch.reward),
        torch.from_numpy(batch.next_obs),
        torch.from_numpy(batch.terminated),
    )
    torch.testing.assert_close(y, torch.tensor([0.5 + 0.95 * 2, -1.0, 0.25 + 0.95 * 2]))
    losses = agent.update(batch)
    # mean((1 - 2.4)^2, (1 + 1)^2, (1 - 2.15)^2) = (1.96 + 4 + 1.3225) / 3
    assert losses["critic_loss"] == pytest.approx(7.2825 / 3, rel=1e-6)
    assert losses["q_mean"] == pytest.approx(1.0)


def test_soft_update_arithmetic():
    agent = DDPG()
    with torch.no_grad():
        for p in [*agent.actor.parameters(), *agent.critic.parameters()]:
            p.fill_(4.0)
        for p in [*agent.actor_target.parameters(), *agent.critic_target.parameters()]:
            p.fill_(2.0)
    agent.soft_update_targets(0.25)
    for p in [*agent.actor_target.parameters(), *agent.critic_target.parameters()]:
        assert torch.all(p == 2.5)  # 2 + 0.25 * (4 - 2)
    for p in agent.actor.parameters():
        assert torch.all(p == 4.0)


def test_target_batch_norm_statistics_follow_online():
    agent = DDPG()
    buf, rng = _buffer(), np.random.default_rng(0)
    bn_t = agent.critic_target.state_branch[1]
    assert torch.all(bn_t.running_mean == 0)
    for _ in range(3):
        agent.update(buf.sample(64, rng))
    for online, target in [(agent.actor, agent.actor_target), (agent.critic, agent.critic_target)]:
        on = {k: v for k, v in online.state_dict().items() if "running" in k or "batches" in k}
        tg = target.state_dict()
        assert len(on) > 0
        for k, v in on.items():
            assert torch.equal(v, tg[k]), k
    assert bn_t.running_mean.abs().sum() > 0
    assert int(bn_t.num_batches_tracked) == 3  # the critic pass only (actor loss: eval mode)
    # weights move only by tau, unlike the copied statistics
    w, w_t = agent.actor.out.weight, agent.actor_target.out.weight
    assert not torch.equal(w, w_t)


def test_modes_after_update_and_act_shapes():
    agent = DDPG()
    agent.update(_buffer().sample(64, np.random.default_rng(0)))
    assert not agent.actor.training and not agent.critic.training
    assert not agent.actor_target.training and not agent.critic_target.training
    obs = np.random.default_rng(2).uniform(-1, 1, (4, 12)).astype(np.float32)
    batch_act = agent.act(obs)
    assert batch_act.shape == (4, 6) and np.abs(batch_act).max() <= 0.2
    # eval mode: each row is independent of the others in the batch
    np.testing.assert_allclose(agent.act(obs[1]), batch_act[1], rtol=1e-6, atol=1e-7)


def test_actor_loss_leaves_critic_gradients_alone():
    agent = DDPG()
    batch = _buffer().sample(64, np.random.default_rng(0))
    ref = copy.deepcopy(agent)
    y = ref.td_target(
        *(torch.from_numpy(x) for x in (batch.reward, batch.next_obs, batch.terminated))
    )
    ref.critic.train()
    q = ref.critic(torch.from_numpy(batch.obs), torch.from_numpy(batch.action)).squeeze(-1)
    torch.nn.functional.mse_loss(q, y).backward()
    agent.update(batch)
    # the critic's grads are exactly those of its own loss (nothing added by the actor loss)
    for p, p_ref in zip(agent.critic.parameters(), ref.critic.parameters(), strict=True):
        torch.testing.assert_close(p.grad, p_ref.grad, rtol=0, atol=0)


@pytest.mark.parametrize("manual", [True, False], ids=["manual", "autograd"])
def test_critic_l2_adds_c_times_the_weights_to_their_gradients(manual):
    """Catches: the L2 term ignored, scaled wrongly (0.5 c W), applied to biases or batch-norm
    parameters, or added to the reported loss. d(0.5 c sum W^2)/dW = c W on Linear weights."""
    c = 1e-2
    batch = _buffer().sample(64, np.random.default_rng(0))
    a = DDPG(DDPGConfig(manual_gradients=manual))
    b = DDPG(DDPGConfig(critic_l2=c, manual_gradients=manual))
    weights = {id(m.weight) for m in b.critic.modules() if isinstance(m, torch.nn.Linear)}
    before = [p.detach().clone() for p in b.critic.parameters()]
    la, lb = a.update(batch), b.update(batch)
    assert la["critic_loss"] == lb["critic_loss"]  # reported loss excludes L2
    assert len(weights) == 4  # state and action branches, the hidden layer, the output
    for pa, pb, w in zip(a.critic.parameters(), b.critic.parameters(), before, strict=True):
        expected = c * w if id(pb) in weights else torch.zeros_like(w)
        torch.testing.assert_close(pb.grad - pa.grad, expected, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("manual", [True, False], ids=["manual", "autograd"])
def test_update_soft_updates_the_targets_at_cfg_tau(manual):
    """Catches: update() soft-updating at another rate than cfg.tau (a constant, 1 - tau), the
    soft update before the optimiser steps (targets following the old weights), or none. After
    one update every target parameter is exactly lerp(old target, new online, tau) and, in
    exact arithmetic, old + tau (new - old)."""
    tau = 0.3
    agent = DDPG(DDPGConfig(tau=tau, manual_gradients=manual), seed=5)
    targets = [*agent.actor_target.parameters(), *agent.critic_target.parameters()]
    onlines = [*agent.actor.parameters(), *agent.critic.parameters()]
    buf = _buffer()
    agent.update(buf.sample(64, np.random.default_rng(0)))  # targets start equal to the online
    old = [t.detach().clone() for t in targets]
    agent.update(buf.sample(64, np.random.default_rng(1)))
    moved = 0
    for t, o, t0 in zip(targets, onlines, old, strict=True):
        assert torch.equal(t, torch.lerp(t0, o.detach(), tau))
        exact = t0.double() + tau * (o.detach().double() - t0.double())
        torch.testing.assert_close(t.double(), exact, rtol=0, atol=1e-7)
        moved += int(not torch.equal(t, t0))
    assert moved == len(targets)  # every tensor moved (the online weights all changed)


@pytest.mark.parametrize("manual", [True, False], ids=["manual", "autograd"])
def test_update_discounts_with_cfg_gamma(manual):
    """Catches: the TD target inside update() using a constant discount (0.95, the default)
    instead of cfg.gamma. Q' = 2 and Q = 1 everywhere, gamma = 0.5: y = r + 0.5 * 2 (1 - done);
    rows (0.5, live), (-1, terminal), (0.25, truncated): y = 1.5, -1, 1.25."""
    agent = DDPG(DDPGConfig(gamma=0.5, manual_gradients=manual))
    with torch.no_grad():
        agent.critic_target.out.weight.zero_()
        agent.critic_target.out.bias.fill_(2.0)
        agent.critic.out.weight.zero_()
        agent.critic.out.bias.fill_(1.0)
    losses = agent.update(_batch(rewards=[0.5, -1.0, 0.25], terminated=[0, 1, 0]))
    # mean((1 - 1.5)^2, (1 + 1)^2, (1 - 1.25)^2) = (0.25 + 4 + 0.0625) / 3
    assert losses["critic_loss"] == pytest.approx(4.3125 / 3, rel=1e-6)


@pytest.mark.parametrize("manual", [True, False], ids=["manual", "autograd"])
def test_each_network_steps_at_its_own_learning_rate(manual):
    """Catches: the learning rates swapped or fixed. Adam's first step moves every parameter by
    lr |g| / (|g| + eps), eps = 1e-8 (m and v are g and g^2 after bias correction)."""
    cfg = DDPGConfig(actor_lr=2e-4, critic_lr=3e-3, manual_gradients=manual)
    agent = DDPG(cfg, seed=2)
    nets = {"actor": (agent.actor, 2e-4), "critic": (agent.critic, 3e-3)}
    before = {k: [p.detach().clone() for p in net.parameters()] for k, (net, _) in nets.items()}
    agent.update(_buffer().sample(64, np.random.default_rng(3)))
    for key, (net, lr) in nets.items():
        checked = 0
        for p, p0 in zip(net.parameters(), before[key], strict=True):
            g = p.grad.double().abs()
            big = g > 1e-7
            step = (p.detach() - p0)[big].abs().double()
            expected = lr * g[big] / (g[big] + 1e-8)
            torch.testing.assert_close(step, expected, rtol=2e-3, atol=0)
            checked += int(big.sum())
        assert checked > 2000, key


def test_state_dict_round_trip_is_bit_identical():
    buf = _buffer()
    batches = [buf.sample(64, np.random.default_rng(i)) for i in range(8)]
    a = DDPG(seed=0)
    for bt in batches[:4]:
        a.update(bt)
    snap = a.state_dict()
    losses_a = [a.update(bt) for bt in batches[4:]]
    b = DDPG(seed=123)  # different initial weights, overwritten by the snapshot
    b.load_state_dict(snap)
    assert b.n_updates == 4
    losses_b = [b.update(bt) for bt in batches[4:]]
    assert losses_a == losses_b
    for x, y in zip(
        a.state_dict()["critic_target"].values(),
        b.state_dict()["critic_target"].values(),
        strict=True,
    ):
        assert torch.equal(x, y)
    assert torch.equal(a.actor.out.weight, b.actor.out.weight)


def test_seed_controls_init_and_leaves_global_rng():
    torch.manual_seed(5)
    before = torch.rand(1)
    torch.manual_seed(5)
    a, b, c = DDPG(seed=1), DDPG(seed=1), DDPG(seed=2)
    assert torch.equal(torch.rand(1), before)
    assert torch.equal(a.actor.body[0][0].weight, b.actor.body[0][0].weight)
    assert not torch.equal(a.actor.body[0][0].weight, c.actor.body[0][0].weight)


def test_small_config_works():
    cfg = DDPGConfig(net=NetworkConfig(obs_dim=3, act_dim=2, actor_hidden=(8,), critic_hidden=(4,)))
    agent = DDPG(cfg)
    assert agent.act(np.zeros(3, np.float32)).shape == (2,)
    agent.update(_batch([0.0, 1.0], [0, 0], n_obs=3, n_act=2))


def test_agent_imports_no_env_code():
    root = pathlib.Path(__file__).parents[2] / "mddpg" / "agent"
    for path in root.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom | ast.Import):
                names = (
                    [node.module or ""]
                    if isinstance(node, ast.ImportFrom)
                    else [a.name for a in node.names]
                )
                for name in names:
                    assert not name.startswith(("mddpg.envs", "mddpg.control", "mddpg.rewards")), (
                        path,
                        name,
                    )


def test_config_works_as_omegaconf_structured_config():
    from omegaconf import OmegaConf

    cfg = OmegaConf.structured(DDPGConfig)
    cfg.merge_with_dotlist(["net.actor_hidden=[16,8]", "critic_lr=0.005"])
    agent = DDPG(OmegaConf.to_object(cfg))
    assert [m[0].out_features for m in agent.actor.body] == [16, 8]
    assert agent.critic_opt.param_groups[0]["lr"] == 0.005


def test_actor_learns_a_common_shift():
    """Every state rewards a larger a_z equally (r = a_z, terminal): the actor must move its
    mean a_z up. With the critic's batch statistics in the actor loss this gradient is removed by
    batch norm, and the mean does not move."""
    torch.manual_seed(0)
    agent = DDPG(DDPGConfig(actor_lr=1e-3, critic_lr=1e-2, tau=1e-2), seed=0)
    rng = np.random.default_rng(0)
    n = 64
    obs_pool = rng.uniform(-1, 1, (512, 12)).astype(np.float32)
    before = agent.act(obs_pool)[:, 2].mean()
    for _ in range(300):
        idx = rng.integers(0, 512, n)
        action = rng.uniform(-0.2, 0.2, (n, 6)).astype(np.float32)
        batch = Batch(
            obs=obs_pool[idx],
            action=action,
            reward=action[:, 2].copy(),
            next_obs=obs_pool[idx],
            terminated=np.ones(n, np.float32),
        )
        agent.update(batch)
    after = agent.act(obs_pool)[:, 2].mean()
    assert after > before + 0.1  # b = 0.2: most of the way to the bound


def test_fast_act_follows_updates_and_loads():
    agent = DDPG(seed=4)
    obs = np.random.default_rng(3).uniform(-1, 1, (20, 12)).astype(np.float32)
    np.testing.assert_allclose(agent.act(obs), agent.act_reference(obs), rtol=0, atol=1e-6)
    buf = _buffer()
    for i in range(3):
        agent.update(buf.sample(64, np.random.default_rng(i)))
        np.testing.assert_allclose(agent.act(obs), agent.act_reference(obs), rtol=0, atol=1e-6)
    other = DDPG(seed=5)
    other.load_state_dict(agent.state_dict())
    np.testing.assert_allclose(other.act(obs), agent.act(obs), rtol=0, atol=0)
    np.testing.assert_allclose(other.act(obs[0]), other.act_reference(obs[0]), atol=1e-6)


@pytest.mark.parametrize("manual", [True, False], ids=["manual", "autograd"])
def test_a_deep_copy_trains_like_the_original(manual):
    """Catches: copy.deepcopy giving the networks parameters of their own, apart from the flat
    buffers the soft update writes (the copy's targets then never moved)."""
    agent = DDPG(DDPGConfig(manual_gradients=manual), seed=4)
    agent.update(_buffer().sample(64, np.random.default_rng(0)))
    twin = copy.deepcopy(agent)
    target_before = twin.actor_target.state_dict()["body.0.0.weight"].clone()
    batch = _buffer().sample(64, np.random.default_rng(1))
    assert agent.update(batch) == twin.update(batch)
    for net in ("actor", "critic", "actor_target", "critic_target"):
        for k, v in getattr(agent, net).state_dict().items():
            torch.testing.assert_close(getattr(twin, net).state_dict()[k], v, rtol=0, atol=0)
    assert not torch.equal(twin.actor_target.state_dict()["body.0.0.weight"], target_before)


def test_a_deep_copy_of_the_parts_keeps_the_explorer_on_the_copied_actor():
    """What holds the agent's networks and is copied with it (the explorer's actor) holds the
    copy's networks, not a third copy that no update reaches."""
    from mddpg.config import compose_plain
    from mddpg.runs.compose import build

    parts = build(compose_plain("train", ["exploration=param"]))
    twin = copy.deepcopy(parts)
    assert twin.agent is not parts.agent
    assert twin.explorer.actor is twin.agent.actor
    assert next(twin.explorer.actor.parameters()) is next(twin.agent.actor.parameters())
