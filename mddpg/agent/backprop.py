"""Hand-written forward and backward passes of the actor and the critic (no autograd).

A batch-64 update of 64-wide networks spends most of its time in PyTorch's per-call overhead
(``nn.Module`` calls, graph building, the autograd engine, ``Optimizer.step`` bookkeeping), not in
arithmetic. These classes run the same arithmetic as plain tensor ops on the modules' own
parameter tensors, and call the same ATen kernels autograd calls, in the same order, so the
gradients equal autograd's (``tests/agent/test_backprop.py`` compares whole updates).

For one hidden block ``z = x W^T + b``, ``h = BN(z)``, ``a = relu(h)`` (batch of n):

    dh = da * [a > 0]                                                    (threshold_backward)
    BN, train:  dz = gamma invstd / n * (n dh - sum dh - xhat sum(dh xhat)),
                dgamma = sum(dh xhat), dbeta = sum(dh)          (native_batch_norm_backward)
    BN, eval:   dz = dh gamma / sqrt(running_var + eps)
    dW = dz^T x,   db = sum_n dz,   dx = dz W

Train-mode forwards update the running statistics exactly as ``nn.BatchNorm1d`` does (same
kernel: momentum, unbiased variance); the caller increments ``num_batches_tracked``.

The kernels (ATen's, or public stand-ins with the same signatures) come from
:mod:`mddpg.agent.kernels`, chosen once per pass.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from mddpg.agent.adam import Adam, public_adam_step
from mddpg.agent.flat import FlatLayout, aliases
from mddpg.agent.kernels import Kernels, default_kernels
from mddpg.agent.networks import Actor, Critic

_GRAD_MASK = [True, True, True]
_INPUT_MASK = [True, False, False]


class _GradFor:
    """Gradient buffer of a parameter: the caller's (e.g. views of a flat buffer) or new zeros."""

    def __init__(self, params: list[nn.Parameter], grads: list[Tensor] | None) -> None:
        if grads is not None and len(grads) != len(params):
            raise ValueError(f"{len(grads)} gradient buffers for {len(params)} parameters")
        self._given = {} if grads is None else dict(zip(map(id, params), grads, strict=True))

    def __call__(self, p: nn.Parameter) -> Tensor:
        g = self._given.get(id(p))
        if g is None:
            return torch.zeros_like(p.detach())
        if g.shape != p.shape or g.dtype != p.dtype or not g.is_contiguous():
            raise ValueError(f"gradient buffer {tuple(g.shape)} for a parameter {tuple(p.shape)}")
        return g


class _Dense:
    """Tensors of one ``Linear -> [BatchNorm1d] -> ReLU`` block (detached aliases) and its grads.

    The aliases share storage with the module's parameters and buffers, so optimiser steps and
    ``load_state_dict`` (both in place) are seen without re-binding.
    """

    def __init__(self, block: nn.Sequential, grad_for: _GradFor, kernels: Kernels) -> None:
        lin = block[0]
        if not isinstance(lin, nn.Linear) or not isinstance(block[-1], nn.ReLU):
            raise TypeError(f"expected Linear -> [BatchNorm1d] -> ReLU, got {block}")
        self.w = lin.weight.detach()
        self.wt = self.w.t()
        self.b = lin.bias.detach()
        self.gw = grad_for(lin.weight)
        self.gb = grad_for(lin.bias)
        self.grads = {lin.weight: self.gw, lin.bias: self.gb}
        self._bn_forward = kernels.batch_norm
        self._bn_backward = kernels.batch_norm_backward
        self._relu_backward = kernels.relu_backward
        bn = block[1] if len(block) == 3 else None
        self.bn = bn is not None
        if bn is not None:
            if not (isinstance(bn, nn.BatchNorm1d) and bn.affine and bn.track_running_stats):
                raise TypeError(f"expected an affine BatchNorm1d with running stats, got {bn}")
            if bn.momentum is None:
                raise TypeError("BatchNorm1d with momentum=None (cumulative average) unsupported")
            self.g, self.beta = bn.weight.detach(), bn.bias.detach()
            self.mean, self.var = bn.running_mean, bn.running_var
            self.count = bn.num_batches_tracked
            self.momentum, self.eps = float(bn.momentum), float(bn.eps)
            self.gg = grad_for(bn.weight)
            self.gbeta = grad_for(bn.bias)
            self.grads.update({bn.weight: self.gg, bn.bias: self.gbeta})

    def forward(self, x: Tensor, train: bool) -> tuple[Tensor, tuple]:
        """(n, in) -> (n, out) relu output and what the backward pass needs."""
        z = torch.addmm(self.b, x, self.wt)
        if not self.bn:
            a = z.relu_()
            return a, (x, a, None, None, None)
        h, mu, invstd = self._bn_forward(
            z, self.g, self.beta, self.mean, self.var, train, self.momentum, self.eps
        )
        a = h.relu_()
        return a, (x, a, z, mu, invstd)

    def backward(self, da: Tensor, cache: tuple, train: bool, need_dx: bool) -> Tensor | None:
        """Gradient w.r.t. the block's input; in train mode also writes the parameter grads.

        Train mode: BN with the batch statistics; BN grads are returned to the caller through
        ``self._bn_grads`` (copied in one fused op per network). Eval mode: running statistics,
        no parameter grads (the actor loss differentiates the critic only w.r.t. its input).
        """
        x, a, z, mu, invstd = cache
        dz = self._relu_backward(da, a, 0)
        if self.bn:
            if train:
                dz, dg, dbeta = self._bn_backward(
                    dz, z, self.g, self.mean, self.var, mu, invstd, True, self.eps, _GRAD_MASK
                )
                self._bn_grads = (dg, dbeta)
            else:
                dz = self._bn_backward(
                    dz, z, self.g, self.mean, self.var, None, None, False, self.eps, _INPUT_MASK
                )[0]
        if train:
            torch.mm(dz.t(), x, out=self.gw)
            torch.sum(dz, 0, out=self.gb)
        return torch.mm(dz, self.w) if need_dx else None


