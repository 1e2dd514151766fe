"""What the analysis commands share: the label of their config in messages, the overrides the
user gave, and the check of input names against a rule table."""

from __future__ import annotations

from collections.abc import Iterable

from mddpg.schema import ConfigError, allowed_list, did_you_mean


def command_overrides() -> list[str]:
    """The command-line overrides of the running Hydra app (``hydra.*`` left out); ``[]``
    outside one."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return []
    return [str(o) for o in HydraConfig.get().overrides.task if not str(o).startswith("hydra.")]


def override_key(override: str) -> str:
    """The key of an override: ``+plot.x=1`` -> ``plot.x``, ``task@x=y`` -> ``task@x``."""
    return override.split("=", 1)[0].lstrip("+~")


def app_source(config_name: str, keys: Iterable[str] | None = None) -> str:
    """``conf/<config_name>.yaml``, followed by the overrides given for ``keys`` (all when
    ``None``): the source named in the app's error messages."""
    wanted = tuple(keys) if keys is not None else None
    given = [
        o
        for o in command_overrides()
        if wanted is None or any(_under(override_key(o), k) for k in wanted)
    ]
    label = f"conf/{config_name}.yaml"
    return f"{label} with overrides {' '.join(given)}" if given else label


def _under(key: str, prefix: str) -> bool:
    return key == prefix or key.startswith((f"{prefix}.", f"{prefix}@", f"{prefix}["))


def check_names(
    names: Iterable[str], allowed: Iterable[str], source: str, key: str, what: str
) -> None:
    """Every name one of ``allowed``, else one :class:`ConfigError` for the first that is not:
    ``<source>: <key>.<name>: not <what>; allowed: ... (did you mean ...?)``."""
    allowed = list(allowed)
    for name in names:
        if name not in allowed:
            raise ConfigError(
                source,
                f"{key}.{name}" if key else str(name),
                f"not {what}; allowed: {allowed_list(allowed)}{did_you_mean(name, allowed)}",
            )
