"""Parameter-space noise (Section IV-B, Eqs. 15 and 18) and the plain adaptive sigma rule.

The perturbed actor is a copy of the online actor whose weights get N(0, sigma^2) added
(Eq. 15). Normalisation layers (batch norm here) are copied unperturbed, their running statistics
included, as in OpenAI baselines. Both actors are evaluated in eval mode (running statistics).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch import nn

from mddpg.exploration.bounds import ParamNoiseBounds

# normalisation layers: never perturbed (OpenAI baselines' rule); the agent's flat layout uses it
NORMALISATION_TYPES = (
    nn.BatchNorm1d,
    nn.BatchNorm2d,
    nn.BatchNorm3d,
    nn.SyncBatchNorm,
    nn.LayerNorm,
    nn.GroupNorm,
)


def _perturbable(module: nn.Module) -> list[torch.Tensor]:
    """Parameters of all non-normalisation layers (weights and biases of Linear layers etc.)."""
    return [
        p
        for m in module.modules()
        if not isinstance(m, NORMALISATION_TYPES)
        for p in m.parameters(recurse=False)
    ]


class PerturbedActor:
    """A perturbed copy ``pi_tilde`` of ``actor`` (Eq. 15) and its distance to it (Eq. 18).

    Args:
        actor: the online actor, ``(n, obs_dim) -> (n, act_dim)``; read, never modified.
        generator: torch generator for the weight noise.
    """

    def __init__(
        self,
        actor: nn.Module,
        generator: torch.Generator,
        snapshot: Callable[[nn.Module], Callable[[np.ndarray], np.ndarray]] | None = None,
    ) -> None:
        self.actor = actor
        self.perturbed = copy.deepcopy(actor).requires_grad_(False).eval()
        self.generator = generator
        self._params = _perturbable(self.perturbed)
        # every parameter and buffer of the copy, paired with the actor's (same module order)
        self._targets = [*self.perturbed.parameters(), *self.perturbed.buffers()]
        self._sources = [*actor.parameters(), *actor.buffers()]
        # a fast numpy stand-in for the perturbed module (e.g. mddpg.agent.networks.
        # folded_policy, which must follow in-place changes of the module), else torch
        self._policy = snapshot(self.perturbed) if snapshot is not None else self._torch_act
        self._actor_policy = snapshot(actor) if snapshot is not None else None
        # the snapshots themselves (None without), for batched acting over seeds
        self.snapshot = self._policy if snapshot is not None else None
        self.actor_snapshot = self._actor_policy

    @torch.no_grad()
    def perturb(self, sigma: float) -> None:
        """pi_tilde <- pi with theta + N(0, sigma^2 I) on all non-normalisation parameters."""
        for target, source in zip(self._targets, self._sources, strict=True):
            target.copy_(source)  # = load_state_dict, much faster
        for p in self._params:
            p.add_(torch.randn(p.shape, generator=self.generator), alpha=sigma)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """pi_tilde(s): (obs_dim,) -> (act_dim,) or (n, obs_dim) -> (n, act_dim); eval mode."""
        return self._policy(obs)

    @torch.inference_mode()
    def _torch_act(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(obs, dtype=torch.float32)
        if x.ndim == 1:
            return self.perturbed(x[None])[0].numpy()
        return self.perturbed(x).numpy()

    @torch.inference_mode()
    def distance(self, obs: np.ndarray) -> float:
        """d_p of Eq. 18: sqrt(mean over batch and action dims of (pi(s) - pi_tilde(s))^2).

        ``obs``: (n, obs_dim) normalised states, e.g. a replay mini-batch. Both actors in eval mode.
        """
        if self._actor_policy is not None:  # the numpy stand-ins, both in eval mode
            diff = self._actor_policy(obs).astype(np.float64) - self._policy(obs)
            return math.sqrt(float(np.mean(diff * diff)))
        x = torch.as_tensor(obs, dtype=torch.float32)
        was_training = self.actor.training
        self.actor.eval()
        try:
            diff = self.actor(x) - self.perturbed(x)
        finally:
            self.actor.train(was_training)
        return math.sqrt(diff.square().mean().item())

    def state_dict(self) -> dict[str, Any]:
        return {
            "perturbed": copy.deepcopy(self.perturbed.state_dict()),
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.perturbed.load_state_dict(state["perturbed"])
        self.generator.set_state(state["generator"])


def adapt_sigma(sigma: float, distance: float, threshold: float, factor: float = 1.01) -> float:
    """Eq. 17 / OpenAI baselines: sigma*factor if distance < threshold else sigma/factor."""
    return sigma * factor if distance < threshold else sigma / factor


class AdaptiveParamSigma:
    """Plain adaptive parameter noise: drive d_p toward a fixed ``target_distance``.

    ``threshold(...)`` gives the distance to compare d_p with, ``update(d_p, threshold)`` applies
    Eq. 17 and clips sigma to [sigma_min, sigma_max].
    """

    def __init__(self, bounds: ParamNoiseBounds) -> None:
        self.bounds = bounds
        self.sigma = bounds.sigma_init

    def threshold(self, episode_rewards: np.ndarray, success_bonus: float) -> float:
        return self.bounds.target_distance

    def update(self, distance: float, threshold: float) -> None:
        b = self.bounds
        self.sigma = float(
            np.clip(
                adapt_sigma(self.sigma, distance, threshold, b.factor), b.sigma_min, b.sigma_max
            )
        )

    def stats(self) -> dict[str, float]:
        return {"param_sigma": self.sigma, "delta": self.bounds.target_distance}

    def state_dict(self) -> dict[str, Any]:
        return {"sigma": self.sigma}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sigma = float(state["sigma"])
