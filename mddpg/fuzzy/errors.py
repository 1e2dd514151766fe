"""The one error a wrong rule table raises, and the "did you mean" helper."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class RuleTableError(ValueError):
    """A rule table (YAML file or mapping) is wrong.

    The message names the source (file), the key path inside it, what was found and what is
    allowed, for example::

        rules/reward/paper.yaml: sets.force_moment.grid.rows: unknown input 'momnet'; allowed:
        depth, dz, force, moment (did you mean 'moment'?)
    """

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source = source
        self.key = key
        self.detail = message
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {message}")


def did_you_mean(name: object, allowed: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest allowed name, or ``""``."""
    matches = difflib.get_close_matches(str(name), list(allowed), n=1, cutoff=0.5)
    return f" (did you mean '{matches[0]}'?)" if matches else ""


def allowed_list(allowed: Iterable[str]) -> str:
    """Comma-separated list of allowed names, for messages."""
    return ", ".join(str(a) for a in allowed)
