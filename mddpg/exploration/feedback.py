"""Feedback exploration (Section IV): rules that tune the noise from measured performance.

Action space (Section IV-A), applied after every env step to the OU noise on the actor output:

* Eq. 11  ``d_s = rms(a_e - a_tilde)`` with ``a_e`` the P controller's action (Eq. 6) and
  ``a_tilde`` the executed perturbed action (Eq. 7 with the noisy actor output), both pose
  increments in mm/deg. This is the space the paper calls the action space of the expert, and
  the only one where the expert's action exists (the expert's actor output would be 0).
* Eq. 12  ``dr = r_t - r_e``; ``r_e`` is computed by the caller (reward at the previous step's
  F_max, M_max with the expert's dz and depth).
* Eq. 13  ``as_written``: ``sigma - B_sigma * sigmoid(dr / (d_s + 1))`` (sigma can only shrink);
  ``centred`` (default, the prose): ``sigma - B_sigma * (sigmoid(.) - 0.5)``: better than the
  expert -> less noise, worse -> more. Clipped to [sigma_min, sigma_max] in both readings.
* Eq. 14  ``mu_z = B_mu * sign(dz_e) * tanh(dz_e - dz_t)`` on the dz component, others 0.
  Sign convention: a positive actor output a_z scales the expert's step up (Eq. 7), i.e. moves
  further in the expert's direction. With the factor sign(dz_e), lagging behind the expert along
  its own direction of motion pushes the noise mean toward a larger step in that direction; while
  the expert inserts, that is deeper. In this project's base frame (Z up, insertion along -z, so
  dz_e < 0 while inserting) the formula is exactly Eq. 14 as printed, ``B_mu tanh(dz_t - dz_e)``;
  the factor makes the rule independent of the frame's orientation. Where the expert does not
  insert the two differ: stepping up (F_z above F_ref) the sign is the printed formula's
  opposite, and with dz_e = 0 (possible in the residual and direct modes) mu_z is 0.

Parameter space (Section IV-B), applied at the end of every episode:

* Eq. 16  ``r_m = sum_{t=0}^{T} gamma^(T-t) r_t + r1`` (last reward undiscounted).
* Eq. 20  ``dr_m = r_m - r_avg``, ``r_avg`` the mean score of all *previous* episodes (the
  first episode has none and gets dr_m = 0).
* Eq. 19  ``as_written``: ``delta = max(0, theta * dr_m - eps)``. ``prose`` (default):
  ``delta = max(0, theta * (-dr_m) - eps)``, the shortfall below average. With Eq. 17 unchanged
  (grow sigma while d_p < delta, else shrink), the prose reading shrinks the noise after an
  episode at or above average (delta = 0 <= d_p) and, after a worse episode, lets the perturbation
  grow until its action-space distance d_p reaches a target proportional to the shortfall. The
  as-written reading does the opposite of the prose (see facts.md section 2).
* Eq. 17  ``sigma * 1.01`` if ``d_p < delta`` else ``sigma / 1.01``, clipped to the bounds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mddpg.exploration.bounds import (
    DELTA_RULES,
    SIGMA_RULES,
    ActionNoiseBounds,
    ParamNoiseBounds,
)
from mddpg.exploration.ou import OUNoise
from mddpg.exploration.param_noise import AdaptiveParamSigma

DZ = 2  # index of the z translation in the action (Eq. 2)


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x)) if x >= 0 else math.exp(x) / (1.0 + math.exp(x))


def action_distance(
    expert_action: np.ndarray | list[float], executed_action: np.ndarray | list[float]
) -> float:
    """d_s of Eq. 11: root mean square of ``a_e - a_tilde`` over the N action components."""
    if isinstance(expert_action, list) and isinstance(executed_action, list):  # one step: floats
        total = sum((e - x) * (e - x) for e, x in zip(expert_action, executed_action, strict=True))
        return math.sqrt(total / len(expert_action))
    d = np.asarray(expert_action, np.float64) - np.asarray(executed_action, np.float64)
    return float(np.sqrt(np.mean(d * d)))


def sigma_step(sigma: float, dr: float, d_s: float, b_sigma: float, rule: str) -> float:
    """Eq. 13 before clipping; ``rule`` is 'centred' (default reading) or 'as_written'."""
    s = _sigmoid(dr / (d_s + 1.0))
    if rule == "centred":
        return sigma - b_sigma * (s - 0.5)
    if rule == "as_written":
        return sigma - b_sigma * s
    raise ValueError(f"unknown sigma_rule {rule!r}; allowed: {', '.join(SIGMA_RULES)}")


def mu_z(dz_t: float, dz_e: float, b_mu: float) -> float:
    """Eq. 14, sign convention of the module docstring: ``B_mu sign(dz_e) tanh(dz_e - dz_t)``."""
    return b_mu * float(np.sign(dz_e)) * math.tanh(dz_e - dz_t)


def episode_score(rewards: Sequence[float], gamma: float, success_bonus: float) -> float:
    """Eq. 16: ``sum_{t=0}^{T} gamma^(T-t) r_t + r1`` with rewards r_0..r_T in time order."""
    r = np.asarray(rewards, np.float64)
    weights = gamma ** np.arange(len(r) - 1, -1, -1, dtype=np.float64)
    return float(np.dot(weights, r) + success_bonus)


def feedback_threshold(
    score: float, average: float, update_rate: float, epsilon: float, rule: str
) -> float:
    """delta of Eqs. 19-20; ``rule`` is 'prose' (default, uses the shortfall) or 'as_written'."""
    dr_m = score - average  # Eq. 20
    if rule == "as_written":
        return max(0.0, update_rate * dr_m - epsilon)
    if rule == "prose":
        return max(0.0, update_rate * -dr_m - epsilon)
    raise ValueError(f"unknown delta_rule {rule!r}; allowed: {', '.join(DELTA_RULES)}")


@dataclass(frozen=True)
class StepFeedback:
    """Signals for the action-space feedback after one env step.

    Attributes:
        expert_action: a_e, (6,) P controller's pose increment (Eq. 6), mm and deg.
        executed_action: a_tilde, (6,) executed pose increment with the noisy actor output
            (Eq. 7), mm and deg; component 2 is dz.
        reward: r_t of the executed action.
        expert_reward: r_e, the caller's estimate of the expert's reward (Eq. 12).
    """

    expert_action: np.ndarray
    executed_action: np.ndarray
    reward: float
    expert_reward: float


class ActionNoiseFeedback:
    """Eqs. 11-14: sets an :class:`OUNoise`'s ``sigma`` and ``mu`` after every step."""

    def __init__(self, bounds: ActionNoiseBounds) -> None:
        self.bounds = bounds
        self.d_s = math.nan
        self.dr = math.nan

    def update(self, noise: OUNoise, fb: StepFeedback) -> None:
        b = self.bounds
        self.d_s = action_distance(fb.expert_action, fb.executed_action)
        self.dr = float(fb.reward) - float(fb.expert_reward)
        sigma = sigma_step(noise.sigma, self.dr, self.d_s, b.b_sigma, b.sigma_rule)
        noise.sigma = min(max(sigma, b.sigma_min), b.sigma_max)
        noise.mu[:] = 0.0
        noise.mu[DZ] = mu_z(fb.executed_action[DZ], fb.expert_action[DZ], b.b_mu)

    def stats(self) -> dict[str, float]:
        return {"d_s": self.d_s, "dr": self.dr}

    def state_dict(self) -> dict[str, Any]:
        return {"d_s": self.d_s, "dr": self.dr}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.d_s, self.dr = float(state["d_s"]), float(state["dr"])


