"""``mddpg-eval-rules``: evaluate a rule table at given inputs and print every set's output."""

from __future__ import annotations

import hydra
import numpy as np
from omegaconf import DictConfig

from mddpg.analysis.rule_plots import midpoint_inputs
from mddpg.config import CONF_DIR, group_source, register_resolvers, to_plain
from mddpg.fuzzy import RuleSystem, RuleTableError, load_rule_system


def format_evaluation(system: RuleSystem, at: dict) -> str:
    """A table: one row per input point, the inputs then every set's output."""
    inputs = midpoint_inputs(system, {k: 0.0 for k in at}, key="at")  # validates names
    inputs.update({k: np.asarray(v, dtype=float) for k, v in at.items()})
    outputs = system.evaluate_all(inputs)
    arrays = np.broadcast_arrays(*(np.asarray(inputs[n]) for n in system.inputs), *outputs.values())
    names = [*(f"{n} [{system.unit(n)}]" for n in system.inputs), *outputs]
    width = max(12, *(len(n) for n in names))
    lines = [
        f"{system.source}: {system.description}".rstrip(": "),
        "  ".join(n.rjust(width) for n in names),
    ]
    for row in zip(*(a.ravel() for a in arrays), strict=True):
        lines.append("  ".join(f"{v:{width}.6g}" for v in row))
    return "\n".join(lines)


register_resolvers()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="eval_rules")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-eval-rules``."""
    try:
        system = load_rule_system(to_plain(cfg.rules), name=group_source("rules"))
        print(format_evaluation(system, to_plain(cfg.at) if cfg.at else {}))
    except (RuleTableError, ValueError) as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
