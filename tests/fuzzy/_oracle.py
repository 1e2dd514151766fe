"""An independent oracle: a rule table (the raw mapping, not our loader's objects) rebuilt as a
cascade of pyfuzzylite Takagi-Sugeno engines.

Each rule set becomes one ``fl.Engine``: input variables with the same universes (``lock_range``
clips like our ``out_of_range: clamp``), the same trapezoid/triangle terms (a shoulder is an
``fl.Trapezoid`` with infinite corners, which pyfuzzylite treats as 1 beyond the peak), one
``fl.Constant`` output term per rule holding the scaled consequent, conjunction
``AlgebraicProduct`` or ``Minimum``, no aggregation and a ``WeightedAverage`` defuzzifier. The
cascade evaluates the engines whose inputs are known, in turn, feeding each output to later ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import fuzzylite as fl
import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "rules" / "reward" / "paper.yaml"
AUTHORS = REPO / "rules" / "reward" / "authors_code.yaml"

Corners = tuple[float, float, float, float]


def read_table(path: Path) -> dict[str, Any]:
    """The raw YAML table as plain Python data."""
    with open(path) as f:
        return yaml.safe_load(f)


def term_corners(spec: Any, lo: float, hi: float) -> dict[str, Corners]:
    """Term name -> trapezoid corners ``(a, b, c, d)``, read from a table's ``terms`` entry."""
    if isinstance(spec, Mapping) and "even" in spec:
        names = list(spec["even"])
        shoulders = spec.get("shoulders", True)
        n = len(names)
        step = (hi - lo) / (n - 1)
        peaks = [lo + k * step for k in range(n)]
        peaks[-1] = hi
        out: dict[str, Corners] = {}
        for k, name in enumerate(names):
            left = peaks[max(k - 1, 0)]
            right = peaks[min(k + 1, n - 1)]
            a, b, c, d = left, peaks[k], peaks[k], right
            if shoulders and k == 0:
                a = b = -math.inf
            if shoulders and k == n - 1:
                c = d = math.inf
            out[name] = (a, b, c, d)
        return out
    out = {}
    for name, shape in spec.items():
        if isinstance(shape, Mapping):
            ((kind, pts),) = shape.items()
            if kind == "left_shoulder":
                out[name] = (-math.inf, -math.inf, pts[0], pts[1])
            elif kind == "right_shoulder":
                out[name] = (pts[0], pts[1], math.inf, math.inf)
            elif kind == "triangle":
                out[name] = (pts[0], pts[1], pts[1], pts[2])
            else:
                out[name] = tuple(pts)  # type: ignore[assignment]
        elif len(shape) == 3:
            out[name] = (shape[0], shape[1], shape[1], shape[2])
        else:
            out[name] = tuple(shape)  # type: ignore[assignment]
    return out


def set_rules(spec: Mapping[str, Any], variables: Mapping[str, Any]) -> tuple[list, list]:
    """``(inputs, [(term per input, consequent), ...])`` of one set (grid or rule list)."""
    if "grid" in spec:
        g = spec["grid"]
        rows, cols = g["rows"], g["cols"]
        row_terms = g.get("row_terms") or list(_terms_of(variables[rows]))
        col_terms = g.get("col_terms") or list(_terms_of(variables[cols]))
        rules = [
            ((row_terms[i], col_terms[j]), value)
            for i, row in enumerate(g["values"])
            for j, value in enumerate(row)
            if value is not None
        ]
        return [rows, cols], rules
    inputs = list(spec["inputs"])
    rules = [(tuple(r["if"][v] for v in inputs), r["then"]) for r in spec["rules"]]
    return inputs, rules


def _terms_of(var_spec: Mapping[str, Any]) -> list[str]:
    terms = var_spec["terms"]
    return list(terms["even"]) if "even" in terms else list(terms)


def set_scale(spec: Mapping[str, Any]) -> float:
    if "divide_by" in spec:
        return 1.0 / spec["divide_by"]
    return float(spec.get("scale", 1.0))


class FuzzyliteCascade:
    """A table as pyfuzzylite engines; call with name -> array, get set name -> array."""

    def __init__(self, table: Mapping[str, Any], and_op: str | None = None) -> None:
        self.variables = table["variables"]
        self.sets = table["sets"]
        self.inputs = [v for v in self.variables if v not in self.sets]
        self.engines: dict[str, fl.Engine] = {}
        self.n_rules = 0
        for name, spec in self.sets.items():
            self.engines[name] = self._engine(name, spec, and_op or spec.get("and", "product"))

    def _engine(self, name: str, spec: Mapping[str, Any], and_op: str) -> fl.Engine:
        inputs, rules = set_rules(spec, self.variables)
        engine = fl.Engine(name=name)
        for v in inputs:
            lo, hi = (float(u) for u in self.variables[v]["universe"])
            corners = term_corners(self.variables[v]["terms"], lo, hi)
            terms = []
            for term, (a, b, c, d) in corners.items():
                if b == c and math.isfinite(a) and math.isfinite(d):
                    terms.append(fl.Triangle(term, a, b, d))
                else:
                    terms.append(fl.Trapezoid(term, a, b, c, d))
            engine.input_variables.append(
                fl.InputVariable(name=v, minimum=lo, maximum=hi, lock_range=True, terms=terms)
            )
        scale = set_scale(spec)
        no_fire = spec.get("no_rule_fires", "error")
        out = fl.OutputVariable(
            name="fl_out",
            minimum=-math.inf,
            maximum=math.inf,
            aggregation=None,
            defuzzifier=fl.WeightedAverage("TakagiSugeno"),
            default_value=math.nan if no_fire == "error" else float(no_fire),
            terms=[fl.Constant(f"r{k}", float(c) * scale) for k, (_, c) in enumerate(rules)],
        )
        engine.output_variables.append(out)
        conjunction = {"product": fl.AlgebraicProduct(), "min": fl.Minimum()}[and_op]
        block = fl.RuleBlock(
            name="rules", conjunction=conjunction, implication=None, activation=fl.General()
        )
        for k, (terms, _) in enumerate(rules):
            cond = " and ".join(f"{v} is {t}" for v, t in zip(inputs, terms, strict=True))
            block.rules.append(fl.Rule.create(f"if {cond} then fl_out is r{k}", engine))
        engine.rule_blocks.append(block)
        self.n_rules += len(rules)
        return engine

    def __call__(self, inputs: Mapping[str, Any]) -> dict[str, np.ndarray]:
        arrays = np.broadcast_arrays(*(np.asarray(inputs[n], dtype=float) for n in self.inputs))
        shape = arrays[0].shape
        known = {n: a.ravel().copy() for n, a in zip(self.inputs, arrays, strict=True)}
        results: dict[str, np.ndarray] = {}
        pending = list(self.engines)
        while pending:
            ready = [
                n for n in pending if all(v.name in known for v in self.engines[n].input_variables)
            ]
            assert ready, f"cascade stuck at {pending}"
            for name in ready:
                engine = self.engines[name]
                for var in engine.input_variables:
                    var.value = known[var.name]
                with np.errstate(all="ignore"):  # pyfuzzylite evaluates every np.where branch
                    engine.process()
                value = np.array(engine.output_variable("fl_out").value, dtype=float)
                known[name] = value.reshape(-1) if value.size > 1 else value.reshape(1)
                results[name] = known[name].reshape(shape)
                pending.remove(name)
        return results
