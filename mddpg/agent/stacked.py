"""S DDPG agents as stacked tensors: one update call trains all of them (parallel seeds).

:class:`StackedDDPG` holds the actors, critics, targets and Adam states of S agents of one
:class:`~mddpg.agent.ddpg.DDPGConfig` and runs S updates of :meth:`DDPG.update
<mddpg.agent.ddpg.DDPG.update>` at once, in the same order (Eq. 4 target, critic step with batch
statistics, Eq. 5 actor step with the critic's running statistics, soft update, batch-norm
statistics copied into the targets), with hand-written backward passes as
:mod:`mddpg.agent.backprop`:

* activations are ``(n, S, features)``: a Linear is one ``torch.bmm`` over the S seeds (per
  seed the same ``x W^T`` product as the single agent's ``addmm``, the bias added after it as
  there), batch norm is one ``native_batch_norm`` over the ``(n, S * features)`` view, so each
  seed's statistics come from its own batch only (a seed-major layout, which lets BLAS batch
  the products, was measured slower here: the copies into batch norm's layout cost more);
* parameters, gradients and Adam moments are **seed-major** flat buffers ``(S, numel)``: row ``k``
  is seed ``k``'s flat buffer in the single agent's :class:`~mddpg.agent.flat.FlatLayout`. Adam
  (the fused kernel, or the public-op stand-in) and the soft update's ``lerp_`` run on the rows'
  layout segments, so every element takes the same code path (vectorised body or scalar tail)
  as in the single agent, and both are bit-identical per seed;
* running statistics are ``(S, features)`` per layer (contiguous, written in place by the batch
  norm kernel), copied into the targets with one op.

Rounding: where a wide call would take another code path than the single agent's (a batched
or strided product that BLAS computes with another kernel on this CPU, found by probing each
product's shapes, strides and alignment once per process: :func:`_product_way`; a
column-vectorised reduction whose tail falls elsewhere, the batch-norm backward's vector tail
for widths that are not a multiple of 16, a loss reduced over more elements), the stacked update
does what the single agent does per seed instead, so each seed's update is bit-identical to its
single update (``tests/parallel/test_stacked.py`` asserts it, for several network shapes and
both kernel sets).

Loading and export go through ordinary :meth:`DDPG.state_dict` dicts (:meth:`load_agents`,
:meth:`state_dicts`, :meth:`export`), so each seed's checkpoint is an ordinary one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from mddpg.agent.adam import has_fused_adam, public_adam_step
from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.flat import FlatLayout
from mddpg.agent.kernels import Kernels, default_kernels
from mddpg.agent.networks import Actor, Critic
from mddpg.agent.replay import BATCH_FIELDS

__all__ = ["StackedBatch", "StackedDDPG"]

_GRAD_MASK = [True, True, True]
_INPUT_MASK = [True, False, False]
_VECTOR = 32  # floats: a multiple of every SIMD width torch's CPU reductions use here
_BN_VECTOR = 16  # channels: widths the batch-norm backward kernel splits alike in both layouts


class StackedBatch:
    """S mini-batches of ``n`` transitions, float32, activations layout ``(n, S, ...)``.

    ``obs``/``next_obs`` (n, S, obs_dim), ``action`` (n, S, act_dim), ``reward`` and
    ``terminated`` (n, S). :meth:`from_batches` stacks S :class:`~mddpg.agent.replay.Batch`.
    """

    def __init__(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        self.obs, self.action, self.reward = obs, action, reward
        self.next_obs, self.terminated = next_obs, terminated

    @classmethod
    def from_batches(cls, batches: Sequence[Any]) -> StackedBatch:
        """Stack S batches of equal size along axis 1."""
        return cls(*(np.stack([getattr(b, f) for b in batches], axis=1) for f in BATCH_FIELDS))


def _stacked_views(buf: Tensor, layout: FlatLayout) -> list[Tensor]:
    """``(S, *shape)`` views of a seed-major ``(S, layout.numel)`` buffer, one per tensor."""
    s = buf.shape[0]
    return [
        buf[:, o : o + math.prod(shape)].view(s, *shape)
        for o, shape in zip(layout.offsets, layout.shapes, strict=True)
    ]


def _row_segments(buf: Tensor, layout: FlatLayout, rows: Sequence[int]) -> list[Tensor]:
    """1-D views of the layout segments of each row in ``rows`` (row-major order)."""
    return [buf[r, a:b] for r in rows for a, b in layout.segments]


def _bmm(a: Tensor, b: Tensor, out: Tensor, bias: Tensor | None = None) -> None:
    """``out[k] = [bias[k] +] a[k] @ b[k]`` for every seed k, with the bits of the single
    agent's ``mm`` / ``addmm`` of seed k's contiguous tensors, by the fastest of the ways
    that give exactly those bits for this call's shapes and strides on this CPU
    (:func:`_product_way`)."""
    _WAY_FUNCS[_product_way(a, b, out, bias)](a, b, out, bias)


def _by_bmm(a: Tensor, b: Tensor, out: Tensor, bias: Tensor | None) -> None:
    """One ``torch.bmm``, the bias added after it (as ``addmm`` adds it after the product)."""
    torch.bmm(a, b, out=out)
    if bias is not None:
        out.add_(bias)


def _by_strided(a: Tensor, b: Tensor, out: Tensor, bias: Tensor | None) -> None:
    """One ``mm`` / ``addmm`` per seed on the strided slices, into the strided out."""
    for k in range(a.shape[0]):
        if bias is None:
            torch.mm(a[k], b[k], out=out[k])
        else:
            torch.addmm(bias[k, 0], a[k], b[k], out=out[k])


def _by_copy(a: Tensor, b: Tensor, out: Tensor, bias: Tensor | None) -> None:
    """The single agent's call itself per seed: contiguous operands, a fresh result copied in
    (always exact)."""
    for k in range(a.shape[0]):
        ak, bk = _canonical(a[k]), _canonical(b[k])
        out[k].copy_(torch.mm(ak, bk) if bias is None else torch.addmm(bias[k, 0], ak, bk))


_WAY_FUNCS = {"bmm": _by_bmm, "strided": _by_strided, "copy": _by_copy}
_WAYS: dict[tuple, str] = {}  # a call's operand layouts (_layout) -> a key of _WAY_FUNCS
_PROBES = 3  # random draws a way must reproduce bit for bit
_ALIGN = 64  # bytes: BLAS kernels may round differently for operands that start elsewhere
_TIMINGS = 5  # calls timed per exact way (the fastest median wins)


def _layout(t: Tensor) -> tuple:
    """What of a tensor may change a product's kernel: shape, strides, dtype, alignment."""
    return tuple(t.shape), t.stride(), t.dtype, t.data_ptr() % _ALIGN


