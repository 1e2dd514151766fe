"""What the analysis commands share: the check of input names against a rule table. The labels
of their configs in messages (``app_source``) live with the other Hydra glue in
:mod:`mddpg.config`."""

from __future__ import annotations

from collections.abc import Iterable

from mddpg.schema import ConfigError, allowed_list, did_you_mean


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
