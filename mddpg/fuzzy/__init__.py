"""A zero-order Takagi-Sugeno fuzzy engine in pure numpy (the paper's Section III, Eq. 10).

Public API::

    system = load_rule_system("rules/reward/paper.yaml")   # a path, a name, a mapping/DictConfig
    system.inputs                                          # ('depth', 'dz', 'force', 'moment')
    system.evaluate({"depth": d, "dz": dz, "force": f, "moment": m})   # final output, ndarray
    system.evaluate_all({...})                             # every set's output

``load_rule_system("reward/paper")`` finds a table by name (the user's ``rules/`` first, then the
shipped ones). Terms are triangles, trapezoids, shoulders (the fast path) or curves
(:mod:`mddpg.fuzzy.curves`: Gaussian, bell, sigmoid, S, Z, pi; arrays through scikit-fuzzy). A
wrong table raises :class:`RuleTableError`, a :class:`mddpg.schema.ConfigError`.
"""

from mddpg.fuzzy.errors import RuleTableError, RuleTableNotFoundError, RuleTableWarning
from mddpg.fuzzy.loader import load_rule_system
from mddpg.fuzzy.membership import (
    Trapezoid,
    even_terms,
    left_shoulder,
    right_shoulder,
    triangle,
)
from mddpg.fuzzy.system import NoRuleFiredError, RuleSet, RuleSystem, Variable

__all__ = [
    "NoRuleFiredError",
    "RuleSet",
    "RuleSystem",
    "RuleTableError",
    "RuleTableNotFoundError",
    "RuleTableWarning",
    "Trapezoid",
    "Variable",
    "even_terms",
    "left_shoulder",
    "load_rule_system",
    "right_shoulder",
    "triangle",
]