def _same_bits(x: Tensor, y: Tensor) -> bool:
    """Equal bit for bit (``torch.equal`` takes -0.0 for 0.0)."""
    return torch.equal(x.contiguous().view(torch.int32), y.contiguous().view(torch.int32))


def _canonical(t: Tensor) -> Tensor:
    """A 2-D slice as the single agent holds it: contiguous in its orientation (row-major, or
    the transpose of a contiguous tensor where the slice is column-major)."""
    if t.stride(-1) == 1:
        return t.contiguous()
    return t.transpose(-1, -2).contiguous().transpose(-1, -2)


def _product_way(a: Tensor, b: Tensor, out: Tensor, bias: Tensor | None) -> str:
    """Which way :func:`_bmm` computes a call of these shapes and strides, decided once per
    process: every way of :data:`_WAY_FUNCS` runs on :data:`_PROBES` random draws in tensors
    of the same shapes, strides, dtype and alignment (and the same torch thread count) and is
    compared bit for bit with ``_by_copy`` (the single agent's operands and call); of the exact
    ones, the fastest. BLAS may take another kernel for a batched call, a wider leading
    dimension, an output stride or another alignment (seen on an AVX2 CPU for products with
    1 or 6 columns; on an AVX-512 one only below ATen's size for BLAS in ``bmm``), so this is
    measured, not assumed."""
    key = (
        *(_layout(t) for t in (a, b, out)), None if bias is None else _layout(bias),
        torch.get_num_threads(),
    )  # fmt: skip
    way = _WAYS.get(key)
    if way is not None:
        return way
    gen = torch.Generator().manual_seed(len(_WAYS))

    def like(t: Tensor) -> Tensor:
        """Random values in a tensor of ``t``'s shape, strides, dtype and alignment."""
        span = 1 + sum((n - 1) * st for n, st in zip(t.shape, t.stride(), strict=True))
        lead = (t.data_ptr() % _ALIGN) // t.element_size()
        base = torch.empty(span + _ALIGN // t.element_size(), dtype=t.dtype)
        skip = (lead - (base.data_ptr() % _ALIGN) // t.element_size()) % (
            _ALIGN // t.element_size()
        )
        view = base.as_strided(t.shape, t.stride(), skip)
        return view.copy_(torch.randn(t.shape, generator=gen, dtype=t.dtype))

    exact = {"bmm": True, "strided": True}
    probes = []
    for _ in range(_PROBES):
        pa, pb, po = like(a), like(b), like(out)
        pbias = None if bias is None else like(bias)
        ref = torch.empty_strided(out.shape, out.stride(), dtype=out.dtype)
        _by_copy(pa, pb, ref, pbias)
        for name in exact:
            if exact[name]:
                _WAY_FUNCS[name](pa, pb, po, pbias)
                exact[name] = _same_bits(po, ref)
        probes.append((pa, pb, po, pbias))
    seconds = {}
    for name in [n for n, ok in exact.items() if ok] + ["copy"]:
        times = []
        for i in range(_TIMINGS):
            began = time.perf_counter()
            _WAY_FUNCS[name](*probes[i % _PROBES])
            times.append(time.perf_counter() - began)
        seconds[name] = sorted(times)[_TIMINGS // 2]
    way = min(seconds, key=seconds.__getitem__)
    _WAYS[key] = way
    return way


def _batch_sum(d: Tensor) -> Tensor:
    """Sum over the batch of ``d`` (n, S, k) -> (S, k), per seed in the order the single
    agent's ``torch.sum(d_k, 0)`` of a contiguous (n, k) tensor adds (so the same bits): a
    column-vectorised reduction when ``k`` fills whole vectors, else per seed contiguous."""
    if d.shape[2] % _VECTOR == 0:
        return d.sum(0)
    return d.transpose(0, 1).contiguous().sum(1)


def _per_seed(d: Tensor) -> Tensor:
    """(n, S) -> (S, n) contiguous: each seed's batch as the single agent's (n,) vector."""
    return d.t().contiguous()


class _Block:
    """``Linear -> [BatchNorm1d] -> ReLU`` of S networks: views of the stacked buffers.

    ``w`` (S, out, in), ``b`` (S, out); with batch norm ``g``/``beta`` (S, out) (parameters,
    strided views of the seed-major buffer) and ``mean``/``var`` (S, out) contiguous running
    statistics. ``gw``, ``gb``, ``gg``, ``gbeta``: the gradient views.
    """

    def __init__(
        self,
        p: dict[str, Tensor],
        grad: dict[str, Tensor],
        stats: tuple[Tensor, Tensor] | None,
        bn: nn.BatchNorm1d | None,
        kernels: Kernels,
    ) -> None:
        self.w, self.b = p["w"], p["b"]
        self.gw, self.gb = grad["w"], grad["b"]
        self.wt = self.w.transpose(1, 2)
        self.b3 = self.b.unsqueeze(1)
        self.s, self.out = self.w.shape[0], self.w.shape[1]
        self.bn = bn is not None
        self._bn_forward = kernels.batch_norm
        self._bn_backward = kernels.batch_norm_backward
        self._relu_backward = kernels.relu_backward
        if bn is not None:
            if not (bn.affine and bn.track_running_stats and bn.momentum is not None):
                raise TypeError(f"expected an affine BatchNorm1d with running stats, got {bn}")
            self.g, self.beta = p["g"], p["beta"]
            self.gg, self.gbeta = grad["g"], grad["beta"]
            assert stats is not None
            self.mean, self.var = stats[0].view(-1), stats[1].view(-1)
            self.momentum, self.eps = float(bn.momentum), float(bn.eps)
            self.refresh()

    def refresh(self) -> None:
        """Contiguous copies of gamma and beta for the batch-norm kernel (after a step)."""
        if self.bn:
            self.g_flat = self.g.reshape(-1).contiguous()
            self.beta_flat = self.beta.reshape(-1).contiguous()

    def forward(self, x: Tensor, train: bool) -> tuple[Tensor, tuple]:
        """(n, S, in) -> (n, S, out) relu output and what the backward pass needs."""
        n = x.shape[0]
        z = torch.empty(n, self.s, self.out)
        _bmm(x.transpose(0, 1), self.wt, z.transpose(0, 1), self.b3)
        if not self.bn:
            a = z.relu_()
            return a, (x, a, None, None, None)
        z2 = z.view(n, -1)
        h, mu, invstd = self._bn_forward(
            z2, self.g_flat, self.beta_flat, self.mean, self.var, train, self.momentum, self.eps
        )
        a = h.relu_().view(n, self.s, self.out)
        return a, (x, a, z2, mu, invstd)

    def backward(
        self,
        da: Tensor,
        cache: tuple,
        train: bool,
        need_dx: bool,
        split: int | None = None,
        first: bool = True,
    ) -> Any:
        """Gradient w.r.t. the block's input (n, S, in); in train mode also writes the
        parameter gradients. ``split``: return the input gradient as two parts (views of columns
        ``:split`` and ``split:``), for the critic's concatenation; with ``first=False`` the
        first part is None."""
        x, a, z2, mu, invstd = cache
        n = a.shape[0]
        dz = self._relu_backward(da, a, 0)
        if self.bn:
            dz2 = dz.reshape(n, -1)
            if train and self.out % _BN_VECTOR:
                dz2 = self._bn_backward_per_seed(dz, z2, mu, invstd)
            elif train:
                dz2, dg, dbeta = self._bn_backward(
                    dz2, z2, self.g_flat, self.mean, self.var, mu, invstd, True, self.eps,
                    _GRAD_MASK,
                )  # fmt: skip
                self.gg.copy_(dg.view(self.s, -1))
                self.gbeta.copy_(dbeta.view(self.s, -1))
            else:
                dz2 = self._bn_backward(
                    dz2, z2, self.g_flat, self.mean, self.var, None, None, False, self.eps,
                    _INPUT_MASK,
                )[0]  # fmt: skip
            dz = dz2.view(n, self.s, -1)
        dzt = dz.transpose(0, 1)  # (S, n, out)
        if train:  # dW = dz^T x, db = sum dz (per seed, the single agent's mm and sum)
            _bmm(dzt.transpose(1, 2), x.transpose(0, 1), self.gw)
            self.gb.copy_(_batch_sum(dz))
        if not need_dx:
            return None
        dx = torch.empty(n, self.s, self.w.shape[2])
        _bmm(dzt, self.w, dx.transpose(0, 1))
        if split is None:
            return dx
        # the whole product, then its halves (views), as the single agent slices its dh: a
        # product with half the columns may take another BLAS kernel (other bits)
        return (dx[:, :, :split] if first else None), dx[:, :, split:]

    def _bn_backward_per_seed(self, dz: Tensor, z2: Tensor, mu: Tensor, invstd: Tensor) -> Tensor:
        """Train-mode batch-norm backward one seed at a time on contiguous (n, out) slices:
        with ``out`` not a multiple of the kernel's vector width the wide call would put the
        last channels of a seed in vector lanes, where the single agent's call has them in the
        scalar tail (different rounding). Used only for such widths."""
        n, out = dz.shape[0], self.out
        z3 = z2.view(n, self.s, out)
        mu2, inv2 = mu.view(self.s, out), invstd.view(self.s, out)
        g2 = self.g_flat.view(self.s, out)
        mean2, var2 = self.mean.view(self.s, out), self.var.view(self.s, out)
        dx = torch.empty(n, self.s, out)
        for k in range(self.s):
            dzk, dg, dbeta = self._bn_backward(
                dz[:, k].contiguous(), z3[:, k].contiguous(), g2[k], mean2[k], var2[k],
                mu2[k].contiguous(), inv2[k].contiguous(), True, self.eps, _GRAD_MASK,
            )  # fmt: skip
            dx[:, k] = dzk
            self.gg[k].copy_(dg)
            self.gbeta[k].copy_(dbeta)
        return dx.view(n, -1)


class _Net:
    """Names, shapes, blocks and batch-norm layers of one network type (actor or critic)."""

    def __init__(self, module: nn.Module, dense: list[str], out: str) -> None:
        self.names = [n for n, _ in module.named_parameters()]
        self.layout = FlatLayout([p.shape for p in module.parameters()])
        self.index = {n: i for i, n in enumerate(self.names)}
        self.dense = dense  # prefixes of the Linear -> [BN] -> ReLU blocks, in order
        self.out = out
        mods = dict(module.named_modules())
        self.bns = [
            f"{d}.1" if isinstance(mods.get(f"{d}.1"), nn.BatchNorm1d) else None for d in dense
        ]
        self.bn_modules = {d: mods[d] for d in self.bns if d is not None}
        self.buffers = [n for n, _ in module.named_buffers()]


def _actor_net(actor: Actor) -> _Net:
    return _Net(actor, [f"body.{i}" for i in range(len(actor.body))], "out")


def _critic_net(critic: Critic) -> _Net:
    dense = ["state_branch", "action_branch", *(f"body.{i}" for i in range(len(critic.body)))]
    return _Net(critic, dense, "out")


class StackedDDPG:
    """S DDPG agents of one config as stacked tensors; :meth:`update` trains all of them.

    Args:
        cfg: the agents' hyper-parameters (all S share them).
        n: the number of agents S.
        kernels: as for :class:`~mddpg.agent.ddpg.DDPG` (default
            :func:`~mddpg.agent.kernels.default_kernels`).

    Build it with :meth:`from_agents` (the usual way) or fill it with :meth:`load_agents` /
    :meth:`load_state_dicts`. Seed ``k`` is row ``k`` of every stacked tensor.
    """

    def __init__(self, cfg: DDPGConfig, n: int, kernels: Kernels | None = None) -> None:
        if n < 1:
            raise ValueError(f"StackedDDPG needs n >= 1 agents, got {n}")
        self.cfg, self.n = cfg, int(n)
        self.kernels = kernels = kernels or default_kernels()
        if cfg.num_threads is not None:
            torch.set_num_threads(cfg.num_threads)
        template_actor, template_critic = Actor(cfg.net).eval(), Critic(cfg.net).eval()
        self._actor_template, self._critic_template = template_actor, template_critic
        self.nets = {"actor": _actor_net(template_actor), "critic": _critic_net(template_critic)}
        a_num, c_num = self.nets["actor"].layout.numel, self.nets["critic"].layout.numel
        s = self.n
        self.online, self.target = torch.zeros(s, a_num + c_num), torch.zeros(s, a_num + c_num)
        self.flat = {
            "actor": (self.online[:, :a_num], self.target[:, :a_num]),
            "critic": (self.online[:, a_num:], self.target[:, a_num:]),
        }
        self.grad = {"actor": torch.zeros(s, a_num), "critic": torch.zeros(s, c_num)}
        self.exp_avg = {"actor": torch.zeros(s, a_num), "critic": torch.zeros(s, c_num)}
        self.exp_avg_sq = {"actor": torch.zeros(s, a_num), "critic": torch.zeros(s, c_num)}
        self.steps = {"actor": torch.zeros(s), "critic": torch.zeros(s)}
        # running statistics: one (S, C) block per batch-norm layer, actor then critic
        widths = [
            (net, bn, self.nets[net].bn_modules[bn].num_features)
            for net in ("actor", "critic")
            for bn in self.nets[net].bns
            if bn is not None
        ]
        total = sum(c for _, _, c in widths)
        self.stats_online, self.stats_target = (
            torch.zeros(2 * s * total),
            torch.zeros(2 * s * total),
        )
        self.counts = torch.zeros(s, len(widths), dtype=torch.int64)
        self.count_target = torch.zeros(s, len(widths), dtype=torch.int64)
        self._stats: dict[tuple[str, str], dict[str, tuple[Tensor, Tensor]]] = {}
        pos = 0
        for net, bn, c in widths:
            views = {}
            for which, buf in (("online", self.stats_online), ("target", self.stats_target)):
                mean = buf[pos : pos + s * c].view(s, c)
                var = buf[pos + s * c : pos + 2 * s * c].view(s, c)
                views[which] = (mean, var)
            self._stats[(net, bn)] = views
            pos += 2 * s * c
        for views in self._stats.values():
            for _, var in views.values():
                var.fill_(1.0)
        self.n_updates = np.zeros(s, dtype=np.int64)
        self.lr = {"actor": float(cfg.actor_lr), "critic": float(cfg.critic_lr)}
        self.betas = {"actor": (0.9, 0.999), "critic": (0.9, 0.999)}
        self.eps = {"actor": 1e-8, "critic": 1e-8}
        self.action_bound = float(cfg.net.action_bound)
        self._build_passes()
        self._all = list(range(s))
        self._units_all = self._units(self._all)

    # ------------------------------------------------------------------ structure
    def _block_tensors(self, net: str, prefix: str, which: str) -> tuple[dict, dict]:
        info = self.nets[net]
        flat = self.flat[net][0 if which == "online" else 1]
        views = _stacked_views(flat, info.layout)
        grads = _stacked_views(self.grad[net], info.layout)

        def pick(src: list[Tensor], name: str) -> Tensor:
            return src[info.index[name]]

        p = {"w": pick(views, f"{prefix}.0.weight"), "b": pick(views, f"{prefix}.0.bias")}
        g = {"w": pick(grads, f"{prefix}.0.weight"), "b": pick(grads, f"{prefix}.0.bias")}
        if f"{prefix}.1.weight" in info.index:
            p.update(g=pick(views, f"{prefix}.1.weight"), beta=pick(views, f"{prefix}.1.bias"))
            g.update(g=pick(grads, f"{prefix}.1.weight"), beta=pick(grads, f"{prefix}.1.bias"))
        return p, g

    def _pass_types(self) -> tuple[type, type, type]:
        """The block, actor and critic pass classes (a subclass may bring its own layout)."""
        return _Block, _StackedActor, _StackedCritic

    def _make_blocks(self, net: str, which: str) -> list[Any]:
        block = self._pass_types()[0]
        info = self.nets[net]
        blocks = []
        for prefix, bn in zip(info.dense, info.bns, strict=True):
            p, g = self._block_tensors(net, prefix, which)
            stats = None if bn is None else self._stats[(net, bn)][which]
            module = None if bn is None else info.bn_modules[bn]
            blocks.append(block(p, g, stats, module, self.kernels))
        return blocks

    def _out(self, net: str, which: str) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        info = self.nets[net]
        flat = self.flat[net][0 if which == "online" else 1]
        views = _stacked_views(flat, info.layout)
        grads = _stacked_views(self.grad[net], info.layout)
        i, j = info.index[f"{info.out}.weight"], info.index[f"{info.out}.bias"]
        return views[i], views[j], grads[i], grads[j]

    def _build_passes(self) -> None:
        _, actor, critic = self._pass_types()
        self._passes = {}
        for which in ("online", "target"):
            for net, cls in (("actor", actor), ("critic", critic)):
                blocks = self._make_blocks(net, which)
                self._passes[(net, which)] = cls(blocks, *self._out(net, which), self)

    def _units(self, rows: Sequence[int]) -> dict[str, Any]:
        """The per-row layout segments Adam and the soft update run on, for ``rows``."""
        units: dict[str, Any] = {}
        for net in ("actor", "critic"):
            layout = self.nets[net].layout
            online, target = self.flat[net]
            per_row = len(layout.segments)
            units[net] = (
                _row_segments(online, layout, rows),
                _row_segments(self.grad[net], layout, rows),
                _row_segments(self.exp_avg[net], layout, rows),
                _row_segments(self.exp_avg_sq[net], layout, rows),
                [self.steps[net][r] for r in rows for _ in range(per_row)],
            )
            units[f"{net}_soft"] = (
                _row_segments(target, layout, rows),
                _row_segments(online, layout, rows),
            )
        units["rows"] = list(rows)
        return units

    # ------------------------------------------------------------------ loading and export
    @classmethod
    def from_agents(cls, agents: Sequence[DDPG], kernels: Kernels | None = None) -> StackedDDPG:
        """A stacked copy of ``agents`` (their configs must be equal)."""
        stacked = cls(agents[0].cfg, len(agents), kernels or agents[0].kernels)
        stacked.load_agents(agents)
        return stacked

    def load_agents(self, agents: Sequence[DDPG]) -> None:
        """Copy the S agents' networks, targets, Adam states and update counts in."""
        self.load_state_dicts([a.state_dict() for a in agents])

    def load_state_dicts(self, states: Sequence[dict[str, Any]]) -> None:
        """Fill from S :meth:`DDPG.state_dict` dicts (row ``k`` from ``states[k]``).

        Raises ``ValueError`` when the count, a config, an optimiser's hyper-parameters or its
        step counts (one per network, as the single agent keeps them) do not fit.
        """
        if len(states) != self.n:
            raise ValueError(f"{len(states)} state dicts for {self.n} stacked agents")
        ref = states[0]["config"]
        for k, st in enumerate(states):
            if st["config"]["net"] != ref["net"]:
                raise ValueError(f"agent {k}: network config {st['config']['net']} != agent 0's")
        hyper: dict[str, tuple] = {}
        for k, st in enumerate(states):
            for net in ("actor", "critic"):
                self._load_net(k, net, st)
                group = st[f"{net}_opt"]["param_groups"][0]
                h = (float(group["lr"]), tuple(map(float, group["betas"])), float(group["eps"]))
                if hyper.setdefault(net, h) != h:
                    raise ValueError(f"agent {k}: {net}_opt hyper-parameters {h} != agent 0's")
            self.n_updates[k] = int(st["n_updates"])
        for net in ("actor", "critic"):
            self.lr[net], self.betas[net], self.eps[net] = hyper[net]  # type: ignore[assignment]
        bounds = {float(st["actor"]["action_bound"]) for st in states}
        if len(bounds) != 1:
            raise ValueError(f"agents with different action bounds {sorted(bounds)}")
        self.action_bound = bounds.pop()
        for p in self._passes.values():
            p.refresh()

    def _load_net(self, k: int, net: str, st: dict[str, Any]) -> None:
        info = self.nets[net]
        for which, key in (("online", net), ("target", f"{net}_target")):
            flat = self.flat[net][0 if which == "online" else 1]
            row = info.layout.views(flat[k])
            for name, view in zip(info.names, row, strict=True):
                view.copy_(st[key][name])
            for bn in info.bns:
                if bn is None:
                    continue
                mean, var = self._stats[(net, bn)][which]
                mean[k].copy_(st[key][f"{bn}.running_mean"])
                var[k].copy_(st[key][f"{bn}.running_var"])
                col = self._bn_column(net, bn)
                counts = self.counts if which == "online" else self.count_target
                counts[k, col] = int(st[key][f"{bn}.num_batches_tracked"])
        opt = st[f"{net}_opt"]["state"]
        if len(opt) == 0:
            self.steps[net][k] = 0.0
            self.exp_avg[net][k].zero_()
            self.exp_avg_sq[net][k].zero_()
            return
        steps = {float(s["step"]) for s in opt.values()}
        if len(steps) != 1 or len(opt) != len(info.names):
            raise ValueError(
                f"agent {k}: {net}_opt: step counts {sorted(steps)} over {len(opt)} of "
                f"{len(info.names)} parameters; allowed: one step count for all"
            )
        self.steps[net][k] = steps.pop()
        avg, sq = (
            info.layout.views(self.exp_avg[net][k]),
            info.layout.views(self.exp_avg_sq[net][k]),
        )
        for i in range(len(info.names)):
            avg[i].copy_(opt[i]["exp_avg"])
            sq[i].copy_(opt[i]["exp_avg_sq"])

    def _bn_column(self, net: str, bn: str) -> int:
        return list(self._stats).index((net, bn))

    def state_dicts(self, templates: Sequence[DDPG]) -> list[dict[str, Any]]:
        """S :meth:`DDPG.state_dict` dicts of the current state; ``templates`` are S agents of
        the same config whose state dicts give the layout (names, Adam groups, config)."""
        if len(templates) != self.n:
            raise ValueError(f"{len(templates)} templates for {self.n} stacked agents")
        return [self._state_dict(k, a.state_dict()) for k, a in enumerate(templates)]

    def _state_dict(self, k: int, st: dict[str, Any]) -> dict[str, Any]:
        for net in ("actor", "critic"):
            info = self.nets[net]
            for which, key in (("online", net), ("target", f"{net}_target")):
                flat = self.flat[net][0 if which == "online" else 1]
                for name, view in zip(info.names, info.layout.views(flat[k]), strict=True):
                    st[key][name] = view.clone()
                for bn in info.bns:
                    if bn is None:
                        continue
                    mean, var = self._stats[(net, bn)][which]
                    st[key][f"{bn}.running_mean"] = mean[k].clone()
                    st[key][f"{bn}.running_var"] = var[k].clone()
                    counts = self.counts if which == "online" else self.count_target
                    st[key][f"{bn}.num_batches_tracked"] = counts[
                        k, self._bn_column(net, bn)
                    ].clone()
            opt = st[f"{net}_opt"]
            step = float(self.steps[net][k])
            opt["param_groups"][0]["lr"] = self.lr[net]
            if step == 0.0:
                opt["state"] = {}
                continue
            avg = info.layout.views(self.exp_avg[net][k])
            sq = info.layout.views(self.exp_avg_sq[net][k])
            opt["state"] = {
                i: {
                    "step": torch.tensor(step),
                    "exp_avg": avg[i].clone(),
                    "exp_avg_sq": sq[i].clone(),
                }
                for i in range(len(info.names))
            }
        st["n_updates"] = int(self.n_updates[k])
        return st

    def export(self, agents: Sequence[DDPG]) -> None:
        """Load the current state into the S ordinary agents (networks, targets, Adam)."""
        for agent, st in zip(agents, self.state_dicts(agents), strict=True):
            agent.load_state_dict(st)

    @torch.no_grad()
    def export_actors(self, agents: Sequence[DDPG]) -> None:
        """Copy only the online actors (parameters and batch-norm statistics) into ``agents``,
        in place (what acting and parameter noise read between update rounds)."""
        info = self.nets["actor"]
        online = self.flat["actor"][0]
        for k, agent in enumerate(agents):
            params = dict(agent.actor.named_parameters())
            for name, view in zip(info.names, info.layout.views(online[k]), strict=True):
                params[name].copy_(view)
            buffers = dict(agent.actor.named_buffers())
            for bn in info.bns:
                if bn is None:
                    continue
                mean, var = self._stats[("actor", bn)]["online"]
                buffers[f"{bn}.running_mean"].copy_(mean[k])
                buffers[f"{bn}.running_var"].copy_(var[k])
                buffers[f"{bn}.num_batches_tracked"].copy_(
                    self.counts[k, self._bn_column("actor", bn)]
                )

    # ------------------------------------------------------------------ the update
    def update(self, batch: StackedBatch, active: np.ndarray | None = None) -> np.ndarray:
        """One update of every agent (``active``: a boolean (S,) mask; the others are left
        exactly as they were, their rows of ``batch`` are ignored). Returns (S, 3) float64
        ``critic_loss, actor_loss, q_mean`` per agent (NaN where inactive), as
        :meth:`DDPG.update` returns them."""
        rows = self._all if active is None or bool(np.all(active)) else np.flatnonzero(active)
        if len(rows) == 0:
            return np.full((self.n, 3), math.nan)
        if len(rows) == self.n:
            with torch.inference_mode():
                out = self._update(batch, self._units_all)
            self.n_updates += 1
            return out.double().numpy()
        # some agents skip this update: run all, then restore what the skipped rows changed
        # outside their Adam and soft-update units (the online running statistics)
        keep = np.setdiff1d(np.arange(self.n), rows)
        saved = [(m[keep].clone(), v[keep].clone()) for m, v in self._online_stats()]
        with torch.inference_mode():
            out = self._update(batch, self._units(list(rows)), rows=list(rows))
        for (m, v), (m0, v0) in zip(self._online_stats(), saved, strict=True):
            m[keep], v[keep] = m0, v0
        self.n_updates[rows] += 1
        result = out.double().numpy()
        result[keep] = math.nan
        return result

    def _online_stats(self) -> list[tuple[Tensor, Tensor]]:
        return [views["online"] for views in self._stats.values()]

    # layout hooks of _update: activations (n, S, features) here; a subclass may hold another
    _Q_AXIS = -1  # the axis of Q's single output column

    def _batch_tensors(self, batch: StackedBatch) -> tuple[Tensor, ...]:
        """obs, action, reward, next_obs, terminated as the passes take them."""
        return tuple(
            torch.from_numpy(np.ascontiguousarray(getattr(batch, f), np.float32))
            for f in BATCH_FIELDS
        )

    def _seed_rows(self, t: Tensor) -> Tensor:
        """A per-sample quantity, (n, S) here, as (S, n) rows (each seed's batch contiguous)."""
        return _per_seed(t)

    def _sum_squares(self, td: Tensor) -> Tensor:
        """(S,) sums of squares of each seed's TD errors, as DDPG.update adds them (a dot)."""
        return torch.stack([torch.dot(r, r) for r in self._seed_rows(td)])

    def _update(self, batch: StackedBatch, units: dict[str, Any], rows: list[int] | None = None):
        cfg = self.cfg
        actor, critic = self._passes[("actor", "online")], self._passes[("critic", "online")]
        actor_t, critic_t = self._passes[("actor", "target")], self._passes[("critic", "target")]
        obs, action, reward, next_obs, term = self._batch_tensors(batch)
        n, qa = batch.obs.shape[0], self._Q_AXIS

        # Eq. 4: y = r + gamma (1 - terminated) Q'(s', pi'(s')), targets with running statistics
        a_next = actor_t.forward(next_obs, train=False)[0]
        q_next = critic_t.forward(next_obs, a_next, train=False)[0].squeeze(qa)
        y = reward + cfg.gamma * (1.0 - term) * q_next

        # critic regression onto y, batch statistics (per seed)
        q, cache = critic.forward(obs, action, train=True)
        q = q.squeeze(qa)
        td = q - y
        critic_loss = self._sum_squares(td) / n  # as DDPG.update
        critic.backward((td * (2.0 / n)).unsqueeze(qa), cache)
        if cfg.critic_l2 > 0.0:
            for g, w in zip(critic.weight_grads, critic.weights, strict=True):
                g.add_(w * cfg.critic_l2)
        self._adam("critic", units)
        critic.refresh()

        # Eq. 5: actor in train mode, the updated critic with its running statistics
        pi, actor_cache = actor.forward(obs, train=True)
        q_pi, cache = critic.forward(obs, pi, train=False)
        actor_loss = -self._seed_rows(q_pi.squeeze(qa)).mean(1)
        actor.backward(critic.action_grad(-1.0 / n, cache), actor_cache)
        self._adam("actor", units)
        actor.refresh()
        self._after_steps(units, rows)
        return torch.stack((critic_loss, actor_loss, self._seed_rows(q).mean(1)), dim=1)

    def _after_steps(self, units: dict[str, Any], rows: list[int] | None) -> None:
        """After both Adam steps: the batch-norm counts, the soft update, the running
        statistics into the targets (``rows``: the updated agents, None for all)."""
        cfg = self.cfg
        if rows is None:
            self.counts.add_(1)
        else:
            self.counts[rows] += 1

        # soft update, then the running statistics into the targets
        for net in ("actor", "critic"):
            targets, onlines = units[f"{net}_soft"]
            torch._foreach_lerp_(targets, onlines, cfg.tau)
        if rows is None:
            self.stats_target.copy_(self.stats_online)
            self.count_target.copy_(self.counts)
        else:
            for views in self._stats.values():
                (m, v), (mt, vt) = views["online"], views["target"]
                mt[rows], vt[rows] = m[rows], v[rows]
            self.count_target[rows] = self.counts[rows]
        for p in (self._passes[("actor", "target")], self._passes[("critic", "target")]):
            p.refresh()

    def _adam(self, net: str, units: dict[str, Any]) -> None:
        params, grads, avgs, sqs, steps = units[net]
        rows = units["rows"]
        if len(rows) == self.n:
            self.steps[net].add_(1)
        else:
            self.steps[net][rows] += 1
        beta1, beta2 = self.betas[net]
        lr, eps = self.lr[net], self.eps[net]
        if self.kernels.fused_adam and has_fused_adam():
            torch._fused_adam_(
                params, grads, avgs, sqs, [], steps, amsgrad=False, lr=lr, beta1=beta1,
                beta2=beta2, weight_decay=0.0, eps=eps, maximize=False, grad_scale=None,
                found_inf=None,
            )  # fmt: skip
            return
        per_row = len(params) // len(rows)
        for i, r in enumerate(rows):
            sl = slice(i * per_row, (i + 1) * per_row)
            public_adam_step(
                params[sl], grads[sl], avgs[sl], sqs[sl], float(self.steps[net][r]), lr, beta1,
                beta2, eps,
            )  # fmt: skip


class _StackedActor:
    """pi(s) of S actors: (n, S, obs_dim) -> (n, S, act_dim), forward and backward by hand."""

    def __init__(
        self, blocks: list[_Block], w: Tensor, b: Tensor, gw: Tensor, gb: Tensor, owner: Any
    ) -> None:
        self.blocks, self.w_out, self.b_out, self.gw_out, self.gb_out = blocks, w, b, gw, gb
        self.wt_out, self.b3 = w.transpose(1, 2), b.unsqueeze(1)
        self.owner = owner
        self._tanh_backward = owner.kernels.tanh_backward

    def refresh(self) -> None:
        for blk in self.blocks:
            blk.refresh()

    def forward(self, obs: Tensor, train: bool) -> tuple[Tensor, tuple]:
        h, caches = obs, []
        for blk in self.blocks:
            h, c = blk.forward(h, train)
            caches.append(c)
        n, s = h.shape[0], h.shape[1]
        u = torch.empty(n, s, self.w_out.shape[1])
        _bmm(h.transpose(0, 1), self.wt_out, u.transpose(0, 1), self.b3)
        t = torch.tanh(u)
        return self.owner.action_bound * t, (h, t, caches)

    def backward(self, dpi: Tensor, cache: tuple) -> None:
        h, t, caches = cache
        du = self._tanh_backward(dpi * self.owner.action_bound, t)
        dut = du.transpose(0, 1)
        _bmm(dut.transpose(1, 2), h.transpose(0, 1), self.gw_out)
        self.gb_out.copy_(_batch_sum(du))
        da = torch.empty(h.shape)
        _bmm(dut, self.w_out, da.transpose(0, 1))
        for i in range(len(self.blocks) - 1, -1, -1):
            da = self.blocks[i].backward(da, caches[i], True, need_dx=i > 0)


class _StackedCritic:
    """Q(s, a) of S critics: (n, S, obs_dim), (n, S, act_dim) -> (n, S, 1), by hand."""

    def __init__(
        self, blocks: list[_Block], w: Tensor, b: Tensor, gw: Tensor, gb: Tensor, owner: Any
    ) -> None:
        self.state, self.action, *self.body = blocks
        self.blocks = blocks
        self.split = self.state.out
        self.w_out, self.b_out, self.gw_out, self.gb_out = w, b, gw, gb
        self.wt_out, self.b3 = w.transpose(1, 2), b.unsqueeze(1)
        self.weights = [blk.w for blk in blocks] + [w]
        self.weight_grads = [blk.gw for blk in blocks] + [gw]

    def refresh(self) -> None:
        for blk in self.blocks:
            blk.refresh()

    def forward(self, obs: Tensor, action: Tensor, train: bool) -> tuple[Tensor, tuple]:
        hs, cs = self.state.forward(obs, train)
        ha, ca = self.action.forward(action, train)
        h = torch.cat((hs, ha), dim=2)
        caches = [cs, ca]
        for blk in self.body:
            h, c = blk.forward(h, train)
            caches.append(c)
        n, s = h.shape[0], h.shape[1]
        q = torch.empty(n, s, 1)
        _bmm(h.transpose(0, 1), self.wt_out, q.transpose(0, 1), self.b3)
        return q, (h, caches)

    def backward(self, dq: Tensor, cache: tuple) -> None:
        """Train mode: parameter gradients for ``dq`` = d loss / d Q, (n, S, 1)."""
        h, caches = cache
        dq_rows = dq.permute(1, 2, 0).contiguous()  # (S, 1, n): the single agent's dq^T
        _bmm(dq_rows, h.transpose(0, 1), self.gw_out)
        self.gb_out.copy_(dq_rows.sum(2))
        dh = torch.empty(h.shape)
        _bmm(dq.transpose(0, 1), self.w_out, dh.transpose(0, 1))
        ds, da = self._body_backward(dh, caches, True)
        self.state.backward(ds, caches[0], True, need_dx=False)
        self.action.backward(da, caches[1], True, need_dx=False)

    def action_grad(self, dq: float, cache: tuple) -> Tensor:
        """Eval mode: d loss / d action for d loss / d Q = ``dq`` in every row; (n, S, act)."""
        _, caches = cache
        dh = (self.w_out * dq).transpose(0, 1)  # (1, S, hidden), broadcast over the batch
        _, da = self._body_backward(dh, caches, False, state=False)
        return self.action.backward(da, caches[1], False, need_dx=True)

    def _body_backward(
        self, dh: Tensor, caches: list[tuple], train: bool, state: bool = True
    ) -> tuple[Tensor | None, Tensor]:
        """Back through the layers after the concatenation; the gradients of the state and
        the action branch outputs (the state's not computed with ``state=False``)."""
        if not self.body:  # no hidden layers after the concatenation
            return dh[:, :, : self.split].contiguous(), dh[:, :, self.split :].contiguous()
        for i in range(len(self.body) - 1, 0, -1):
            dh = self.body[i].backward(dh, caches[i + 2], train, need_dx=True)
        return self.body[0].backward(
            dh, caches[2], train, need_dx=True, split=self.split, first=state
        )