def _copy_bn_grads(buffers: list[Tensor], blocks: list[_Dense]) -> None:
    """Batch-norm parameter grads of a train-mode backward into their buffers."""
    grads = [g for b in blocks if b.bn for g in b._bn_grads]
    for buf, g in zip(buffers, grads, strict=True):
        buf.copy_(g)


def _grad_list(module: nn.Module, blocks: list[_Dense], out: nn.Linear, gw: Tensor, gb: Tensor):
    grads = {out.weight: gw, out.bias: gb}
    for blk in blocks:
        grads.update(blk.grads)
    return [grads[p] for p in module.parameters()]


class ActorPass:
    """pi(s) = b tanh(W_out a_L + b_out) of :class:`Actor`, forward and backward by hand.

    ``kernels``: :data:`mddpg.agent.kernels.INTERNAL` or ``PUBLIC``; default
    :func:`~mddpg.agent.kernels.default_kernels`.
    """

    def __init__(
        self, actor: Actor, grads: list[Tensor] | None = None, kernels: Kernels | None = None
    ) -> None:
        kernels = kernels or default_kernels()
        self.params = list(actor.parameters())
        grad_for = _GradFor(self.params, grads)
        self.blocks = [_Dense(blk, grad_for, kernels) for blk in actor.body]
        self._tanh_backward = kernels.tanh_backward
        self.w_out = actor.out.weight.detach()
        self.wt_out = self.w_out.t()
        self.b_out = actor.out.bias.detach()
        self.bound = actor.action_bound
        self.gw_out = grad_for(actor.out.weight)
        self.gb_out = grad_for(actor.out.bias)
        self.grads = _grad_list(actor, self.blocks, actor.out, self.gw_out, self.gb_out)
        self.counts = [b.count for b in self.blocks if b.bn]
        self._bn_grad_bufs = [g for b in self.blocks if b.bn for g in (b.gg, b.gbeta)]

    def forward(self, obs: Tensor, train: bool) -> tuple[Tensor, tuple]:
        """(n, obs_dim) -> (n, act_dim) actions in [-b, b]; ``train``: batch statistics."""
        h, caches = obs, []
        for blk in self.blocks:
            h, c = blk.forward(h, train)
            caches.append(c)
        t = torch.tanh(torch.addmm(self.b_out, h, self.wt_out))
        return self.bound * t, (h, t, caches)

    def backward(self, dpi: Tensor, cache: tuple) -> None:
        """Write d loss / d theta into ``self.grads`` given ``dpi`` = d loss / d pi (train mode)."""
        h, t, caches = cache
        du = self._tanh_backward(dpi * self.bound, t)
        torch.mm(du.t(), h, out=self.gw_out)
        torch.sum(du, 0, out=self.gb_out)
        da = torch.mm(du, self.w_out)
        for i in range(len(self.blocks) - 1, -1, -1):
            da = self.blocks[i].backward(da, caches[i], True, need_dx=i > 0)
        _copy_bn_grads(self._bn_grad_bufs, self.blocks)


