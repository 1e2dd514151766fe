"""Schema of the exploration table ``rules/exploration/paper.yaml`` (:mod:`mddpg.schema` models).

Expected mapping (a loaded YAML dict or an OmegaConf ``DictConfig``); every key is required::

    action_noise:            # OU noise on the actor output and its feedback rule (Eqs. 11-14)
      theta, dt, sigma_init, sigma_min, sigma_max, b_sigma, b_mu: number
      sigma_rule: centred | as_written              # reading of Eq. 13
    param_noise:             # parameter noise and its adaptation (Eqs. 15-20)
      sigma_init, sigma_min, sigma_max, factor, target_distance, update_rate, epsilon: number
      delta_rule: prose | as_written                # reading of Eqs. 17/19

Refused, each as one :class:`ExplorationConfigError` line naming the file, the key, what was
found and what is allowed: unknown or missing keys, a wrong type, NaN or inf, and values that make
the run meaningless:

* ``dt <= 0``: the OU process never moves (no exploration at all);
* ``theta < 0`` or ``theta * dt >= 2``: the OU recursion ``x <- (1 - theta dt) x + ...``
  diverges (``|1 - theta dt| >= 1`` with ``theta > 0``; ``theta < 0`` pushes away from the mean);
* ``0 < sigma_min <= sigma_init <= sigma_max`` violated (in both sections);
* ``b_sigma``, ``b_mu``, ``epsilon`` negative (they bound steps and thresholds);
* ``factor <= 1`` (Eq. 17 could not grow or shrink sigma), ``target_distance <= 0`` (d_p >= 0 is
  never below it: sigma would only shrink), ``update_rate`` outside (0, 1] (0 makes every
  threshold 0, so sigma only shrinks).

Accepted with an :class:`ExplorationWarning` that says the consequence: ``1 < theta * dt < 2``
(the noise alternates sign from step to step), ``sigma_min == sigma_max`` (the feedback cannot
change that sigma).
"""

from __future__ import annotations

import typing
import warnings
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import Field, model_validator

from mddpg.schema import ConfigError, Invalid, Num, Schema, describe, validate

SigmaRule = Literal["centred", "as_written"]
DeltaRule = Literal["prose", "as_written"]
SIGMA_RULES: tuple[str, ...] = typing.get_args(SigmaRule)
DELTA_RULES: tuple[str, ...] = typing.get_args(DeltaRule)

NonNegative = typing.Annotated[float, Field(strict=True, ge=0)]
Positive = typing.Annotated[float, Field(strict=True, gt=0)]


class ExplorationConfigError(ConfigError):
    """The exploration table or the exploration kind is wrong (one line: file, key, found,
    allowed)."""


class ExplorationWarning(UserWarning):
    """A legal exploration value with a consequence the user may not intend."""


def _sigma_order(section: Any) -> None:
    lo, init, hi = section.sigma_min, section.sigma_init, section.sigma_max
    if not lo <= init <= hi:
        key = "sigma_init" if lo <= hi else "sigma_min"
        raise Invalid(
            key,
            f"found sigma_min {lo}, sigma_init {init}, sigma_max {hi}; "
            "allowed: sigma_min <= sigma_init <= sigma_max",
        )


class ActionNoiseBounds(Schema):
    """OU noise (Section IV-A); values in actor-output units unless stated."""

    theta: NonNegative  # OU mean reversion rate (1/s)
    dt: Num  # OU time step (s), > 0
    sigma_init: Positive  # initial OU sigma
    sigma_min: Positive  # exploration bounds of sigma
    sigma_max: Positive
    b_sigma: NonNegative  # B_sigma of Eq. 13 (sigma change per env step)
    b_mu: NonNegative  # B_mu of Eq. 14 (bound of the dz mean shift)
    sigma_rule: SigmaRule  # reading of Eq. 13

    @model_validator(mode="after")
    def _meaningful(self) -> ActionNoiseBounds:
        if not self.dt > 0:
            raise Invalid(
                "dt",
                f"found {describe(self.dt)}; allowed: a number > 0 (the OU time step: with "
                "dt = 0 the noise never moves, no exploration)",
            )
        if self.theta * self.dt >= 2:
            raise Invalid(
                "theta",
                f"found theta {self.theta} with dt {self.dt} (theta * dt = "
                f"{self.theta * self.dt:g}); allowed: theta * dt < 2 (else the OU noise "
                "diverges)",
            )
        _sigma_order(self)
        return self


class ParamNoiseBounds(Schema):
    """Parameter-space noise (Section IV-B); sigma is the std of the weight noise."""

    sigma_init: Positive
    sigma_min: Positive
    sigma_max: Positive
    factor: Num  # multiplicative step of Eq. 17 (1.01), > 1
    target_distance: Positive  # fixed threshold of plain adaptive noise (actor-output units)
    update_rate: typing.Annotated[float, Field(strict=True, gt=0, le=1)]  # vartheta, Eq. 19
    epsilon: NonNegative  # epsilon of Eq. 19
    delta_rule: DeltaRule  # reading of Eqs. 17/19

    @model_validator(mode="after")
    def _meaningful(self) -> ParamNoiseBounds:
        if not self.factor > 1:
            raise Invalid(
                "factor",
                f"found {describe(self.factor)}; allowed: a number > 1 (Eq. 17 multiplies or "
                "divides sigma by it)",
            )
        _sigma_order(self)
        return self


class ExplorationBounds(Schema):
    """The whole table: ``action_noise`` and ``param_noise``."""

    action_noise: ActionNoiseBounds
    param_noise: ParamNoiseBounds


def _warn(source: str, key: str, message: str) -> None:
    warnings.warn(f"{source}: {key}: {message}", ExplorationWarning, stacklevel=3)


def check(model: type[Schema], raw: Any, source: str, prefix: str = "") -> Any:
    """:func:`mddpg.schema.validate` raising :class:`ExplorationConfigError`."""
    try:
        return validate(model, raw, source, prefix)
    except ExplorationConfigError:
        raise
    except ConfigError as exc:
        raise ExplorationConfigError(exc.source, exc.key, exc.detail) from None


def parse_bounds(
    bounds: Mapping[str, Any] | ExplorationBounds, source: str = "exploration_rules"
) -> ExplorationBounds:
    """The exploration table, validated (see the module docstring).

    ``source`` names the table in messages (e.g. ``rules/exploration/paper.yaml``). Raises
    :class:`ExplorationConfigError`; warns with :class:`ExplorationWarning`.
    """
    if isinstance(bounds, ExplorationBounds):
        return bounds
    out = check(ExplorationBounds, bounds, source)
    an, pn = out.action_noise, out.param_noise
    if 1 < an.theta * an.dt < 2:
        _warn(
            source,
            "action_noise.theta",
            f"theta * dt = {an.theta * an.dt:g} > 1: the OU noise changes sign from step to step "
            "(anti-correlated) instead of drifting smoothly",
        )
    for name, section in (("action_noise", an), ("param_noise", pn)):
        if section.sigma_min == section.sigma_max:
            _warn(
                source,
                f"{name}.sigma_max",
                f"sigma_min = sigma_max = {section.sigma_max:g}: the feedback cannot change "
                "this sigma",
            )
    return out
