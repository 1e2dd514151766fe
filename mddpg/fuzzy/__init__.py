"""A zero-order Takagi-Sugeno fuzzy engine in pure numpy (the paper's Section III, Eq. 10).

Public API::

    system = load_rule_system("rules/reward/paper.yaml")   # or a mapping / DictConfig
    system.inputs                                          # ('depth', 'dz', 'force', 'moment')
    system.evaluate({"depth": d, "dz": dz, "force": f, "moment": m})   # final output, ndarray
    system.evaluate_all({...})                             # every set's output
"""

from mddpg.fuzzy.errors import RuleTableError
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
    "Trapezoid",
    "Variable",
    "even_terms",
    "left_shoulder",
    "load_rule_system",
    "right_shoulder",
    "triangle",
]
