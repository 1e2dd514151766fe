"""The schema of ``conf/train_sb3.yaml``: ``conf/train.yaml`` plus an ``sb3`` block.

The composed config is mddpg-train's (``seed, agent, train, eval`` and the groups ``task,
controller, reward, reward_rules, exploration, exploration_rules``) and::

    sb3:
      algo: td3 | sac
      actor_hidden: [int, ...]          critic_hidden: [int, ...] | null (the agent's widths)
      learning_rate, batch_size, buffer_size, tau, gamma
      td3: {action_noise, policy_delay, target_policy_noise, target_noise_clip}
      sac: {ent_coef: auto | auto_<x> | number > 0, target_entropy: auto | number}

:func:`check_sb3_config` checks all of it (the tables through
:func:`mddpg.runs.compose.check_config`) and raises one :class:`mddpg.schema.ConfigError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import Field, model_validator

from mddpg.runs.compose import Tables, TrainAppSchema, check_config
from mddpg.schema import (
    ConfigError,
    Int,
    Invalid,
    Num,
    Schema,
    describe,
    is_finite_number,
    validate,
)

__all__ = [
    "GROUP_KEYS",
    "SACSchema",
    "Sb3Schema",
    "TD3Schema",
    "TrainSb3AppSchema",
    "check_sb3_config",
    "critic_widths",
    "without_sb3",
]

ALGOS = ("td3", "sac")
# the config groups of conf/train.yaml (checked by their own loaders, named by their own files)
GROUP_KEYS = ("task", "controller", "reward", "reward_rules", "exploration", "exploration_rules")


def _auto_or_number(value: Any, key: str, prefixed: bool, positive: bool) -> None:
    """``auto`` (or ``auto_<x>`` with ``prefixed``: x > 0 the initial value), or a number
    (> 0 with ``positive``); else :class:`Invalid` for ``key``."""
    if value == "auto":
        return
    if prefixed and isinstance(value, str) and value.startswith("auto_"):
        try:
            init = float(value[5:])
        except ValueError:
            init = math.nan
        if math.isfinite(init) and init > 0:
            return
    if is_finite_number(value) and (value > 0 or not positive):
        return
    forms = "auto, auto_<initial value > 0>, or a number > 0" if prefixed else "auto, or a number"
    raise Invalid(key, f"found {describe(value)}; allowed: {forms}")


class TD3Schema(Schema):
    """``sb3.td3``: TD3's own settings (SB3's names and defaults) and its exploration noise."""

    action_noise: Num = Field(ge=0, le=1)  # std of Gaussian noise, a fraction of b
    policy_delay: Int = Field(ge=1)
    target_policy_noise: Num = Field(ge=0)
    target_noise_clip: Num = Field(ge=0)


class SACSchema(Schema):
    """``sb3.sac``: SAC's entropy settings (SB3's names and defaults)."""

    ent_coef: str | Num
    target_entropy: str | Num

    @model_validator(mode="after")
    def _forms(self) -> SACSchema:
        _auto_or_number(self.ent_coef, "ent_coef", prefixed=True, positive=True)
        _auto_or_number(self.target_entropy, "target_entropy", prefixed=False, positive=False)
        return self


class Sb3Schema(Schema):
    """``sb3``: which algorithm, and the hyper-parameters SB3 shares with ``agent``."""

    algo: Literal["td3", "sac"]
    actor_hidden: list[Int] = Field(min_length=1)
    critic_hidden: list[Int] | None = Field(default=None, min_length=1)
    learning_rate: Num = Field(gt=0, le=1)
    batch_size: Int = Field(ge=1)
    buffer_size: Int = Field(ge=1)
    tau: Num = Field(gt=0, le=1)
    gamma: Num = Field(gt=0, lt=1)
    td3: TD3Schema
    sac: SACSchema

    @model_validator(mode="after")
    def _widths(self) -> Sb3Schema:
        for key in ("actor_hidden", "critic_hidden"):
            for i, w in enumerate(getattr(self, key) or ()):
                if w < 1:
                    raise Invalid(f"{key}[{i}]", f"found {w}; allowed: a layer width >= 1")
        return self


class TrainSb3AppSchema(TrainAppSchema):
    """The composed ``conf/train_sb3.yaml``: mddpg-train's keys, ``sb3``, and what SB3 runs
    cannot do (resume, lockstep seeds, transfer) refused."""

    sb3: Sb3Schema

    @model_validator(mode="after")
    def _sb3_run(self) -> TrainSb3AppSchema:
        if self.resume:
            raise Invalid(
                "resume",
                f"found '{self.resume}'; allowed: null (mddpg-train-sb3 runs are not "
                "resumable: train again with more episodes)",
            )
        seeds = getattr(self, "seeds", 1)
        if seeds != 1:
            raise Invalid(
                "seeds",
                f"found {seeds}; allowed: 1 (SB3 trains one seed per process: sweep seeds "
                "with -m seed=0,1,2,...)",
            )
        init_from = getattr(self, "init_from", None)
        if init_from or getattr(self, "init_replay", False):
            raise Invalid(
                "init_from", f"found '{init_from}'; allowed: null (SB3 runs start from scratch)"
            )
        needed = max(self.sb3.batch_size, self.train.warmup)
        if needed > self.sb3.buffer_size:
            raise Invalid(
                "sb3.buffer_size",
                f"found {self.sb3.buffer_size}; allowed: at least the {needed} transitions that "
                "sb3.batch_size and train.warmup need before the first update",
            )
        return self


def without_sb3(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The composed config as mddpg-train's (``sb3`` left out): what :func:`build` takes."""
    return {k: v for k, v in cfg.items() if k != "sb3"}


def critic_widths(sb3: Sb3Schema, app: TrainAppSchema) -> list[int]:
    """``sb3.critic_hidden``, or (null) the agent's critic: ``[state + action branch widths,
    *critic_hidden]`` (SB3's critic is dense on the concatenated state and action)."""
    if sb3.critic_hidden is not None:
        return list(sb3.critic_hidden)
    a = app.agent
    return [a.critic_state_width + a.critic_action_width, *a.critic_hidden]


def check_sb3_config(
    cfg: Mapping[str, Any], sources: Mapping[str, str] | None = None
) -> tuple[Sb3Schema, Tables]:
    """Validate the whole composed ``conf/train_sb3.yaml``; one :class:`ConfigError` naming the
    file and key. ``sources`` as for :func:`mddpg.runs.compose.check_config` (``app`` labels
    the app's keys, ``sb3`` included)."""
    sources = dict(sources or {})
    label = sources.get("app") or "conf/train_sb3.yaml"
    if "sb3" not in cfg:
        raise ConfigError(
            label, "sb3", "missing key; allowed: the sb3 block of conf/train_sb3.yaml"
        )
    app = validate(TrainSb3AppSchema, dict(cfg), label)
    tables = check_config(without_sb3(cfg), sources)
    return app.sb3, tables
