"""S DDPG agents in a feature-major layout: faster than :class:`StackedDDPG`, rounded otherwise.

:class:`FastStackedDDPG` is a :class:`~mddpg.agent.stacked.StackedDDPG` (same storage, loading,
export, Adam and soft update) whose forward and backward passes hold activations as
``(S, features, n)``: seed ``k``'s layer input is the ``features x n`` matrix ``X_k`` and a Linear
is ``W_k X_k + b_k``, one ``torch.baddbmm`` over contiguous seed-major operands (the weights are
the flat buffers' ``(S, out, in)`` views as they are, no transposes), which MKL runs as one batched
GEMM. ``train.parallel_exact=false`` selects it (:class:`~mddpg.runs.lockstep.Lockstep`).

The arithmetic is the single agent's (Eqs. 4-5, the same batch-norm statistics, Adam and soft
update), but not its rounding: BLAS sums each dot product in another order for ``W X`` than for
the single agent's ``x W^T``, the batch-norm mean and variance are reduced along a contiguous
row (the single agent's kernel reduces a strided column), and the critic's input gradient in
the actor step is computed for the action half only. Differences start at ~1e-7 relative in an
update and grow over training as any two float32 runs of a chaotic loop do; that the learning
curves are statistically the same is measured by ``bench/seeds.py --parallel S --compare
train.parallel_exact=false`` (docs/parallel.md). Adam and the soft update run the parent's
per-seed code, so they add no difference of their own.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from mddpg.agent.kernels import Kernels
from mddpg.agent.replay import BATCH_FIELDS
from mddpg.agent.stacked import StackedBatch, StackedDDPG, _Block, _StackedActor, _StackedCritic

__all__ = ["FastStackedDDPG"]


def _feature_major(x: np.ndarray, dtype: torch.dtype) -> Tensor:
    """A batch array (n, S, k) -> (S, k, n) contiguous; (n, S) -> (S, n); of ``dtype``."""
    t = torch.as_tensor(x, dtype=dtype)
    t = t.permute(1, 2, 0) if t.dim() == 3 else t.t()
    return t.contiguous()


class _FastBlock(_Block):
    """``Linear -> [BatchNorm1d] -> ReLU`` of S networks on ``(S, features, n)`` activations:
    :class:`~mddpg.agent.stacked._Block`'s views, with the bias and the batch-norm parameters
    shaped ``(S, out, 1)`` to broadcast over the batch columns and the running ``mean``/``var``
    kept ``(S, out)``.
    """

    def __init__(
        self,
        p: dict[str, Tensor],
        grad: dict[str, Tensor],
        stats: tuple[Tensor, Tensor] | None,
        bn: nn.BatchNorm1d | None,
        kernels: Kernels,
    ) -> None:
        super().__init__(p, grad, stats, bn, kernels)
        self.b3 = self.b.unsqueeze(2)
        if self.bn:
            assert stats is not None
            self.g3, self.beta3 = self.g.unsqueeze(2), self.beta.unsqueeze(2)
            self.mean, self.var = stats

    def refresh(self) -> None:
        """Nothing to do: the passes read the parameter views directly (no contiguous copies
        for a batch-norm kernel)."""

    def forward(self, x: Tensor, train: bool) -> tuple[Tensor, tuple]:
        """(S, in, n) -> (S, out, n) relu output and what the backward pass needs."""
        z = torch.baddbmm(self.b3, self.w, x)
        if not self.bn:
            a = z.relu_()
            return a, (x, a, None)
        n = z.shape[2]
        if train:  # batch statistics per seed and feature (biased), running ones (unbiased)
            mu = z.sum(2, keepdim=True).div_(n)
            zc = z - mu
            var = (zc * zc).sum(2, keepdim=True).div_(n)
            invstd = (var + self.eps).rsqrt_()
            xhat = zc.mul_(invstd)
            h = xhat * self.g3
            m = self.momentum
            self.mean.mul_(1.0 - m).add_(mu.squeeze(2), alpha=m)
            unbiased = n / (n - 1) if n > 1 else math.nan  # one sample: NaN, as ATen's kernel
            self.var.mul_(1.0 - m).add_(var.squeeze(2), alpha=m * unbiased)
            a = h.add_(self.beta3).relu_()
            return a, (x, a, (xhat, invstd))
        scale = (self.var + self.eps).rsqrt_().mul_(self.g).unsqueeze(2)
        shift = self.beta3 - self.mean.unsqueeze(2) * scale
        a = z.mul_(scale).add_(shift).relu_()
        return a, (x, a, scale)

    def backward(
        self, da: Tensor, cache: tuple, train: bool, need_dx: bool, cols: slice | None = None
    ) -> Tensor | None:
        """Gradient w.r.t. the block's input (S, in, n), or its rows ``cols`` (the critic's
        concatenation); in train mode also writes the parameter gradients."""
        x, a, bn = cache
        dz = self._relu_backward(da.expand_as(a), a, 0)
        if self.bn and train:  # d/dz of g * (z - mu) * invstd + beta with batch mu, invstd
            xhat, invstd = bn
            n = xhat.shape[2]
            dbeta = dz.sum(2, keepdim=True)
            dg = (dz * xhat).sum(2, keepdim=True)
            self.gbeta.copy_(dbeta.squeeze(2))
            self.gg.copy_(dg.squeeze(2))
            dz = (dz - dbeta / n).sub_(xhat * (dg / n)).mul_(invstd * self.g3)
        elif self.bn:
            dz = dz * bn
        if train:  # dW = dz x^T, db = sum over the batch
            self.gw.copy_(torch.bmm(dz, x.transpose(1, 2)))
            self.gb.copy_(dz.sum(2))
        if not need_dx:
            return None
        w = self.w if cols is None else self.w[:, :, cols]
        return torch.bmm(w.transpose(1, 2), dz)


class _FastActor(_StackedActor):
    """pi(s) of S actors: (S, obs_dim, n) -> (S, act_dim, n)."""

    def __init__(self, blocks: list[Any], w: Tensor, b: Tensor, gw: Tensor, gb: Tensor, owner: Any):
        super().__init__(blocks, w, b, gw, gb, owner)
        self.b3 = b.unsqueeze(2)  # (S, out, 1): broadcast over the batch columns

    def forward(self, obs: Tensor, train: bool) -> tuple[Tensor, tuple]:
        h, caches = obs, []
        for blk in self.blocks:
            h, c = blk.forward(h, train)
            caches.append(c)
        t = torch.baddbmm(self.b3, self.w_out, h).tanh_()
        return self.owner.action_bound * t, (h, t, caches)

    def backward(self, dpi: Tensor, cache: tuple) -> None:
        h, t, caches = cache
        du = self._tanh_backward(dpi * self.owner.action_bound, t)
        self.gw_out.copy_(torch.bmm(du, h.transpose(1, 2)))
        self.gb_out.copy_(du.sum(2))
        da = torch.bmm(self.w_out.transpose(1, 2), du)
        for i in range(len(self.blocks) - 1, -1, -1):
            da = self.blocks[i].backward(da, caches[i], True, need_dx=i > 0)


class _FastCritic(_StackedCritic):
    """Q(s, a) of S critics: (S, obs_dim, n), (S, act_dim, n) -> (S, 1, n)."""

    def __init__(self, blocks: list[Any], w: Tensor, b: Tensor, gw: Tensor, gb: Tensor, owner: Any):
        super().__init__(blocks, w, b, gw, gb, owner)
        self.b3 = b.unsqueeze(2)

    def forward(self, obs: Tensor, action: Tensor, train: bool) -> tuple[Tensor, tuple]:
        hs, cs = self.state.forward(obs, train)
        ha, ca = self.action.forward(action, train)
        h = torch.cat((hs, ha), dim=1)
        caches = [cs, ca]
        for blk in self.body:
            h, c = blk.forward(h, train)
            caches.append(c)
        return torch.baddbmm(self.b3, self.w_out, h), (h, caches)

    def backward(self, dq: Tensor, cache: tuple) -> None:
        """Train mode: parameter gradients for ``dq`` = d loss / d Q, (S, 1, n)."""
        h, caches = cache
        self.gw_out.copy_(torch.bmm(dq, h.transpose(1, 2)))
        self.gb_out.copy_(dq.sum(2))
        dh = torch.bmm(self.w_out.transpose(1, 2), dq)
        dh = self._body_backward(dh, caches, True, slice(None))
        self.state.backward(dh[:, : self.split], caches[0], True, need_dx=False)
        self.action.backward(dh[:, self.split :], caches[1], True, need_dx=False)

    def action_grad(self, dq: float, cache: tuple) -> Tensor:
        """Eval mode: d loss / d action for d loss / d Q = ``dq`` in every column; (S, act, n)."""
        _, caches = cache
        dh = (self.w_out * dq).transpose(1, 2)  # (S, hidden, 1), broadcast over the batch
        da = self._body_backward(dh, caches, False, slice(self.split, None))
        out = self.action.backward(da, caches[1], False, need_dx=True)
        assert out is not None
        return out

    def _body_backward(self, dh: Tensor, caches: list[tuple], train: bool, cols: slice) -> Tensor:
        """Back through the layers after the concatenation: the gradient of the concatenated
        branch outputs, rows ``cols`` of it."""
        if not self.body:
            return dh.expand(-1, -1, caches[0][1].shape[2])[:, cols]
        for i in range(len(self.body) - 1, 0, -1):
            dh = self.body[i].backward(dh, caches[i + 2], train, need_dx=True)
        out = self.body[0].backward(dh, caches[2], train, need_dx=True, cols=cols)
        assert out is not None
        return out


class FastStackedDDPG(StackedDDPG):
    """:class:`StackedDDPG` with feature-major passes (see the module docstring): the same
    update of each seed, rounded otherwise; 1.2-1.7x as fast for 4-20 seeds here
    (``bench/stacked.py``)."""

    def _pass_types(self) -> tuple[type, type, type]:
        return _FastBlock, _FastActor, _FastCritic

    _Q_AXIS = 1  # Q is (S, 1, n)

    def _batch_tensors(self, batch: StackedBatch) -> tuple[Tensor, ...]:
        dt = self.online.dtype
        return tuple(_feature_major(getattr(batch, f), dt) for f in BATCH_FIELDS)

    def _seed_rows(self, t: Tensor) -> Tensor:
        return t  # already (S, n)

    def _sum_squares(self, td: Tensor) -> Tensor:
        return (td * td).sum(1)
