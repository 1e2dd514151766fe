"""Adam's state and step for one network, without ``torch.optim.Optimizer``.

Why not ``torch.optim.Adam``: torch wraps the ``Optimizer`` methods (``add_param_group``,
``state_dict``, ``zero_grad``, ...) in ``torch._disable_dynamo``, whose first call imports
``torch._dynamo``: ~1.6 s at the start of every process that builds an optimiser, longer than a
short training run's updates. :class:`Adam` holds the same state and takes the same steps:

* ``fused=True``: ``torch._fused_adam_``, the kernel ``torch.optim.Adam(fused=True)`` calls (an
  internal op: :mod:`mddpg.agent.kernels` decides whether it is used), with the same arguments,
  so the same numbers to the last bit;
* ``fused=False``: the arithmetic of ``torch.optim.Adam``'s default CPU path (single-tensor
  ``_single_tensor_adam``) written with public tensor ops, in the same order, so the same numbers
  as ``torch.optim.Adam(fused=False)`` to the last bit (``tests/agent/test_adam.py``).

It looks like a single-group ``torch.optim.Adam`` where this package touches one
(``param_groups``, ``state``, ``step``, ``zero_grad``, ``state_dict``, ``load_state_dict``), and
its state dict has ``torch.optim.Adam``'s format, so checkpoints written with either load into
the other. Only plain Adam: no weight decay, AMSGrad or maximisation.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor, nn

_FIXED = {"weight_decay": 0.0, "amsgrad": False, "maximize": False}
"""Adam options this class does not implement, with the only value it accepts in a checkpoint."""

_STATE_KEYS = ("step", "exp_avg", "exp_avg_sq")


def has_fused_adam() -> bool:
    """True if this torch has the fused Adam kernel."""
    return hasattr(torch, "_fused_adam_")


class Adam:
    """Adam (Kingma & Ba) over ``params``: one parameter group, state created at the first step.

    Args:
        params: the parameters (their ``.grad`` is read by :meth:`step`).
        lr: learning rate.
        betas: decay rates of the first and second moment estimates.
        eps: added to the denominator.
        fused: step with the fused kernel (see the module docstring); ``True`` on a torch
            without it raises ``RuntimeError``.
        name: names this optimiser in :meth:`load_state_dict` errors (e.g. ``actor_opt``).

    Attributes:
        param_groups: ``[group]``, ``group`` as in ``torch.optim.Adam`` (``lr``, ``betas``,
            ``eps``, ``fused``, ..., ``params``).
        state: per parameter (keyed by the parameter), ``step`` (0-d float32 tensor),
            ``exp_avg`` and ``exp_avg_sq`` (shaped like the parameter); empty before the first
            step. Entries may be replaced by views with the same values
            (:class:`mddpg.agent.backprop.FusedAdam` does).
    """

    def __init__(
        self,
        params: Iterable[nn.Parameter],
        lr: float,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        fused: bool = False,
        name: str = "adam",
    ) -> None:
        if fused and not has_fused_adam():
            raise RuntimeError(f"torch {torch.__version__} has no fused Adam kernel")
        self.name = name
        self.param_groups: list[dict[str, Any]] = [
            {
                "lr": float(lr),
                "betas": (float(betas[0]), float(betas[1])),
                "eps": float(eps),
                "weight_decay": 0,
                "amsgrad": False,
                "maximize": False,
                "foreach": None,
                "capturable": False,
                "differentiable": False,
                "fused": bool(fused),
                "decoupled_weight_decay": False,
                "params": list(params),
            }
        ]
        self.state: defaultdict[Tensor, dict[str, Tensor]] = defaultdict(dict)

    @property
    def params(self) -> list[nn.Parameter]:
        return self.param_groups[0]["params"]

    def zero_grad(self, set_to_none: bool = True) -> None:
        """Drop (``set_to_none``) or zero every parameter's ``.grad``."""
        for p in self.params:
            if set_to_none:
                p.grad = None
            elif p.grad is not None:
                p.grad.zero_()

    @torch.no_grad()
    def step(self) -> None:
        """One Adam step of every parameter with a ``.grad`` (as ``torch.optim.Adam.step``)."""
        group = self.param_groups[0]
        params = [p for p in self.params if p.grad is not None]
        for p in params:
            if not self.state.get(p):  # as torch.optim.Adam creates it (same key order)
                self.state[p] = {
                    "step": torch.tensor(0.0),
                    "exp_avg": torch.zeros_like(p, memory_format=torch.preserve_format),
                    "exp_avg_sq": torch.zeros_like(p, memory_format=torch.preserve_format),
                }
        states = [self.state[p] for p in params]
        grads = [p.grad for p in params]
        exp_avgs = [s["exp_avg"] for s in states]
        exp_avg_sqs = [s["exp_avg_sq"] for s in states]
        steps = [s["step"] for s in states]
        beta1, beta2 = group["betas"]
        lr, eps = group["lr"], group["eps"]
        if group["fused"]:
            for t in steps:
                t.add_(1)
            fused_adam_step(params, grads, exp_avgs, exp_avg_sqs, steps, lr, beta1, beta2, eps)
            return
        for p, g, m, v, t in zip(params, grads, exp_avgs, exp_avg_sqs, steps, strict=True):
            t.add_(1)
            public_adam_step([p], [g], [m], [v], float(t), lr, beta1, beta2, eps)

    def state_dict(self) -> dict[str, Any]:
        """``torch.optim.Adam``'s format: ``state`` by parameter index, ``param_groups`` with
        indices for ``params``. The tensors are the live ones (not copies), as torch's."""
        index = {p: i for i, p in enumerate(self.params)}
        group = {k: v for k, v in self.param_groups[0].items() if k != "params"}
        group["params"] = list(range(len(self.params)))
        state = {index[p]: dict(s) for p, s in self.state.items() if s}
        return {"state": dict(sorted(state.items())), "param_groups": [group]}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        """Restore from :meth:`state_dict` or a ``torch.optim.Adam`` state dict (copies).

        Takes ``lr``, ``betas`` and ``eps`` from the checkpoint (as torch does); keeps this
        optimiser's ``fused``. Raises ``ValueError`` for a state this class cannot continue
        (another number of groups or parameters, mismatching shapes, weight decay, AMSGrad,
        maximisation).
        """
        groups = state_dict["param_groups"]
        if len(groups) != 1:
            raise ValueError(f"{self.name}: {len(groups)} parameter groups; allowed: 1")
        (saved,) = groups
        n = len(self.params)
        if len(saved["params"]) != n:
            raise ValueError(
                f"{self.name}: param_groups[0].params: {len(saved['params'])} parameters; "
                f"allowed: {n} (this network's)"
            )
        for key, allowed in _FIXED.items():
            if saved.get(key, allowed) != allowed:
                raise ValueError(
                    f"{self.name}: param_groups[0].{key}: {saved[key]!r}; allowed: {allowed!r} "
                    "(plain Adam only)"
                )
        position = {pid: i for i, pid in enumerate(saved["params"])}
        state: defaultdict[Tensor, dict[str, Tensor]] = defaultdict(dict)
        for pid, entry in state_dict["state"].items():
            p = self.params[position[pid]]
            if set(entry) != set(_STATE_KEYS):
                raise ValueError(
                    f"{self.name}: state[{pid}]: keys {sorted(entry)}; allowed: {list(_STATE_KEYS)}"
                )
            moments = {}
            for key in ("exp_avg", "exp_avg_sq"):
                t = entry[key]
                if tuple(t.shape) != tuple(p.shape):
                    raise ValueError(
                        f"{self.name}: state[{pid}].{key}: shape {tuple(t.shape)}; allowed: "
                        f"{tuple(p.shape)} (the parameter's)"
                    )
                moments[key] = torch.empty_like(p, memory_format=torch.preserve_format).copy_(t)
            step = torch.tensor(float(entry["step"]))  # older torch saved a Python number
            state[p] = {"step": step, **moments}
        group = self.param_groups[0]
        group["lr"] = float(saved["lr"])
        group["betas"] = (float(saved["betas"][0]), float(saved["betas"][1]))
        group["eps"] = float(saved["eps"])
        self.state = state