class CriticPass:
    """Q(s, a) of :class:`Critic`, forward and backward by hand (``kernels`` as for
    :class:`ActorPass`)."""

    def __init__(
        self, critic: Critic, grads: list[Tensor] | None = None, kernels: Kernels | None = None
    ) -> None:
        kernels = kernels or default_kernels()
        self.params = list(critic.parameters())
        grad_for = _GradFor(self.params, grads)
        self.state = _Dense(critic.state_branch, grad_for, kernels)
        self.action = _Dense(critic.action_branch, grad_for, kernels)
        self.body = [_Dense(blk, grad_for, kernels) for blk in critic.body]
        self.blocks = [self.state, self.action, *self.body]
        self.split = self.state.w.shape[0]
        self.w_out = critic.out.weight.detach()
        self.wt_out = self.w_out.t()
        self.b_out = critic.out.bias.detach()
        self.gw_out = grad_for(critic.out.weight)
        self.gb_out = grad_for(critic.out.bias)
        self.grads = _grad_list(critic, self.blocks, critic.out, self.gw_out, self.gb_out)
        self.weights = [b.w for b in self.blocks] + [self.w_out]
        self.weight_grads = [b.gw for b in self.blocks] + [self.gw_out]
        self.counts = [b.count for b in self.blocks if b.bn]
        self._bn_grad_bufs = [g for b in self.blocks if b.bn for g in (b.gg, b.gbeta)]

    def forward(self, obs: Tensor, action: Tensor, train: bool) -> tuple[Tensor, tuple]:
        """(n, obs_dim), (n, act_dim) -> (n, 1); ``train``: batch statistics."""
        hs, cs = self.state.forward(obs, train)
        ha, ca = self.action.forward(action, train)
        h = torch.cat((hs, ha), dim=-1)
        caches = [cs, ca]
        for blk in self.body:
            h, c = blk.forward(h, train)
            caches.append(c)
        return torch.addmm(self.b_out, h, self.wt_out), (h, caches)

    def backward(self, dq: Tensor, cache: tuple) -> None:
        """Train mode: write d loss / d theta into ``self.grads`` given (n, 1) ``dq``."""
        h, caches = cache
        torch.mm(dq.t(), h, out=self.gw_out)
        torch.sum(dq, 0, out=self.gb_out)
        dh = self._body_backward(torch.mm(dq, self.w_out), caches, True)
        self.state.backward(dh[:, : self.split], caches[0], True, need_dx=False)
        self.action.backward(dh[:, self.split :], caches[1], True, need_dx=False)
        _copy_bn_grads(self._bn_grad_bufs, self.blocks)

    def action_grad(self, dq: float, cache: tuple) -> Tensor:
        """Eval mode: d loss / d action for d loss / d Q = ``dq`` in every row; (n, act_dim)."""
        _, caches = cache
        dh = self._body_backward(self.w_out * dq, caches, False)
        return self.action.backward(dh[:, self.split :], caches[1], False, need_dx=True)

    def _body_backward(self, dh: Tensor, caches: list[tuple], train: bool) -> Tensor:
        for i in range(len(self.body) - 1, -1, -1):
            dh = self.body[i].backward(dh, caches[i + 2], train, need_dx=True)
        return dh


