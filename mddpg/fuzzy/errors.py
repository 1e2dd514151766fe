"""The errors a wrong rule table raises (a :class:`mddpg.schema.ConfigError`), and its warning.

``did_you_mean`` and ``allowed_list`` are the project's ones (:mod:`mddpg.schema`), importable
from here as well.
"""

from __future__ import annotations

from mddpg.resources import ConfigNotFoundError
from mddpg.schema import ConfigError, allowed_list, did_you_mean

__all__ = [
    "RuleEvaluationError",
    "RuleTableError",
    "RuleTableNotFoundError",
    "RuleTableWarning",
    "allowed_list",
    "did_you_mean",
]


class RuleTableError(ConfigError):
    """A rule table (YAML file or mapping) is wrong: ``<source>: <key>: <message>``.

    The message names what was found and what is allowed, for example::

        rules/reward/paper.yaml: sets.force_moment.grid.rows: unknown input 'momnet'; allowed:
        depth, dz, force, moment (did you mean 'moment'?)
    """


class RuleTableNotFoundError(RuleTableError, ConfigNotFoundError):
    """A table path or name that matches no file (the message lists where it looked)."""


class RuleEvaluationError(ValueError):
    """An input a loaded table does not cover, met while evaluating it: no rule of a set fires
    (a ``partial`` table with a gap and no ``no_rule_fires``), or an input outside its universe
    with ``options.out_of_range: raise``. A table mistake found at run time; the message names
    the table's file and the set or input."""


class RuleTableWarning(UserWarning):
    """A table that loads but probably does not mean what it says (same one-line layout)."""
