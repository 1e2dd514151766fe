"""The claims file: what the report tests, as declarative YAML (``conf/report/claims/*.yaml``).

Shape (every key below is checked; a mistake is one :class:`ConfigError` naming the file, the
key, what was found and what is allowed)::

    description: the paper's claims as this project reads them
    metrics:                              # named metrics, used by name in comparisons
      final_steps:
        source: train                     # train (metrics.csv) | eval (eval_*episodes.csv)
        column: steps                     # a column of that file
        episodes: last                    # train: last | first (n episodes) | all
        n: null                           # train: episodes for last/first (null: last_n)
        start: null                       # eval: the start (null: the run's eval.start)
        better: lower                     # higher | lower
        aggregate: iqm                    # over runs: iqm | mean | median
        label: final steps                # the name shown in tables
    claims:
      - id: C1
        statement: The fuzzy reward converges faster ...
        figure: Fig. 7
        traces: false                     # draw the force traces of its evaluated variants
        comparisons:
          - metric: final_steps           # a name from metrics:, or a mapping as above
            where: {task.name: dual_peg}  # both sides: composed-config values (dotted keys;
                                          # a list: any of its values)
            a: {reward.kind: fuzzy}       # side a: config values, and/or policy: mddpg
            b: {reward.kind: time_force}  # side b: the same, or {value: 1.0} (a constant)
            expect: better                # a better than b | not_worse (than b - margin)
            margin: 0                     # in the metric's unit, >= 0 (not_worse only)

A side selects variants by the dotted keys of the runs' composed configs (``reward.kind``,
``exploration.kind``, ``task.name``, ``controller.mode``...) and, for an eval metric, the policy
of the evaluation (``mddpg``, the trained policy, by default; ``p_controller``, the P controller
alone, evaluated in the same runs). Whether those keys exist is checked against the runs
(:mod:`mddpg.report.verdicts`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import pydantic
from pydantic import model_validator

from mddpg.resources import find_file
from mddpg.schema import (
    Bool,
    ConfigError,
    Int,
    Invalid,
    Num,
    Schema,
    allowed_list,
    describe,
    did_you_mean,
    is_finite_number,
    read_yaml,
    validate,
)

POLICIES = ("mddpg", "p_controller")
"""The policies of an evaluation file: the trained policy and the P controller alone."""

SIDE_KEYS = ("policy", "value")
"""Keys of a side that are not config keys."""

VALUE_HELP = "a text, a number, true/false or null, or a list of them (any of them)"


class MetricSpec(Schema):
    """One score per run, and which way is better."""

    source: Literal["train", "eval"]
    column: str = pydantic.Field(min_length=1)
    better: Literal["higher", "lower"]
    episodes: Literal["last", "first", "all", "to_threshold"] = "last"
    n: Int | None = pydantic.Field(default=None, ge=1)
    threshold: Num | None = None  # episodes: to_threshold
    window: Int = pydantic.Field(default=50, ge=1)  # episodes: to_threshold (moving average)
    reach: Literal["below", "above"] = "below"  # to_threshold: steps below, success above
    start: str | None = None
    aggregate: Literal["iqm", "mean", "median"] = "iqm"
    label: str | None = None

    @model_validator(mode="after")
    def _check(self) -> MetricSpec:
        if self.source == "train" and self.start is not None:
            raise Invalid(
                "start",
                f"found {describe(self.start)} with source: train; allowed: null (a start "
                "belongs to source: eval)",
            )
        if self.source == "eval" and (self.episodes != "last" or self.n is not None):
            key = "n" if self.n is not None else "episodes"
            raise Invalid(
                key,
                f"found {describe(getattr(self, key))} with source: eval; allowed: no "
                f"{key} (an evaluation's score is the mean over all its test episodes)",
            )
        if (self.episodes == "to_threshold") != (self.threshold is not None):
            raise Invalid(
                "threshold",
                f"found {describe(self.threshold)} with episodes: {self.episodes}; allowed: a "
                "number with episodes: to_threshold (the score: episodes until the moving "
                "average reaches it), else null",
            )
        if self.episodes == "all" and self.n is not None:
            raise Invalid(
                "n", f"found {describe(self.n)} with episodes: all; allowed: null (all episodes)"
            )
        return self

    def title(self, last_n: int) -> str:
        """The metric's name in tables, e.g. ``train steps, last 100`` or ``eval success``."""
        if self.label:
            return self.label
        if self.source == "eval":
            where = f" ({self.start} start)" if self.start else ""
            return f"eval {self.column}{where}"
        if self.episodes == "to_threshold":
            return (f"train episodes until the {self.window}-episode mean of {self.column} "
                    f"reaches {self.threshold:g}")  # fmt: skip
        span = {
            "last": f"last {self.n or last_n}",
            "first": f"first {self.n or last_n}",
            "all": "all episodes",
        }
        return f"train {self.column}, {span[self.episodes]}"


def shown(value: Any) -> str:
    """A wanted value for messages: ``fuzzy``, ``ou | param`` (a list: any of them)."""
    return " | ".join(map(str, value)) if isinstance(value, list) else str(value)


class Side:
    """One side of a comparison: config values, the evaluation's policy, or a constant."""

    def __init__(self, raw: dict[str, Any]) -> None:
        self.where = {k: v for k, v in raw.items() if k not in SIDE_KEYS}
        self.policy: str | None = raw.get("policy")
        self.value: float | None = raw.get("value")

    def text(self) -> str:
        """``reward.kind=fuzzy policy=mddpg`` or ``1.0``."""
        if self.value is not None:
            return f"the value {self.value:g}"
        items = [f"{k}={shown(v)}" for k, v in self.where.items()]
        if self.policy:
            items.append(f"policy={self.policy}")
        return " ".join(items) or "(the same runs)"


