"""Exploration strategies (Section IV): OU, parameter-space and feedback noise (numpy + torch)."""

from mddpg.exploration.bounds import (
    ExplorationBounds,
    ExplorationConfigError,
    ExplorationWarning,
    parse_bounds,
)
from mddpg.exploration.explorer import KINDS, ExplorationGroup, Explorer, make_exploration
from mddpg.exploration.feedback import (
    ActionNoiseFeedback,
    FeedbackParamSigma,
    StepFeedback,
    action_distance,
    episode_score,
    feedback_threshold,
    mu_z,
    sigma_step,
)
from mddpg.exploration.ou import OUNoise
from mddpg.exploration.param_noise import AdaptiveParamSigma, PerturbedActor, adapt_sigma

__all__ = [
    "KINDS",
    "ActionNoiseFeedback",
    "AdaptiveParamSigma",
    "ExplorationBounds",
    "ExplorationConfigError",
    "ExplorationGroup",
    "ExplorationWarning",
    "Explorer",
    "FeedbackParamSigma",
    "OUNoise",
    "PerturbedActor",
    "StepFeedback",
    "action_distance",
    "adapt_sigma",
    "episode_score",
    "feedback_threshold",
    "make_exploration",
    "mu_z",
    "parse_bounds",
    "sigma_step",
]