class FusedAdam:
    """``opt.step()`` of a single-group Adam without its per-call Python bookkeeping.

    ``opt``: a :class:`mddpg.agent.adam.Adam` (what :class:`~mddpg.agent.ddpg.DDPG` uses) or a
    ``torch.optim.Adam``; both keep the same ``param_groups`` and ``state``.

    Calls the same kernel with the optimiser's own state tensors (created here exactly as
    ``Adam`` would on its first step), so ``opt.state_dict()`` stays valid. Points each
    parameter's ``.grad`` at ``grads``. Falls back to ``opt.step()`` for an unusual optimiser
    (AMSGrad, tensor ``lr``, ...). Re-create it after ``opt.load_state_dict`` (new state tensors).

    Flat mode: given a :class:`~mddpg.agent.flat.FlatLayout` and the flat buffers that the
    parameters and ``grads`` are views of, the state (``exp_avg``, ``exp_avg_sq``) is moved into
    flat buffers of the same layout (values kept; the optimiser's state entries become views),
    and each step is one kernel call per layout segment instead of one per parameter (the same
    numbers: see :mod:`mddpg.agent.flat`). Needs all step counts equal (they are, unless a state
    was edited); otherwise the per-tensor kernel call is used.

    A non-fused optimiser without weight decay or maximisation is stepped alike with Adam's
    arithmetic in public ops (:func:`mddpg.agent.adam.public_adam_step`; per segment in flat
    mode, the numbers of ``torch.optim.Adam``'s default CPU path).

    ``direct=False`` always steps through ``opt.step()`` (the same numbers, with its per-call
    bookkeeping).
    """

    def __init__(
        self,
        opt: Adam | torch.optim.Adam,
        grads: list[Tensor],
        layout: FlatLayout | None = None,
        flat_params: Tensor | None = None,
        flat_grads: Tensor | None = None,
        direct: bool = True,
    ) -> None:
        self.opt = opt
        (group,) = opt.param_groups
        self.group = group
        self.params = list(group["params"])
        self.grads = grads
        for p, g in zip(self.params, grads, strict=True):
            p.grad = g
        self.fused = bool(group.get("fused"))
        # not fused: Adam's arithmetic in public ops (mddpg.agent.adam), plain Adam only
        plain = group["weight_decay"] == 0 and not group["maximize"]
        self.fast = bool(
            direct
            and (self.fused or plain)
            and not group["amsgrad"]
            and not group["capturable"]
            and not group["differentiable"]
            and not group.get("decoupled_weight_decay", False)
            and not torch.is_tensor(group["lr"])
        )
        self.flat = False
        if not self.fast:
            return
        # The step counts become 0-d views of one vector, so one add_ advances them all (a
        # foreach add over 0-d tensors costs ~1.3 us per tensor here); Adam's own step() still
        # works on them.
        self._counts = torch.zeros(len(self.params), dtype=torch.float32)
        states = [opt.state[p] for p in self.params]
        if flat_params is not None and flat_grads is not None and layout is not None:
            self.flat = self._bind_flat(states, layout, flat_params, flat_grads)
        if self.flat:
            return
        for i, (p, state) in enumerate(zip(self.params, states, strict=True)):
            if len(state) == 0:  # as Adam's first step would create it (same key order)
                state["step"] = self._counts[i]
                state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            else:
                self._counts[i] = state["step"]
                state["step"] = self._counts[i]
        self.steps = [opt.state[p]["step"] for p in self.params]
        self.exp_avgs = [opt.state[p]["exp_avg"] for p in self.params]
        self.exp_avg_sqs = [opt.state[p]["exp_avg_sq"] for p in self.params]

    def _bind_flat(
        self, states: list[dict], layout: FlatLayout, flat_params: Tensor, flat_grads: Tensor
    ) -> bool:
        if not (
            aliases(self.params, layout.views(flat_params))
            and aliases(self.grads, layout.views(flat_grads))
        ):
            return False
        fresh = [len(s) == 0 for s in states]
        if any(fresh) and not all(fresh):
            return False
        if not any(fresh):
            if {float(s["step"]) for s in states} != {float(states[0]["step"])}:
                return False
            for s, p in zip(states, self.params, strict=True):
                for key in ("exp_avg", "exp_avg_sq"):
                    t = s[key]
                    if t.shape != p.shape or t.dtype != p.dtype or t.device != p.device:
                        return False
        exp_avg, exp_avg_sq = layout.zeros(flat_params.dtype), layout.zeros(flat_params.dtype)
        avg_views, sq_views = layout.views(exp_avg), layout.views(exp_avg_sq)
        for i, s in enumerate(states):
            if fresh[i]:  # as Adam's first step would create it (same key order)
                s["step"] = self._counts[i]
            else:
                self._counts[i] = s["step"]
                s["step"] = self._counts[i]
                avg_views[i].copy_(s["exp_avg"])
                sq_views[i].copy_(s["exp_avg_sq"])
            s["exp_avg"], s["exp_avg_sq"] = avg_views[i], sq_views[i]
        segs = layout.segment_views
        self.steps = [self._counts[0]] * len(layout.segments)
        self.params, self.grads = segs(flat_params), segs(flat_grads)
        self.exp_avgs, self.exp_avg_sqs = segs(exp_avg), segs(exp_avg_sq)
        return True

    def step(self) -> None:
        if not self.fast:
            # outside inference mode: the state the first step creates outlives the update
            with torch.inference_mode(False):
                self.opt.step()
            return
        g = self.group
        beta1, beta2 = g["betas"]
        self._counts.add_(1)
        if not self.fused:
            lr, eps = g["lr"], g["eps"]
            if self.flat:  # one step count
                args = (self.params, self.grads, self.exp_avgs, self.exp_avg_sqs)
                public_adam_step(*args, float(self._counts[0]), lr, beta1, beta2, eps)
                return
            for p, grad, m, v, t in zip(
                self.params, self.grads, self.exp_avgs, self.exp_avg_sqs, self.steps, strict=True
            ):
                public_adam_step([p], [grad], [m], [v], float(t), lr, beta1, beta2, eps)
            return
        torch._fused_adam_(
            self.params,
            self.grads,
            self.exp_avgs,
            self.exp_avg_sqs,
            [],
            self.steps,
            amsgrad=False,
            lr=g["lr"],
            beta1=beta1,
            beta2=beta2,
            weight_decay=g["weight_decay"],
            eps=g["eps"],
            maximize=g["maximize"],
            grad_scale=None,
            found_inf=None,
        )
