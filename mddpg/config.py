"""Where the project's configs live, and the small Hydra glue every command shares.

The Hydra apps compose ``conf/`` (primary configs) with ``rules/`` (rule tables, the config group
``rules``): the repository root is put on Hydra's search path through the ``mddpg_root`` resolver
used in each primary config (``hydra.searchpath: [file://${mddpg_root:}]``).
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

REPO_ROOT = Path(__file__).resolve().parents[1]
CONF_DIR = REPO_ROOT / "conf"
RULES_DIR = REPO_ROOT / "rules"


def register_resolvers() -> None:
    """Register the ``mddpg_root`` and ``mddpg_or`` resolvers (idempotent)."""
    if not OmegaConf.has_resolver("mddpg_root"):
        OmegaConf.register_new_resolver("mddpg_root", lambda: str(REPO_ROOT))
    if not OmegaConf.has_resolver("mddpg_or"):  # the first value that is set: ${mddpg_or:${a},b}
        OmegaConf.register_new_resolver("mddpg_or", lambda value, default: value or default)


def group_source(group: str, package: str | None = None) -> str:
    """Label naming the file a config group was composed from, for error messages.

    ``group_source("rules")`` gives e.g. ``"rules/reward/paper.yaml"``, followed by the
    command-line overrides that touched it (``"... with overrides rules.sets.x.and=min"``).
    Outside a Hydra app it returns ``"<group>"``.
    """
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return f"<{group}>"
    hc = HydraConfig.get()
    choices = hc.runtime.choices
    choice = choices.get(f"{group}@{package}") if package else None
    choice = choice or choices.get(group)
    label = f"{group}/{choice}.yaml" if choice else f"<{group}>"
    prefix = f"{package or group}."
    touched = [o for o in hc.overrides.task if o.lstrip("+~").startswith(prefix)]
    if touched:
        label += " with overrides " + " ".join(touched)
    return label


def to_plain(cfg: DictConfig) -> dict:
    """A resolved plain-dict copy of a config node."""
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