def fused_adam_step(
    params: list[Tensor],
    grads: list[Tensor],
    exp_avgs: list[Tensor],
    exp_avg_sqs: list[Tensor],
    steps: list[Tensor],
    lr: float,
    beta1: float,
    beta2: float,
    eps: float,
) -> None:
    """The fused kernel with ``torch.optim.Adam(fused=True)``'s arguments; ``steps`` already
    advanced (0-d float32, one per tensor)."""
    torch._fused_adam_(
        params,
        grads,
        exp_avgs,
        exp_avg_sqs,
        [],
        steps,
        amsgrad=False,
        lr=lr,
        beta1=beta1,
        beta2=beta2,
        weight_decay=0.0,
        eps=eps,
        maximize=False,
        grad_scale=None,
        found_inf=None,
    )


def public_adam_step(
    params: list[Tensor],
    grads: list[Tensor],
    exp_avgs: list[Tensor],
    exp_avg_sqs: list[Tensor],
    step: float,
    lr: float,
    beta1: float,
    beta2: float,
    eps: float,
) -> None:
    """Adam step ``step`` (1, 2, ...) with public ops, in ``torch.optim.Adam``'s default order:

    m <- lerp(m, g, 1 - beta1);  v <- beta2 v + (1 - beta2) g^2;
    p <- p - lr / (1 - beta1^t) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps).
    """
    bias_correction1 = 1 - beta1**step
    bias_correction2 = 1 - beta2**step
    step_size = lr / bias_correction1
    bias_correction2_sqrt = bias_correction2**0.5
    for p, g, m, v in zip(params, grads, exp_avgs, exp_avg_sqs, strict=True):
        m.lerp_(g, 1 - beta1)
        v.mul_(beta2).addcmul_(g, g, value=1 - beta2)
        denom = (v.sqrt() / bias_correction2_sqrt).add_(eps)
        p.addcdiv_(m, denom, value=-step_size)
