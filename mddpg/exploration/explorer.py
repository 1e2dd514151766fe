"""One exploration interface for the training loop, built by :func:`make_exploration`.

An :class:`Explorer` is the pair (policy source, action noise) plus the rules that tune them:

============== ========================== ======================== ============================
kind           acting policy              action noise             tuning
============== ========================== ======================== ============================
none           actor pi                   -                        -
ou             actor pi                   OU (fixed sigma, mu = 0) -
param          perturbed actor pi_tilde   -                        sigma_p: d_p vs fixed target
feedback_ou    actor pi                   OU                       Eqs. 11-14 after every step
feedback_param perturbed actor pi_tilde   -                        Eqs. 16-20 + 17 per episode
feedback       perturbed actor pi_tilde   OU                       both of the above
============== ========================== ======================== ============================

The loop calls the same methods for every kind (unused signals are ignored)::

    explorer.reset_episode()                       # start of episode (re-perturbs pi_tilde)
    a = explorer.act(obs)                          # (obs_dim,) -> (act_dim,) in [-b, b]
    explorer.after_step(StepFeedback(a_e, a_exec, r, r_e))
    explorer.end_episode(rewards, success_bonus, obs_batch)   # obs_batch: replay states or None
    log(explorer.stats())
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal

import numpy as np
import torch
from torch import nn

from mddpg.exploration.bounds import ExplorationBounds, check, parse_bounds
from mddpg.exploration.feedback import (
    ActionNoiseFeedback,
    FeedbackParamSigma,
    StepFeedback,
)
from mddpg.exploration.ou import OUNoise
from mddpg.exploration.param_noise import AdaptiveParamSigma, PerturbedActor
from mddpg.schema import Schema

Kind = Literal["none", "ou", "param", "feedback_ou", "feedback_param", "feedback"]
KINDS: tuple[str, ...] = typing.get_args(Kind)

STAT_KEYS = ("ou_sigma", "ou_mu_z", "d_s", "dr", "param_sigma", "d_p", "delta", "r_m", "r_avg")


class Explorer:
    """Exploratory acting plus noise adaptation; see the module docstring for the call order.

    Args:
        kind: one of :data:`KINDS` (informational; behaviour comes from the parts given).
        actor: the online actor ``(n, obs_dim) -> (n, act_dim)``, kept in eval mode outside
            updates (as :class:`mddpg.agent.DDPG` does). Never modified here.
        action_bound: b; exploratory actions are clipped to [-b, b].
        noise: OU action noise, or None.
        noise_rule: feedback rule for the OU noise (needs ``noise``), or None.
        perturbed: perturbed actor for parameter noise, or None.
        param_rule: sigma rule of the parameter noise (needs ``perturbed``), or None.
        fast_policy: a numpy stand-in for ``actor`` in eval mode (it must follow the actor's
            updates), used for acting without parameter noise; None uses the torch module.
    """

    def __init__(
        self,
        kind: str,
        actor: nn.Module,
        action_bound: float,
        noise: OUNoise | None = None,
        noise_rule: ActionNoiseFeedback | None = None,
        perturbed: PerturbedActor | None = None,
        param_rule: AdaptiveParamSigma | None = None,
        fast_policy: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        if (noise_rule is not None and noise is None) or (
            (perturbed is None) != (param_rule is None)
        ):
            raise ValueError("noise_rule needs noise; perturbed and param_rule go together")
        self.kind = kind
        self.actor = actor
        self.action_bound = float(action_bound)
        self.noise = noise
        self.noise_rule = noise_rule
        self.perturbed = perturbed
        self.param_rule = param_rule
        self.fast_policy = fast_policy
        self.d_p = math.nan
        if perturbed is not None and param_rule is not None:
            perturbed.perturb(param_rule.sigma)

    @torch.inference_mode()
    def _policy(self, obs: np.ndarray) -> np.ndarray:
        if self.perturbed is not None:
            return self.perturbed.act(obs)
        if self.fast_policy is not None:
            return self.fast_policy(obs)
        x = torch.as_tensor(obs, dtype=torch.float32)[None]
        was_training = self.actor.training
        if was_training:
            self.actor.eval()
        a = self.actor(x)[0].numpy()
        if was_training:
            self.actor.train()
        return a

    def acting_policy(self) -> Callable[[np.ndarray], np.ndarray] | None:
        """The numpy stand-in :meth:`act` evaluates before the noise (the perturbed actor's
        snapshot with parameter noise, else ``fast_policy``), or None where it uses the torch
        module (no snapshot was given)."""
        if self.perturbed is not None:
            return self.perturbed.snapshot
        return self.fast_policy

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Exploratory action for one normalised state: (obs_dim,) -> (act_dim,) in [-b,b]."""
        a = self._policy(obs)
        if self.noise is None:
            return a
        b = self.action_bound
        return np.clip(a + self.noise(), -b, b).astype(np.float32)

    def reset_episode(self) -> None:
        """Start of an episode: restart the OU process, draw pi_tilde from the current actor."""
        self.reset_noise()
        if self.perturbed is not None and self.param_rule is not None:
            self.perturbed.perturb(self.param_rule.sigma)

    def reset_noise(self) -> None:
        """The action-noise half of :meth:`reset_episode`: restart the OU process at mean 0."""
        if self.noise is not None:
            self.noise.reset()
            self.noise.mu[:] = 0.0

    def after_step(self, feedback: StepFeedback) -> None:
        """Action-space feedback (Eqs. 11-14) after an env step; a no-op without it."""
        if self.noise_rule is not None and self.noise is not None:
            self.noise_rule.update(self.noise, feedback)

    def end_episode(
        self,
        episode_rewards: Sequence[float],
        success_bonus: float = 0.0,
        obs_batch: np.ndarray | None = None,
    ) -> None:
        """Parameter-noise adaptation at the end of an episode.

        Args:
            episode_rewards: r_0..r_T of the episode, in time order (Eq. 16).
            success_bonus: r1 of the episode (0 on failure), added once more by Eq. 16.
            obs_batch: (n, obs_dim) normalised states from replay for d_p (Eq. 18). With None
                (replay still too small) sigma is left unchanged; the score still enters r_avg.

        d_p is measured for a fresh perturbation of the current actor with the current sigma,
        then sigma is updated by Eq. 17 against the threshold.
        """
        if self.perturbed is None or self.param_rule is None:
            return
        threshold = self.param_rule.threshold(episode_rewards, success_bonus)
        if obs_batch is None:
            self.d_p = math.nan
            return
        self.perturbed.perturb(self.param_rule.sigma)
        self.d_p = self.perturbed.distance(obs_batch)
        self.param_rule.update(self.d_p, threshold)

    def stats(self) -> dict[str, float]:
        """Always the same keys (NaN where a part is absent): ou_sigma, ou_mu_z, d_s, dr,
        param_sigma, d_p, delta (threshold of Eq. 17), r_m, r_avg."""
        out = dict.fromkeys(STAT_KEYS, math.nan)
        if self.noise is not None:
            out["ou_sigma"] = self.noise.sigma
            out["ou_mu_z"] = float(self.noise.mu[2])
        if self.noise_rule is not None:
            out.update(self.noise_rule.stats())
        if self.param_rule is not None:
            out.update(self.param_rule.stats())
            out["d_p"] = self.d_p
        return out

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume, including the numpy and torch generator states."""
        parts = ("noise", "noise_rule", "perturbed", "param_rule")
        state: dict[str, Any] = {"kind": self.kind, "d_p": self.d_p}
        for name in parts:
            part = getattr(self, name)
            state[name] = None if part is None else part.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["kind"] != self.kind:
            raise ValueError(f"checkpoint is for exploration {state['kind']!r}, not {self.kind!r}")
        self.d_p = float(state["d_p"])
        for name in ("noise", "noise_rule", "perturbed", "param_rule"):
            part = getattr(self, name)
            if part is not None:
                part.load_state_dict(state[name])


class ExplorationGroup(Schema):
    """The ``exploration`` config group (``conf/exploration/<name>.yaml``)."""

    kind: Kind


def make_exploration(
    kind: str | Mapping[str, Any] | ExplorationGroup,
    bounds: Mapping[str, Any] | ExplorationBounds,
    *,
    actor: nn.Module,
    action_bound: float,
    gamma: float,
    rng: np.random.Generator,
    torch_generator: torch.Generator | None = None,
    act_dim: int = 6,
    snapshot: Callable[[nn.Module], Callable[[np.ndarray], np.ndarray]] | None = None,
    source: str = "exploration_rules",
    kind_source: str = "exploration",
) -> Explorer:
    """Build the explorer of ``kind`` (one of :data:`KINDS`).

    Args:
        kind: exploration strategy name, or the whole ``exploration`` group ``{kind: ...}``.
        bounds: the exploration table mapping (see :mod:`mddpg.exploration.bounds`).
        actor: the agent's online actor (``agent.actor``).
        action_bound: b (``agent.cfg.net.action_bound``).
        gamma: discount of Eq. 16 (``agent.cfg.gamma``).
        rng: numpy generator for the OU noise; owned by the explorer from now on (its state is
            in ``state_dict``).
        torch_generator: generator for the weight noise; by default one seeded from ``rng``.
        act_dim: action dimension.
        snapshot: optional fast numpy stand-in builder for the perturbed actor (the training loop
            passes ``mddpg.agent.networks.folded_policy``); None keeps the torch forward.
        source: label of the table in messages (e.g. ``rules/exploration/paper.yaml``).
        kind_source: label of the ``exploration`` group in messages (e.g.
            ``conf/exploration/feedback.yaml``).

    Raises :class:`~mddpg.exploration.bounds.ExplorationConfigError` for a wrong kind or table.
    """
    group = kind if isinstance(kind, Mapping | ExplorationGroup) else {"kind": kind}
    kind = check(ExplorationGroup, group, kind_source).kind
    cfg = parse_bounds(bounds, source)
    an, pn = cfg.action_noise, cfg.param_noise
    noise = noise_rule = perturbed = param_rule = None
    if kind in ("ou", "feedback_ou", "feedback"):
        noise = OUNoise(act_dim, an.sigma_init, an.theta, an.dt, rng)
    if kind in ("feedback_ou", "feedback"):
        noise_rule = ActionNoiseFeedback(an)
    if kind in ("param", "feedback_param", "feedback"):
        if torch_generator is None:
            torch_generator = torch.Generator().manual_seed(int(rng.integers(2**62)))
        perturbed = PerturbedActor(actor, torch_generator, snapshot)
        param_rule = AdaptiveParamSigma(pn) if kind == "param" else FeedbackParamSigma(pn, gamma)
    fast = snapshot(actor) if snapshot is not None and perturbed is None else None
    return Explorer(kind, actor, action_bound, noise, noise_rule, perturbed, param_rule, fast)
