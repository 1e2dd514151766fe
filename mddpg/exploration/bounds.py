"""Typed, validated view of the exploration table ``rules/exploration/paper.yaml``.

Expected mapping (any ``Mapping``, e.g. a loaded YAML dict or an OmegaConf ``DictConfig``)::

    action_noise:            # OU noise on the actor output and its feedback rule (Eqs. 11-14)
      theta, dt, sigma_init, sigma_min, sigma_max, b_sigma, b_mu: float
      sigma_rule: 'centred' | 'as_written'          # reading of Eq. 13
    param_noise:             # parameter noise and its adaptation (Eqs. 15-20)
      sigma_init, sigma_min, sigma_max, factor, target_distance, update_rate, epsilon: float
      delta_rule: 'prose' | 'as_written'            # reading of Eqs. 17/19

Every key is required; unknown keys are rejected with a "did you mean" suggestion.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

SIGMA_RULES = ("centred", "as_written")
DELTA_RULES = ("prose", "as_written")


@dataclass(frozen=True)
class ActionNoiseBounds:
    """OU noise (Section IV-A); all values in actor-output units unless stated."""

    theta: float  # OU mean reversion rate (1/s)
    dt: float  # OU time step (s)
    sigma_init: float  # initial OU sigma
    sigma_min: float  # exploration bounds of sigma
    sigma_max: float
    b_sigma: float  # B_sigma of Eq. 13 (sigma change per env step)
    b_mu: float  # B_mu of Eq. 14 (bound of the dz mean shift)
    sigma_rule: str  # 'centred' or 'as_written'


@dataclass(frozen=True)
class ParamNoiseBounds:
    """Parameter-space noise (Section IV-B); sigma is the std of the weight noise."""

    sigma_init: float
    sigma_min: float
    sigma_max: float
    factor: float  # multiplicative step of Eq. 17 (1.01)
    target_distance: float  # fixed threshold of plain adaptive noise (actor-output units)
    update_rate: float  # vartheta of Eq. 19
    epsilon: float  # epsilon of Eq. 19
    delta_rule: str  # 'prose' or 'as_written'


@dataclass(frozen=True)
class ExplorationBounds:
    action_noise: ActionNoiseBounds
    param_noise: ParamNoiseBounds


_CHOICES = {"sigma_rule": SIGMA_RULES, "delta_rule": DELTA_RULES}


def _suggest(word: str, allowed: list[str]) -> str:
    close = difflib.get_close_matches(word, allowed, n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def _check_keys(section: Mapping[str, Any], allowed: list[str], where: str, source: str) -> None:
    for key in section:
        if key not in allowed:
            raise ValueError(
                f"{source}: unknown key '{where}{key}'; allowed: {', '.join(allowed)}"
                + _suggest(str(key), allowed)
            )
    for key in allowed:
        if key not in section:
            raise ValueError(f"{source}: missing key '{where}{key}'")


def _section(cls: type, raw: Mapping[str, Any], name: str, source: str) -> Any:
    if not isinstance(raw, Mapping):
        raise ValueError(f"{source}: '{name}' must be a mapping, got {type(raw).__name__}")
    allowed = [f.name for f in fields(cls)]
    _check_keys(raw, allowed, f"{name}.", source)
    values: dict[str, Any] = {}
    for key in allowed:
        v = raw[key]
        if key in _CHOICES:
            if v not in _CHOICES[key]:
                raise ValueError(
                    f"{source}: '{name}.{key}' is {v!r}; allowed: {', '.join(_CHOICES[key])}"
                    + _suggest(str(v), list(_CHOICES[key]))
                )
            values[key] = str(v)
            continue
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{source}: '{name}.{key}' must be a finite number, got {v!r}")
        if v < 0:
            raise ValueError(f"{source}: '{name}.{key}' must be >= 0, got {v!r}")
        values[key] = float(v)
    if not 0 < values["sigma_min"] <= values["sigma_init"] <= values["sigma_max"]:
        raise ValueError(
            f"{source}: '{name}' needs 0 < sigma_min <= sigma_init <= sigma_max, got "
            f"{values['sigma_min']}, {values['sigma_init']}, {values['sigma_max']}"
        )
    if "factor" in values and values["factor"] <= 1.0:
        raise ValueError(f"{source}: '{name}.factor' must be > 1, got {values['factor']}")
    return cls(**values)


def parse_bounds(
    bounds: Mapping[str, Any], source: str = "rules/exploration/paper.yaml"
) -> ExplorationBounds:
    """Validate the exploration table and return it typed; ``ValueError`` names the bad key."""
    if isinstance(bounds, ExplorationBounds):
        return bounds
    if not isinstance(bounds, Mapping):
        raise ValueError(f"{source}: expected a mapping, got {type(bounds).__name__}")
    _check_keys(bounds, ["action_noise", "param_noise"], "", source)
    return ExplorationBounds(
        action_noise=_section(ActionNoiseBounds, bounds["action_noise"], "action_noise", source),
        param_noise=_section(ParamNoiseBounds, bounds["param_noise"], "param_noise", source),
    )