class FeedbackParamSigma(AdaptiveParamSigma):
    """Eqs. 16-20: the threshold delta comes from the episode score against the long-term mean."""

    def __init__(self, bounds: ParamNoiseBounds, gamma: float) -> None:
        super().__init__(bounds)
        self.gamma = gamma
        self.n_episodes = 0
        self.average = 0.0  # r_avg: running mean of the scores of all previous episodes
        self.score = math.nan
        self.delta = math.nan

    def threshold(self, episode_rewards: Sequence[float], success_bonus: float) -> float:
        """delta_{m+1} for this episode's rewards; then folds its score into the mean."""
        b = self.bounds
        self.score = episode_score(episode_rewards, self.gamma, success_bonus)
        reference = self.average if self.n_episodes > 0 else self.score
        self.delta = feedback_threshold(
            self.score, reference, b.update_rate, b.epsilon, b.delta_rule
        )
        self.n_episodes += 1
        self.average += (self.score - self.average) / self.n_episodes
        return self.delta

    def stats(self) -> dict[str, float]:
        return {
            "param_sigma": self.sigma,
            "delta": self.delta,
            "r_m": self.score,
            "r_avg": self.average,
        }

    def state_dict(self) -> dict[str, Any]:
        return {
            "sigma": self.sigma,
            "n_episodes": self.n_episodes,
            "average": self.average,
            "score": self.score,
            "delta": self.delta,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sigma = float(state["sigma"])
        self.n_episodes = int(state["n_episodes"])
        self.average = float(state["average"])
        self.score, self.delta = float(state["score"]), float(state["delta"])
