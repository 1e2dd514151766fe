"""The few torch internals the hand-written update calls, and their public stand-ins.

The fast update (:mod:`mddpg.agent.backprop`) calls the ATen kernels that autograd itself runs
(``native_batch_norm``, ``native_batch_norm_backward``, ``threshold_backward``,
``tanh_backward``) and the fused Adam kernel ``torch._fused_adam_`` directly, so its numbers are
autograd's to the last bit at a third of the cost. None of these is public API: their Python
signatures may change between torch releases. Each has a stand-in here built from public API only
(``torch.nn.functional.batch_norm``, elementwise ops) with the same call
signature, so the passes bind one or the other at construction at no cost per call. The public
set gives the same losses and gradients to float32 rounding (``tests/agent/test_kernels.py``) and
steps Adam with public tensor ops (:func:`mddpg.agent.adam.public_adam_step`).

Which set is used:

* :data:`INTERNAL` on the torch versions this project is tested with (:data:`TESTED_TORCH`);
* :data:`PUBLIC` on any other version, or where an internal kernel is missing;
* the environment variable ``MDDPG_TORCH_KERNELS=internal|public`` forces one (read by
  :func:`default_kernels` whenever an agent is built without an explicit choice).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch
from torch import Tensor
from torch.nn import functional as F

TESTED_TORCH = ("2.13",)
"""``major.minor`` of the torch releases the internal kernels are tested on."""

ENV_VAR = "MDDPG_TORCH_KERNELS"


@dataclass(frozen=True)
class Kernels:
    """One implementation of each kernel, with the ATen calling conventions.

    Attributes:
        name: ``"internal"`` or ``"public"``.
        batch_norm: ``(z, weight, bias, running_mean, running_var, training, momentum, eps)
            -> (out, batch_mean, batch_invstd)``; training mode updates the running statistics
            as ``nn.BatchNorm1d`` does (unbiased variance). The last two outputs are used only in
            training mode.
        batch_norm_backward: ``(grad_out, z, weight, running_mean, running_var, batch_mean,
            batch_invstd, training, eps, mask) -> (grad_z, grad_weight, grad_bias)``; entries of
            ``mask`` that are False give ``None``.
        relu_backward: ``(grad, out, 0) -> grad * [out > 0]``.
        tanh_backward: ``(grad, t) -> grad * (1 - t^2)`` for ``t = tanh(x)``.
        direct_adam: step Adam once per flat segment (:class:`mddpg.agent.backprop.
            FusedAdam`), else through the optimiser's ``step`` (per parameter); the same numbers.
        fused_adam: step Adam with torch's fused CPU kernel ``torch._fused_adam_`` (the one
            ``torch.optim.Adam(fused=True)`` calls; internal, skipped on a torch without it),
            else with Adam's arithmetic in public tensor ops (:mod:`mddpg.agent.adam`; the
            numbers of ``torch.optim.Adam``'s default CPU path).
    """

    name: str
    batch_norm: Callable[..., tuple[Tensor, Tensor, Tensor]]
    batch_norm_backward: Callable[..., tuple[Tensor | None, Tensor | None, Tensor | None]]
    relu_backward: Callable[[Tensor, Tensor, float], Tensor]
    tanh_backward: Callable[[Tensor, Tensor], Tensor]
    direct_adam: bool = True
    fused_adam: bool = True


# ---------------------------------------------------------------------- public stand-ins
def _batch_norm(
    z: Tensor,
    weight: Tensor,
    bias: Tensor,
    running_mean: Tensor,
    running_var: Tensor,
    training: bool,
    momentum: float,
    eps: float,
) -> tuple[Tensor, Tensor, Tensor]:
    out = F.batch_norm(z, running_mean, running_var, weight, bias, training, momentum, eps)
    if not training:
        empty = z.new_empty(0)
        return out, empty, empty
    mean = z.mean(0)
    invstd = torch.rsqrt(z.var(0, unbiased=False) + eps)
    return out, mean, invstd


def _batch_norm_backward(
    grad_out: Tensor,
    z: Tensor,
    weight: Tensor,
    running_mean: Tensor,
    running_var: Tensor,
    mean: Tensor | None,
    invstd: Tensor | None,
    training: bool,
    eps: float,
    mask: Sequence[bool],
) -> tuple[Tensor | None, Tensor | None, Tensor | None]:
    if training:
        assert mean is not None and invstd is not None
        n = z.shape[0]
        xhat = (z - mean) * invstd
        dbeta = grad_out.sum(0)
        dgamma = (grad_out * xhat).sum(0)
        dz = (weight * invstd / n) * (n * grad_out - dbeta - xhat * dgamma)
    else:  # running statistics: an affine map
        invstd = torch.rsqrt(running_var + eps)
        dz = grad_out * (weight * invstd)
        dbeta = grad_out.sum(0) if mask[2] else None
        dgamma = (grad_out * (z - running_mean) * invstd).sum(0) if mask[1] else None
    return (
        dz if mask[0] else None,
        dgamma if mask[1] else None,
        dbeta if mask[2] else None,
    )


def _relu_backward(grad: Tensor, out: Tensor, threshold: float) -> Tensor:
    return torch.where(out > threshold, grad, 0.0)


def _tanh_backward(grad: Tensor, t: Tensor) -> Tensor:
    return grad * (1.0 - t * t)


PUBLIC = Kernels(
    name="public",
    batch_norm=_batch_norm,
    batch_norm_backward=_batch_norm_backward,
    relu_backward=_relu_backward,
    tanh_backward=_tanh_backward,
    fused_adam=False,
)


def _internal() -> Kernels | None:
    aten = torch.ops.aten
    try:
        return Kernels(
            name="internal",
            batch_norm=torch.native_batch_norm,
            batch_norm_backward=aten.native_batch_norm_backward.default,
            relu_backward=aten.threshold_backward.default,
            tanh_backward=aten.tanh_backward.default,
            direct_adam=hasattr(torch, "_fused_adam_"),
        )
    except (AttributeError, RuntimeError):  # an op this torch does not have
        return None


INTERNAL = _internal()
"""The ATen kernels, or None where this torch lacks one."""


def torch_is_tested(version: str = torch.__version__) -> bool:
    """True if ``version`` (e.g. ``2.13.0+cpu``) is one of :data:`TESTED_TORCH`."""
    return ".".join(version.split("+")[0].split(".")[:2]) in TESTED_TORCH


def default_kernels() -> Kernels:
    """The set an agent uses unless told otherwise (see the module docstring).

    Raises ``RuntimeError`` for an unknown ``MDDPG_TORCH_KERNELS`` value, or ``internal`` where
    this torch lacks an internal kernel.
    """
    choice = os.environ.get(ENV_VAR, "").strip().lower()
    if choice not in ("", "internal", "public"):
        raise RuntimeError(f"{ENV_VAR}={choice!r}; allowed: internal, public (or unset)")
    if choice == "public":
        return PUBLIC
    if choice == "internal":
        if INTERNAL is None:
            raise RuntimeError(f"{ENV_VAR}=internal: torch {torch.__version__} lacks a kernel")
        return INTERNAL
    return INTERNAL if INTERNAL is not None and torch_is_tested() else PUBLIC
