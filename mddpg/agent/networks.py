"""Actor and critic networks of MDDPG (Section II-B/C, Fig. 2).

Both networks use batch normalisation in their hidden dense layers (Section II-C, skill 2):
``Linear -> BatchNorm1d -> ReLU``. The output layers have no normalisation and start small
(uniform in +-``final_init``, 3e-3 as in DDPG), so an untrained actor outputs almost zero and the
executed action equals the P controller's (Eq. 7 with a = 0).

Batch norm and batch size 1: an action is chosen for one state at a time, where batch statistics
are meaningless (and ``BatchNorm1d`` refuses a batch of one in train mode). The networks are
therefore kept in **eval mode** (running statistics) for acting and for the target networks, and
switched to **train mode** (batch statistics, running statistics updated) only inside an update.
:class:`mddpg.agent.ddpg.DDPG` handles this; users of the bare modules must call ``.eval()``
before acting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from mddpg.exploration.param_noise import NORMALISATION_TYPES


@dataclass
class NetworkConfig:
    """Sizes of the actor and the critic.

    Attributes:
        obs_dim: state size (12: P, O, F, M, each normalised to [-1, 1]; Eq. 3).
        act_dim: action size (6: dx, dy, dz, ax, ay, az; Eq. 2).
        action_bound: b, the actor's output lies in [-b, b] (b = 0.2 in the paper, Section V-B).
        actor_hidden: widths of the actor's hidden layers (authors' code: 64, 64).
        critic_state_width: width of the critic's first-layer state branch (authors' code: 64).
        critic_action_width: width of the critic's first-layer action branch (authors' code: 64).
        critic_hidden: widths of the critic's hidden layers after the concatenation (code: 64).
        batch_norm: batch normalisation in the hidden layers (paper: yes).
        final_init: half-width of the uniform initialisation of both output layers.
    """

    obs_dim: int = 12
    act_dim: int = 6
    action_bound: float = 0.2
    actor_hidden: tuple[int, ...] = (64, 64)
    critic_state_width: int = 64
    critic_action_width: int = 64
    critic_hidden: tuple[int, ...] = (64,)
    batch_norm: bool = True
    final_init: float = 3e-3


def _dense(n_in: int, n_out: int, batch_norm: bool) -> nn.Sequential:
    """``Linear -> [BatchNorm1d] -> ReLU``."""
    layers: list[nn.Module] = [nn.Linear(n_in, n_out)]
    if batch_norm:
        layers.append(nn.BatchNorm1d(n_out))
    layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def _small_linear(n_in: int, n_out: int, bound: float) -> nn.Linear:
    layer = nn.Linear(n_in, n_out)
    nn.init.uniform_(layer.weight, -bound, bound)
    nn.init.uniform_(layer.bias, -bound, bound)
    return layer


class Actor(nn.Module):
    """Deterministic policy pi(s): (n, obs_dim) normalised states -> (n, act_dim) in [-b, b]."""

    def __init__(self, cfg: NetworkConfig) -> None:
        super().__init__()
        widths = [cfg.obs_dim, *cfg.actor_hidden]
        self.body = nn.Sequential(
            *(_dense(a, b, cfg.batch_norm) for a, b in zip(widths[:-1], widths[1:], strict=True))
        )
        self.out = _small_linear(widths[-1], cfg.act_dim, cfg.final_init)
        self.register_buffer("action_bound", torch.tensor(float(cfg.action_bound)))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.action_bound * torch.tanh(self.out(self.body(obs)))


class Critic(nn.Module):
    """Action value Q(s, a): separate first-layer branches for s and a (Section II-C, skill 3).

    ``(n, obs_dim), (n, act_dim) -> (n, 1)``. The branch widths set how much capacity the state and
    the action get; the two branch outputs are concatenated and passed through ``critic_hidden``.
    """

    def __init__(self, cfg: NetworkConfig) -> None:
        super().__init__()
        self.state_branch = _dense(cfg.obs_dim, cfg.critic_state_width, cfg.batch_norm)
        self.action_branch = _dense(cfg.act_dim, cfg.critic_action_width, cfg.batch_norm)
        widths = [cfg.critic_state_width + cfg.critic_action_width, *cfg.critic_hidden]
        self.body = nn.Sequential(
            *(_dense(a, b, cfg.batch_norm) for a, b in zip(widths[:-1], widths[1:], strict=True))
        )
        self.out = _small_linear(widths[-1], 1, cfg.final_init)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        h = torch.cat((self.state_branch(obs), self.action_branch(action)), dim=-1)
        return self.out(self.body(h))


def is_normalisation(module: nn.Module) -> bool:
    """True for normalisation layers (their parameters are not perturbed by parameter noise)."""
    return isinstance(module, NORMALISATION_TYPES)


class FoldedPolicy:
    """A numpy snapshot of an :class:`Actor` in eval mode, batch norm folded into the Linears.

    Eval-mode batch norm is affine, so ``Linear -> BatchNorm1d`` is one Linear with
    ``W' = W * s`` (row-wise) and ``b' = (b - running_mean) * s + beta``,
    ``s = gamma / sqrt(running_var + eps)``. Acting on one state then costs a few numpy matrix-
    vector products instead of a dozen torch calls. The snapshot (float64) is rebuilt lazily when
    any parameter or buffer of the actor changed since (tracked with torch's in-place version
    counters: optimiser steps, ``load_state_dict``, in-place edits, train-mode forwards through
    the module, which increment ``num_batches_tracked``); :meth:`refresh` forces it.

    Always evaluates the eval-mode policy, whatever ``actor.training`` is. Call it with
    ``(obs_dim,)`` -> ``(act_dim,)`` or ``(n, obs_dim)`` -> ``(n, act_dim)``, float32 out.
    """

    def __init__(self, actor: nn.Module) -> None:
        body, out = getattr(actor, "body", None), getattr(actor, "out", None)
        ok = isinstance(body, nn.Sequential) and isinstance(out, nn.Linear)
        ok = ok and hasattr(actor, "action_bound")
        for block in body if ok else ():
            kinds = [type(m) for m in block]
            ok = ok and kinds in ([nn.Linear, nn.ReLU], [nn.Linear, nn.BatchNorm1d, nn.ReLU])
        if not ok:
            raise TypeError(
                "folded_policy needs an Actor-shaped module: .body = Sequential of "
                "Sequential(Linear, [BatchNorm1d], ReLU), .out = Linear, .action_bound"
            )
        self.actor = actor
        self._tensors = [*actor.parameters(), *actor.buffers()]
        self._versions: tuple[int, ...] | None = None
        self.layers: list[tuple[np.ndarray, np.ndarray]] = []

    def refresh(self) -> None:
        """Rebuild the folded weights from the actor's current tensors."""
        layers = []
        with torch.no_grad():
            for block in self.actor.body:
                lin = block[0]
                w = lin.weight.detach().double()
                b = lin.bias.detach().double()
                if isinstance(block[1], nn.BatchNorm1d):
                    bn = block[1]
                    s = bn.weight.double() / torch.sqrt(bn.running_var.double() + bn.eps)
                    w = w * s[:, None]
                    b = (b - bn.running_mean.double()) * s + bn.bias.double()
                layers.append((w.numpy().T.copy(), b.numpy().copy()))
            out = self.actor.out
            layers.append(
                (out.weight.detach().double().numpy().T.copy(), out.bias.double().numpy().copy())
            )
            self.bound = float(self.actor.action_bound)
        self.layers = layers
        self._versions = tuple([t._version for t in self._tensors])

    def current(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The folded layers ``[(W (in, out), b (out,)), ...]`` (float64), refreshed first if
        the actor changed since the last snapshot."""
        if self._versions != tuple([t._version for t in self._tensors]):
            self.refresh()
        return self.layers

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self._versions != tuple([t._version for t in self._tensors]):
            self.refresh()
        h = np.asarray(obs, np.float64)
        *hidden, (w_out, b_out) = self.layers
        for w, b in hidden:
            h = h @ w
            h += b
            np.maximum(h, 0.0, out=h)
        h = h @ w_out
        h += b_out
        np.tanh(h, out=h)
        h *= self.bound
        return h.astype(np.float32)


class StackedPolicy:
    """S :class:`FoldedPolicy` snapshots evaluated at once (parallel seeds): ``(S, obs_dim)``
    -> ``(S, act_dim)`` float32, row ``k`` bit-identical to ``policies[k](obs[k])`` (one
    ``np.matmul`` over the stack per layer is the same product per row as the 1-D one).

    :meth:`load` stacks the policies' current layers (call it again after the actors or the
    perturbations changed: once per episode in the lockstep loop).
    """

    def __init__(self) -> None:
        self.layers: list[tuple[np.ndarray, np.ndarray]] = []
        self.bound = np.ones((0, 1, 1))

    def load(self, policies: list[FoldedPolicy]) -> None:
        """Stack the policies' current layers."""
        per_seed = [p.current() for p in policies]
        self.layers = [
            (
                np.stack([layers[i][0] for layers in per_seed]),
                np.stack([layers[i][1] for layers in per_seed])[:, None, :],
            )
            for i in range(len(per_seed[0]))
        ]
        self.bound = np.array([p.bound for p in policies], np.float64)[:, None, None]

    def set(self, layers: list[tuple[np.ndarray, np.ndarray]], bound: np.ndarray) -> None:
        """Use stacked folded layers ``[(W (S, in, out), b (S, 1, out)), ...]`` and bounds
        (S, 1, 1) computed elsewhere (e.g. the perturbed actors of parameter noise)."""
        self.layers, self.bound = layers, bound

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """``(S, obs_dim)`` -> ``(S, act_dim)``, or ``(S, n, obs_dim)`` -> ``(S, n, act_dim)``
        (row ``k`` as ``policies[k]`` evaluates the (n, obs_dim) batch ``obs[k]``)."""
        x = np.asarray(obs, np.float64)
        if x.ndim == 3:
            return self._forward(x)
        return self._forward(x[:, None, :])[:, 0, :]

    def each_row(self, obs: np.ndarray, repeat: int) -> np.ndarray:
        """``(S * repeat, obs_dim)`` -> ``(S * repeat, act_dim)``: rows ``k * repeat ..
        (k + 1) * repeat - 1`` each as ``policies[k]`` evaluates that one observation (the
        layers broadcast over the repeats, not copied)."""
        x = np.asarray(obs, np.float64)
        h = x.reshape(len(self.bound), repeat, 1, x.shape[-1])
        *hidden, (w_out, b_out) = self.layers
        for w, b in hidden:
            h = np.matmul(h, w[:, None])
            h += b[:, None]
            np.maximum(h, 0.0, out=h)
        h = np.matmul(h, w_out[:, None])
        h += b_out[:, None]
        np.tanh(h, out=h)
        h *= self.bound[:, None]
        return h.reshape(len(x), -1).astype(np.float32)

    def _forward(self, h: np.ndarray) -> np.ndarray:
        *hidden, (w_out, b_out) = self.layers
        for w, b in hidden:
            h = np.matmul(h, w)
            h += b
            np.maximum(h, 0.0, out=h)
        h = np.matmul(h, w_out)
        h += b_out
        np.tanh(h, out=h)
        h *= self.bound
        return h.astype(np.float32)


def folded_policy(actor: nn.Module) -> FoldedPolicy:
    """Fast numpy eval-mode policy of ``actor`` (see :class:`FoldedPolicy`); self-refreshing."""
    return FoldedPolicy(actor)
