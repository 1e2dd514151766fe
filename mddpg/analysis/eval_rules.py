"""``mddpg-eval-rules``: evaluate a rule table at given inputs and print every set's output.

    mddpg-eval-rules 'at={depth: 10, dz: 1.2, force: 20, moment: 0.5}'
    mddpg-eval-rules 'at={depth: [0, 20, 40], dz: 1.2}' fill=mid   # force, moment held mid-universe

Every crisp input of the table must be given in ``at`` (a number, or a list of numbers: one row
per entry), unless ``fill=mid`` holds the missing ones at the middle of their universe; the
filled inputs and their values are printed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
from omegaconf import DictConfig
from pydantic import model_validator

from mddpg.analysis.app import check_names
from mddpg.cli import hydra_app
from mddpg.config import app_source, group_source, to_plain
from mddpg.fuzzy import RuleSystem, load_rule_system
from mddpg.schema import ConfigError, Invalid, Schema, describe, is_finite_number, validate

FILL_MODES = ("mid",)


class EvalRulesAppSchema(Schema):
    """The composed config of ``mddpg-eval-rules`` (``conf/eval_rules.yaml``).

    ``rules`` is the rule table (checked by its loader); ``at`` maps input names to a number or
    a list of numbers (lists longer than one all of one length); ``fill`` is ``null`` (every
    input must be given) or ``mid``.
    """

    rules: dict[str, Any]
    at: dict[str, Any] | None = None
    fill: Literal["mid"] | None = None

    @model_validator(mode="after")
    def _check(self) -> EvalRulesAppSchema:
        lengths: dict[str, int] = {}
        for name, value in (self.at or {}).items():
            values = value if isinstance(value, list) else [value]
            if not values:
                raise Invalid(f"at.{name}", "found an empty list; allowed: a number or a list")
            for v in values:
                if not is_finite_number(v):
                    raise Invalid(
                        f"at.{name}",
                        f"found {describe(v)}; allowed: a finite number or a list of them",
                    )
            if isinstance(value, list) and len(value) > 1:
                lengths[name] = len(value)
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{k}: {n}" for k, n in lengths.items())
            raise Invalid(
                "at",
                f"found lists of different lengths ({shown}); allowed: lists of one length "
                "(one row per entry) and single numbers",
            )
        return self


def complete_inputs(
    system: RuleSystem, at: Mapping[str, Any], fill: str | None, source: str
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The inputs of ``system`` from ``at`` (name -> number or list), and those filled.

    Unknown names are a :class:`ConfigError` (``at.<name>``, with "did you mean"); missing
    inputs are one naming them and the table's inputs, unless ``fill="mid"`` holds them at the
    middle of their universe. Returns (inputs as arrays, {filled name: value}).
    """
    check_names(at, system.inputs, source, "at", f"an input of {system.source}")
    missing = [n for n in system.inputs if n not in at]
    if missing and fill is None:
        raise ConfigError(
            source,
            "at",
            f"missing input(s) {', '.join(missing)}; {system.source} takes "
            f"{', '.join(system.inputs)}: give every one (e.g. 'at={{"
            + ", ".join(f"{n}: {_mid(system, n):g}" for n in system.inputs)
            + "}'), or add fill=mid to hold the missing ones at the middle of their universe",
        )
    if fill not in (None, *FILL_MODES):
        raise ConfigError(source, "fill", f"found {describe(fill)}; allowed: null, mid")
    filled = {n: _mid(system, n) for n in missing}
    inputs = {n: np.asarray(at[n] if n in at else filled[n], dtype=float) for n in system.inputs}
    return inputs, filled


def _mid(system: RuleSystem, name: str) -> float:
    lo, hi = system.variables[name].universe
    return (lo + hi) / 2


def format_evaluation(
    system: RuleSystem, at: Mapping[str, Any], fill: str | None = None, source: str = "<at>"
) -> str:
    """A table: one row per input point, the inputs then every set's output (see
    :func:`complete_inputs` for ``at`` and ``fill``); a line names the filled inputs."""
    inputs, filled = complete_inputs(system, at, fill, source)
    outputs = system.evaluate_all(inputs)
    arrays = np.broadcast_arrays(*(inputs[n] for n in system.inputs), *outputs.values())
    names = [*(f"{n} [{system.unit(n)}]" for n in system.inputs), *outputs]
    width = max(12, *(len(n) for n in names))
    lines = [f"{system.source}: {system.description}".rstrip(": ")]
    if filled:
        held = ", ".join(f"{n} = {v:g} {system.unit(n)}".rstrip() for n, v in filled.items())
        lines.append(f"filled with the middle of their universe (fill=mid): {held}")
    lines.append("  ".join(n.rjust(width) for n in names))
    for row in zip(*(a.ravel() for a in arrays), strict=True):
        lines.append("  ".join(f"{v:{width}.6g}" for v in row))
    return "\n".join(lines)


@hydra_app("eval_rules", schema=EvalRulesAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-eval-rules``."""
    try:
        c = validate(EvalRulesAppSchema, to_plain(cfg), app_source("eval_rules"))
        system = load_rule_system(c.rules, name=group_source("rules"))
        print(format_evaluation(system, c.at or {}, c.fill, app_source("eval_rules", ("at",))))
    except ConfigError as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