class Comparison(Schema):
    """Side ``a`` against side ``b`` on one metric, for every pair of variants that match."""

    label: str = ""
    metric: str | MetricSpec
    where: dict[str, Any] = {}  # values checked by _check (VALUE_HELP)
    a: dict[str, Any]
    b: dict[str, Any]
    expect: Literal["better", "not_worse"] = "better"
    margin: Num = pydantic.Field(default=0.0, ge=0)

    @model_validator(mode="after")
    def _check(self) -> Comparison:
        for name in ("where", "a", "b"):
            for key, value in getattr(self, name).items():
                if not _wanted(value):
                    raise Invalid(
                        f"{name}.{key}", f"found {describe(value)}; allowed: {VALUE_HELP}"
                    )
        for name in ("a", "b"):
            side = getattr(self, name)
            for key in SIDE_KEYS:
                if key in side and (side[key] is None or isinstance(side[key], list)):
                    raise Invalid(
                        f"{name}.{key}", f"found {describe(side[key])}; allowed: {_SIDE_HELP}"
                    )
            policy = side.get("policy")
            if policy is not None and policy not in POLICIES:
                raise Invalid(
                    f"{name}.policy",
                    f"found {describe(policy)}; allowed: {' | '.join(POLICIES)}"
                    + did_you_mean(policy, POLICIES),
                )
            if "value" in side:
                value = side["value"]
                if name == "a":
                    raise Invalid(
                        "a.value",
                        "found a constant on side a; allowed: a constant on side b only "
                        "(a is what the claim is about)",
                    )
                if not is_finite_number(value):
                    raise Invalid("b.value", f"found {describe(value)}; allowed: a finite number")
                if len(side) > 1:
                    others = ", ".join(k for k in side if k != "value")
                    raise Invalid(
                        "b",
                        f"found value with {others}; allowed: value alone (a constant), or "
                        "config keys and/or policy",
                    )
            for key in side:
                if key not in SIDE_KEYS and key in self.where:
                    raise Invalid(
                        f"{name}.{key}",
                        f"found {key} in both where and {name}; allowed: a key in where "
                        "(both sides) or in a side, not both",
                    )
        if Side(self.a).text() == Side(self.b).text():
            raise Invalid(
                "b",
                f"found the same selection as a ({Side(self.a).text()}); allowed: config "
                "values, a policy or a constant that differ from a's",
            )
        if self.expect == "better" and self.margin != 0:
            raise Invalid(
                "margin",
                f"found {describe(self.margin)} with expect: better; allowed: 0 (a margin "
                "belongs to expect: not_worse)",
            )
        return self

    def sides(self) -> tuple[Side, Side]:
        return Side(self.a), Side(self.b)


_SIDE_HELP = "policy: mddpg | p_controller; value: a number (side b only)"


def _scalar(value: Any) -> bool:
    if isinstance(value, float):
        return is_finite_number(value)
    return value is None or isinstance(value, str | int | bool)


def _wanted(value: Any) -> bool:
    """A config value to match: a scalar (numbers finite), or a non-empty list of them."""
    if isinstance(value, list):
        return bool(value) and all(_scalar(v) for v in value)
    return _scalar(value)


class Claim(Schema):
    """One claim of the paper: its statement and the comparisons that test it."""

    id: str = pydantic.Field(min_length=1)
    statement: str = pydantic.Field(min_length=1)
    figure: str = ""
    traces: Bool = False
    comparisons: list[Comparison] = pydantic.Field(min_length=1)


class ClaimsFile(Schema):
    """A claims file (``conf/report/claims/<name>.yaml``)."""

    description: str = ""
    metrics: dict[str, MetricSpec] = {}
    claims: list[Claim] = pydantic.Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> ClaimsFile:
        seen: dict[str, int] = {}
        for i, claim in enumerate(self.claims):
            if claim.id in seen:
                raise Invalid(
                    f"claims[{i}].id",
                    f"found '{claim.id}', already the id of claims[{seen[claim.id]}]; allowed: "
                    "an id of its own",
                )
            seen[claim.id] = i
            for j, comparison in enumerate(claim.comparisons):
                where = f"claims[{i}].comparisons[{j}]"
                metric = comparison.metric
                if isinstance(metric, str):
                    if metric not in self.metrics:
                        names = list(self.metrics)
                        raise Invalid(
                            f"{where}.metric",
                            f"found '{metric}', not a name in metrics:; allowed: "
                            f"{allowed_list(names) or '(metrics: is empty)'}, or a mapping "
                            f"(source, column, better, ...){did_you_mean(metric, names)}",
                        )
                    metric = self.metrics[metric]
                for side in ("a", "b"):
                    raw = getattr(comparison, side)
                    if "policy" in raw and metric.source != "eval":
                        raise Invalid(
                            f"{where}.{side}.policy",
                            f"found policy with a {metric.source} metric; allowed: policy only "
                            "with source: eval (a training run has one policy)",
                        )
        return self

    def metric_of(self, comparison: Comparison) -> MetricSpec:
        """A comparison's metric, its name resolved."""
        m = comparison.metric
        return self.metrics[m] if isinstance(m, str) else m


def load_claims(name: str | Path) -> tuple[ClaimsFile, str]:
    """The claims file ``name`` (a name in ``conf/report/claims/``, the user's folders first, or
    a path to a ``.yaml``) and its label for messages (its path)."""
    path = find_file("report/claims", name, "claims")
    label = _shown(path)
    raw = read_yaml(path, label)
    if not isinstance(raw, dict):
        raise ConfigError(
            label, "", f"found {describe(raw)}; allowed: a mapping with claims: (and metrics:)"
        )
    return validate(ClaimsFile, raw, label), label


def _shown(path: Path) -> str:
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)
