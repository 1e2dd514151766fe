"""Parameters, gradients and optimiser state packed into flat buffers (one op instead of a loop).

The soft target update and the Adam steps are elementwise, so running them once on a flat buffer
instead of once per tensor gives the same numbers *provided every element takes the same code
path*. PyTorch's CPU kernels (``lerp_``, the fused Adam kernel) run a vectorised loop over the
first ``n - n % k`` elements of each (contiguous) tensor and a scalar loop over the rest
(``k`` = the SIMD width, or twice it), and the two loops may round differently (FMA in one, not
in the other). :class:`FlatLayout` therefore packs tensors so that each one keeps its own
vector/tail split: tensors are stored back to back while their sizes are multiples of
:data:`UNIT` (64 elements, a multiple of every ``k`` in use); a tensor of any other size closes a
*segment*, and the next tensor starts a new segment at the next multiple of ``UNIT``. An
elementwise op over the segments (one segment per network for the default sizes) then does
exactly what it does over the individual tensors.

Views of a flat buffer share its autograd version counter, so an in-place op on the buffer bumps
``_version`` of every parameter viewing it (what :class:`mddpg.agent.networks.FoldedPolicy`
tracks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn

from mddpg.agent.networks import is_normalisation

UNIT = 64


class FlatLayout:
    """Offsets of ``shapes`` packed into one 1-D buffer (see the module docstring).

    Attributes:
        shapes: the tensors' shapes, in order.
        offsets: start of each tensor in the buffer.
        segments: ``(start, end)`` of the runs an elementwise op can treat as one tensor.
        numel: buffer size (a multiple of ``UNIT``; gaps between segments are padding).
    """

    def __init__(self, shapes: Sequence[torch.Size | tuple[int, ...]], unit: int = UNIT) -> None:
        self.shapes = [torch.Size(s) for s in shapes]
        self.offsets: list[int] = []
        self.segments: list[tuple[int, int]] = []
        pos = start = 0
        for shape in self.shapes:
            n = math.prod(shape)
            self.offsets.append(pos)
            pos += n
            if n % unit:  # a tail: close the segment, restart aligned
                self.segments.append((start, pos))
                pos = start = -(-pos // unit) * unit
        if pos > start:
            self.segments.append((start, pos))
        self.numel = pos

    def zeros(self, dtype: torch.dtype | None = None) -> Tensor:
        return torch.zeros(self.numel, dtype=dtype)

    def views(self, flat: Tensor) -> list[Tensor]:
        """One view of ``flat`` per tensor, shaped like it."""
        self._check(flat)
        return [
            flat[o : o + math.prod(s)].view(s)
            for o, s in zip(self.offsets, self.shapes, strict=True)
        ]

    def segment_views(self, flat: Tensor) -> list[Tensor]:
        """One 1-D view of ``flat`` per segment."""
        self._check(flat)
        return [flat[a:b] for a, b in self.segments]

    def _check(self, flat: Tensor) -> None:
        if flat.ndim != 1 or flat.numel() != self.numel or not flat.is_contiguous():
            raise ValueError(f"expected a contiguous 1-D buffer of {self.numel}, got {flat.shape}")


def aliases(tensors: Sequence[Tensor], views: Sequence[Tensor]) -> bool:
    """True if each of ``tensors`` is (a detached alias of) the matching view."""
    return len(tensors) == len(views) and all(
        t.data_ptr() == v.data_ptr() and t.shape == v.shape and t.stride() == v.stride()
        for t, v in zip(tensors, views, strict=True)
    )


def flatten_parameters_(module: nn.Module, flat: Tensor, layout: FlatLayout) -> None:
    """Make ``module``'s parameters views of ``flat`` (values kept), in ``parameters()`` order.

    Replaces the ``nn.Parameter`` objects (same names, order and ``requires_grad``): do it before
    anything (an optimiser, a pass, a snapshot) holds on to them.
    """
    named = [
        (m, name, p) for m in module.modules() for name, p in m.named_parameters(recurse=False)
    ]
    params = list(module.parameters())
    if len(named) != len(params) or any(
        a is not b for (_, _, a), b in zip(named, params, strict=True)
    ):
        raise ValueError("shared or duplicated parameters cannot be flattened")
    views = layout.views(flat)
    with torch.no_grad():
        for (m, name, p), v in zip(named, views, strict=True):
            v.copy_(p)
            setattr(m, name, nn.Parameter(v, requires_grad=p.requires_grad))


def norm_buffer_slots(module: nn.Module) -> list[tuple[nn.Module, str]]:
    """``(layer, name)`` of every buffer of the normalisation layers, in module order."""
    return [
        (m, name)
        for m in module.modules()
        if is_normalisation(m)
        for name, _ in m.named_buffers(recurse=False)
    ]


def flatten_buffers_(slots: Sequence[tuple[nn.Module, str]], flats: dict[torch.dtype, Tensor]):
    """Point the buffers ``slots`` at consecutive views of ``flats[dtype]`` (values kept)."""
    pos = dict.fromkeys(flats, 0)
    for m, name in slots:
        b = m.get_buffer(name)
        n = b.numel()
        v = flats[b.dtype][pos[b.dtype] : pos[b.dtype] + n].view(b.shape)
        v.copy_(b)
        pos[b.dtype] += n
        setattr(m, name, v)  # an existing buffer's name: stays a (persistent) buffer


def buffer_sizes(slots: Sequence[tuple[nn.Module, str]]) -> dict[torch.dtype, int]:
    sizes: dict[torch.dtype, int] = {}
    for m, name in slots:
        b = m.get_buffer(name)
        sizes[b.dtype] = sizes.get(b.dtype, 0) + b.numel()
    return sizes
