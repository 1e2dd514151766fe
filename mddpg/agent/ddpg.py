"""The MDDPG update (Section II-B/C, Eqs. 4-5), readable top to bottom.

One call of :meth:`DDPG.update` on a replay mini-batch does, in this order:

1. critic target (Eq. 4):  y = r + gamma * (1 - terminated) * Q'(s', pi'(s'))
   A *terminated* transition (success or safety stop) has no future value; a *truncated* one
   (step limit reached) still bootstraps from s', so the replay stores ``terminated`` only.
2. critic step: minimise mean (Q(s, a) - y)^2  (+ optional L2 on the critic's weights, as in the
   authors' code; off by default, the paper does not mention it).
3. actor step (Eq. 5): minimise -mean Q(s, pi(s)), gradients reaching the actor only.
4. soft target update: theta' <- theta' + tau (theta - theta'), and the batch-norm running
   statistics copied from the online into the target networks (as Stable-Baselines3 does), so the
   targets normalise with statistics that match their weights.

Modes: the online critic is in train mode (batch statistics) for its own step 2 only, the online
actor for step 3; acting, the target networks and the critic inside the actor loss use eval mode
(running statistics). With batch statistics in the actor loss, the critic's batch norm would remove
the batch mean of pi(s), and with it the gradient of any change common to all actions (see
``tests/agent/test_ddpg.py::test_actor_learns_a_common_shift``). Single-state acting is valid in
eval mode.

Storage: the networks' parameters and normalisation statistics are views of a few flat buffers
(:mod:`mddpg.agent.flat`; online actor+critic, targets, gradients, Adam moments), so the soft
update, the statistics copy and each Adam step are one op (per layout segment) with the same
numbers as per-tensor ops. ``load_state_dict`` copies into these views in place; do not replace
the modules' parameters (e.g. ``load_state_dict(assign=True)``, ``.to()``) on a live agent.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from mddpg.agent.adam import Adam, has_fused_adam
from mddpg.agent.backprop import ActorPass, CriticPass, FusedAdam
from mddpg.agent.flat import (
    FlatLayout,
    buffer_sizes,
    flatten_buffers_,
    flatten_parameters_,
    norm_buffer_slots,
)
from mddpg.agent.kernels import Kernels, default_kernels
from mddpg.agent.networks import Actor, Critic, FoldedPolicy, NetworkConfig, folded_policy
from mddpg.agent.replay import Batch


@dataclass
class DDPGConfig:
    """Hyper-parameters; defaults from Table I unless marked.

    Attributes:
        net: network sizes (:class:`NetworkConfig`).
        batch_size: mini-batch size (Table I: 64). Used by the caller when sampling.
        actor_lr, critic_lr: Adam learning rates (Table I: 1e-3, 1e-2).
        tau: soft target update rate (Table I: 1e-3).
        gamma: discount (Table I: 0.95).
        buffer_size: replay capacity (Table I: 1e4). Used by the caller to build the buffer.
        critic_l2: L2 coefficient c, adds 0.5 * c * sum(W^2) over the critic's Linear weights
            (not biases, not normalisation layers); authors' code 1e-2; default 0 (paper silent).
        num_threads: passed to ``torch.set_num_threads`` at construction (1 is fastest for these
            small networks); ``None`` leaves torch's setting alone.
        manual_gradients: compute the update with the hand-written passes of
            :mod:`mddpg.agent.backprop` (same losses and gradients, ~4x faster); ``False`` uses
            autograd (:meth:`DDPG.update_reference`).
    """

    net: NetworkConfig = field(default_factory=NetworkConfig)
    batch_size: int = 64
    actor_lr: float = 1e-3
    critic_lr: float = 1e-2
    tau: float = 1e-3
    gamma: float = 0.95
    buffer_size: int = 10_000
    critic_l2: float = 0.0
    num_threads: int | None = 1
    manual_gradients: bool = True


def _adam(module: nn.Module, lr: float, fused: bool, name: str) -> Adam:
    """Adam over ``module``'s parameters (:mod:`mddpg.agent.adam`, not ``torch.optim``), with
    the fused kernel where asked for and this torch has it (~20 % faster updates here)."""
    return Adam(module.parameters(), lr=lr, fused=fused and has_fused_adam(), name=name)


class DDPG:
    """Actor, critic, their targets and optimisers (:class:`mddpg.agent.adam.Adam`, not
    ``torch.optim``, whose first use costs ~1.6 s; same numbers, same state-dict format).

    Args:
        cfg: hyper-parameters.
        seed: seeds the network initialisation (torch's global RNG is left untouched).
        kernels: the kernels of the hand-written update (:mod:`mddpg.agent.kernels`: torch's
            internal ones or public stand-ins); default :func:`~mddpg.agent.kernels.
            default_kernels`. Does not change the checkpoint format.
    """

    def __init__(
        self, cfg: DDPGConfig | None = None, seed: int = 0, kernels: Kernels | None = None
    ) -> None:
        self.cfg = cfg = cfg or DDPGConfig()
        self.kernels = kernels = kernels or default_kernels()
        if cfg.num_threads is not None:
            torch.set_num_threads(cfg.num_threads)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self.actor = Actor(cfg.net)
            self.critic = Critic(cfg.net)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        for net in (self.actor, self.critic, self.actor_target, self.critic_target):
            net.eval()
        self._flatten()
        self.actor_opt = _adam(self.actor, cfg.actor_lr, kernels.fused_adam, "actor_opt")
        self.critic_opt = _adam(self.critic, cfg.critic_lr, kernels.fused_adam, "critic_opt")
        # For the autograd reference (update_reference).
        self._actor_params = list(self.actor.parameters())
        self._critic_weights = [m.weight for m in self.critic.modules() if isinstance(m, nn.Linear)]
        # Hand-written passes (views of the modules' tensors, gradients written into views of
        # one flat buffer per network) and the direct Adam steps, the latter bound lazily (they
        # create the optimiser state) and again after a load.
        actor_grads = self._actor_layout.views(self._actor_grad)
        self._actor_pass = ActorPass(self.actor, actor_grads, kernels)
        critic_grads = self._critic_layout.views(self._critic_grad)
        self._critic_pass = CriticPass(self.critic, critic_grads, kernels)
        self._actor_target_pass = ActorPass(self.actor_target, kernels=kernels)
        self._critic_target_pass = CriticPass(self.critic_target, kernels=kernels)
        # The batch counts of every batch norm are the online int64 buffer (batch norm is the
        # only normalisation with buffers here), so one add_ counts a batch everywhere.
        counts = [*self._actor_pass.counts, *self._critic_pass.counts]
        self._count_buf = self._online_buf.get(torch.int64)
        whole = [] if self._count_buf is None else [c.data_ptr() for c in self._count_buf]
        if sorted(c.data_ptr() for c in counts) != whole:
            raise RuntimeError("batch counts are not views of the flat int64 buffer")
        self._adams: tuple[FusedAdam, FusedAdam] | None = None
        self._policy = folded_policy(self.actor)
        self.n_updates = 0

    def _flatten(self) -> None:
        """Parameters and normalisation statistics as views of flat buffers (one op per update).

        ``_online``: actor then critic parameters, each network padded to a layout of its own
        (:class:`mddpg.agent.flat.FlatLayout`) so Adam runs on the actor's and the critic's part
        separately; ``_target``: the targets, same layout, so the soft update is one op per
        segment. The running statistics (float) and batch counts (int64) of the online and the
        target networks get one buffer per dtype each, so their copy is one op per dtype.
        """
        self._actor_layout = FlatLayout([p.shape for p in self.actor.parameters()])
        self._critic_layout = FlatLayout([p.shape for p in self.critic.parameters()])
        n_actor = self._actor_layout.numel
        n = n_actor + self._critic_layout.numel
        self._online, self._target = torch.zeros(n), torch.zeros(n)
        self._flat_actor, self._flat_critic = self._online[:n_actor], self._online[n_actor:]
        for nets, flat in [
            ((self.actor, self.critic), self._online),
            ((self.actor_target, self.critic_target), self._target),
        ]:
            for net, layout, part in zip(
                nets,
                (self._actor_layout, self._critic_layout),
                (flat[:n_actor], flat[n_actor:]),
                strict=True,
            ):
                flatten_parameters_(net, part, layout)
        self._soft_online = self._actor_layout.segment_views(self._flat_actor)
        self._soft_online += self._critic_layout.segment_views(self._flat_critic)
        self._soft_target = self._actor_layout.segment_views(self._target[:n_actor])
        self._soft_target += self._critic_layout.segment_views(self._target[n_actor:])
        self._actor_grad, self._critic_grad = (
            self._actor_layout.zeros(),
            self._critic_layout.zeros(),
        )
        online = norm_buffer_slots(self.actor) + norm_buffer_slots(self.critic)
        target = norm_buffer_slots(self.actor_target)
        target += norm_buffer_slots(self.critic_target)
        sizes = buffer_sizes(online)
        self._online_buf = {d: torch.zeros(k, dtype=d) for d, k in sizes.items()}
        self._target_buf = {d: torch.zeros(k, dtype=d) for d, k in sizes.items()}
        flatten_buffers_(online, self._online_buf)
        flatten_buffers_(target, self._target_buf)
        self._stat_pairs = [(self._target_buf[d], self._online_buf[d]) for d in sizes]
        self._versioned = [
            self._online,
            self._target,
            *self._online_buf.values(),
            *self._target_buf.values(),
        ]

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic action pi(s) in [-b, b], float32.

        Shapes: (n, obs_dim) -> (n, act_dim), or (obs_dim,) -> (act_dim,).

        ``obs`` are normalised states. Uses running batch-norm statistics (eval mode), through a
        numpy snapshot of the actor with batch norm folded into its Linears
        (:class:`mddpg.agent.networks.FoldedPolicy`, refreshed when the actor changes); equal
        to :meth:`act_reference` to ~1e-7.
        """
        return self._policy(obs)

    @property
    def policy(self) -> FoldedPolicy:
        """The numpy snapshot :meth:`act` evaluates (refreshed when the actor changes)."""
        return self._policy

    @torch.inference_mode()
    def act_reference(self, obs: np.ndarray) -> np.ndarray:
        """:meth:`act` through the torch module (eval mode)."""
        x = torch.as_tensor(obs, dtype=torch.float32)
        if x.ndim == 1:
            return self.actor(x[None])[0].numpy()
        return self.actor(x).numpy()

    @torch.no_grad()
    def td_target(
        self, reward: torch.Tensor, next_obs: torch.Tensor, terminated: torch.Tensor
    ) -> torch.Tensor:
        """Eq. 4: ``y = r + gamma (1 - terminated) Q'(s', pi'(s'))``; (n,), (n, obs_dim), (n,).

        Target networks in eval mode (running statistics). Truncated transitions carry
        ``terminated = 0`` and so bootstrap.
        """
        return self._td_target(reward, next_obs, terminated)

    def _td_target(
        self, reward: torch.Tensor, next_obs: torch.Tensor, terminated: torch.Tensor
    ) -> torch.Tensor:
        if self.cfg.manual_gradients:
            a_next = self._actor_target_pass.forward(next_obs, train=False)[0]
            q_next = self._critic_target_pass.forward(next_obs, a_next, train=False)[0]
            q_next = q_next.squeeze(-1)
        else:
            q_next = self.critic_target(next_obs, self.actor_target(next_obs)).squeeze(-1)
        return reward + self.cfg.gamma * (1.0 - terminated) * q_next

    @torch.no_grad()
    def soft_update_targets(self, tau: float) -> None:
        """theta' <- theta' + tau (theta - theta') (fused), then copy the batch-norm statistics."""
        self._soft_update(tau)

    def _soft_update(self, tau: float) -> None:
        for target, online in zip(self._soft_target, self._soft_online, strict=True):
            target.lerp_(online, tau)  # one op per layout segment (one per network by default)
        for target, online in self._stat_pairs:  # none without batch norm
            target.copy_(online)

    def update(self, batch: Batch) -> dict[str, float]:
        """One gradient step of critic and actor plus the soft target update.

        Returns ``critic_loss`` (MSE, without L2), ``actor_loss`` (-mean Q(s, pi(s))) and
        ``q_mean`` (mean Q(s, a) of the batch before the step).

        The same maths as :meth:`update_reference`, with the gradients computed by the
        hand-written passes of :mod:`mddpg.agent.backprop` (no autograd) and written into each
        parameter's ``.grad`` before the Adam steps. Modules stay in eval mode throughout; the
        passes choose batch or running statistics themselves (see the module docstring).
        """
        if not self.cfg.manual_gradients:
            return self.update_reference(batch)
        if self._adams is None:  # outside inference mode: the state it creates outlives it
            self._bind_adams()
        # Inference mode skips autograd's per-op bookkeeping (~10 % of the update); every tensor
        # that outlives the update existed before, and only in-place ops touch those.
        with torch.inference_mode():
            out = self._update_manual(batch)
        # Some in-place kernels (the fused Adam, batch norm's running statistics) do not bump
        # version counters in inference mode; bump them here, for version trackers such as
        # FoldedPolicy (views share their buffer's counter).
        for t in self._versioned:
            torch.autograd.graph.increment_version(t)
        return out

    def _bind_adams(self) -> None:
        self._adams = (
            FusedAdam(
                self.actor_opt,
                self._actor_pass.grads,
                self._actor_layout,
                self._flat_actor,
                self._actor_grad,
                direct=self.kernels.direct_adam,
            ),
            FusedAdam(
                self.critic_opt,
                self._critic_pass.grads,
                self._critic_layout,
                self._flat_critic,
                self._critic_grad,
                direct=self.kernels.direct_adam,
            ),
        )

    def _update_manual(self, batch: Batch) -> dict[str, float]:
        cfg = self.cfg
        actor_adam, critic_adam = self._adams  # type: ignore[misc]  # bound by update()
        actor, critic = self._actor_pass, self._critic_pass
        obs = torch.from_numpy(batch.obs)
        action = torch.from_numpy(batch.action)
        reward = torch.from_numpy(batch.reward)
        next_obs = torch.from_numpy(batch.next_obs)
        terminated = torch.from_numpy(batch.terminated)
        n = len(obs)

        y = self._td_target(reward, next_obs, terminated)  # Eq. 4

        # Eq. 4: critic regression onto y, batch statistics.
        q, cache = critic.forward(obs, action, train=True)
        q = q.squeeze(-1)
        td_error = q - y
        critic_loss = torch.dot(td_error, td_error) / n  # MSE (F.mse_loss costs ~4x more here)
        critic.backward((td_error * (2.0 / n))[:, None], cache)  # d mean((q - y)^2) / dq
        if cfg.critic_l2 > 0.0:  # d (0.5 c sum W^2) / dW = c W
            for g, w in zip(critic.weight_grads, critic.weights, strict=True):
                g.add_(w * cfg.critic_l2)
        critic_adam.step()

        # Eq. 5: actor in train mode, the (updated) critic with its running statistics; see
        # update_reference for why. d(-mean Q)/dQ = -1/n in every row.
        pi, actor_cache = actor.forward(obs, train=True)
        q_pi, cache = critic.forward(obs, pi, train=False)
        actor_loss = -q_pi.mean()
        actor.backward(critic.action_grad(-1.0 / n, cache), actor_cache)
        actor_adam.step()
        if self._count_buf is not None:  # num_batches_tracked, as BatchNorm1d does
            self._count_buf.add_(1)

        self._soft_update(cfg.tau)
        self.n_updates += 1
        return {
            "critic_loss": critic_loss.item(),
            "actor_loss": actor_loss.item(),
            "q_mean": q.mean().item(),
        }

    def update_reference(self, batch: Batch) -> dict[str, float]:
        """:meth:`update` with autograd and the optimisers' ``step`` (the reference
        implementation; :class:`mddpg.agent.adam.Adam`, per parameter)."""
        cfg = self.cfg
        self._adams = None  # zero_grad below drops the .grad buffers the fast path bound
        obs = torch.from_numpy(batch.obs)
        action = torch.from_numpy(batch.action)
        reward = torch.from_numpy(batch.reward)
        next_obs = torch.from_numpy(batch.next_obs)
        terminated = torch.from_numpy(batch.terminated)

        y = self.td_target(reward, next_obs, terminated)  # Eq. 4

        self.actor.train()
        self.critic.train()

        # Eq. 4: critic regression onto y.
        q = self.critic(obs, action).squeeze(-1)
        critic_loss = F.mse_loss(q, y)
        loss = critic_loss
        if cfg.critic_l2 > 0.0:
            loss = loss + 0.5 * cfg.critic_l2 * sum(w.square().sum() for w in self._critic_weights)
        self.critic_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.critic_opt.step()

        # Eq. 5: deterministic policy gradient, ascend Q(s, pi(s)); only the actor gets gradients.
        # The critic is evaluated with its running statistics here: in train mode its batch norm
        # would subtract the batch mean of pi(s) (through the action branch and the layers after
        # the concatenation), so the gradient of mean Q with respect to a shift common to all
        # actions would vanish and the actor could not learn, e.g., "descend faster everywhere".
        self.critic.eval()
        actor_loss = -self.critic(obs, self.actor(obs)).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward(inputs=self._actor_params)
        self.actor_opt.step()

        self.actor.eval()

        self.soft_update_targets(cfg.tau)
        self.n_updates += 1
        return {
            "critic_loss": critic_loss.item(),
            "actor_loss": actor_loss.item(),
            "q_mean": q.detach().mean().item(),
        }

    def __deepcopy__(self, memo: dict[int, Any]) -> DDPG:
        """A new agent (same class, config, kernels and dtype) loaded with this one's state.
        Copying the attributes would give the networks parameters of their own, no longer views
        of the flat buffers that Adam and the soft update write (the copy's targets would never
        move). The networks, their parameters and buffers are entered in ``memo``, so that what
        is copied after the agent in the same deep copy (an explorer holding ``agent.actor``)
        holds the copy's."""
        before = torch.get_default_dtype()
        torch.set_default_dtype(self._online.dtype)
        try:
            other = type(self)(copy.deepcopy(self.cfg, memo), kernels=self.kernels)
        finally:
            torch.set_default_dtype(before)
        other.load_state_dict(self.state_dict())
        memo[id(self)] = other
        for name in ("actor", "critic", "actor_target", "critic_target"):
            mine, theirs = getattr(self, name), getattr(other, name)
            memo[id(mine)] = theirs
            for a, b in zip(mine.parameters(), theirs.parameters(), strict=True):
                memo[id(a)] = b
            for a, b in zip(mine.buffers(), theirs.buffers(), strict=True):
                memo[id(a)] = b
        return other

    def state_dict(self) -> dict[str, Any]:
        """A deep-copied snapshot of networks, targets, optimisers and the update count.

        Restoring it with :meth:`load_state_dict` makes all later updates bit-identical (the
        update itself draws no random numbers). Its tensors are views of copies of the flat
        buffers (one storage per buffer, as ``torch.save`` keeps it).
        """
        return copy.deepcopy(
            {
                "actor": self.actor.state_dict(),
                "critic": self.critic.state_dict(),
                "actor_target": self.actor_target.state_dict(),
                "critic_target": self.critic_target.state_dict(),
                "actor_opt": self.actor_opt.state_dict(),
                "critic_opt": self.critic_opt.state_dict(),
                "n_updates": self.n_updates,
                "config": asdict(self.cfg),
            }
        )

    def load_state_dict(self, state: dict[str, Any]) -> None:
        state = copy.deepcopy(state)  # optimisers would otherwise share tensors with `state`
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self._adams = None  # new optimiser state tensors: re-bind the direct Adam steps
        self.n_updates = int(state["n_updates"])
