"""Read a rule table (YAML file or mapping), check every part of it, and build a RuleSystem.

The table's shape (see ``rules/reward/paper.yaml`` for a full example)::

    description: free text                      # optional
    options: {out_of_range: clamp}              # optional: clamp (default) | raise
    output: reward                              # optional when one set feeds no other
    variables:
      depth:                                    # a crisp input ...
        unit: mm
        universe: [0, 40]
        terms:                                  # in order; each one of:
          VB: {left_shoulder: [0, 10]}          #   1 up to 0, 0 from 10
          B: [0, 10, 20]                        #   triangle [a, b, c]
          N: [10, 20, 20, 30]                   #   trapezoid [a, b, c, d]
          VG: {right_shoulder: [30, 40]}        #   0 up to 30, 1 from 40
        # or: terms: {even: [VB, B, N, G, VG], shoulders: true}
      translation_depth: {...}                  # ... or a set's output feeding a later set
    sets:
      translation_depth:
        and: product                            # product (Eq. 10) | min
        scale: 1.0                              # or divide_by: -4
        no_rule_fires: error                    # error (default) | a number
        partial: false                          # true: missing cells/rules allowed
        grid:                                   # a two-input set, read like Fig. 4
          rows: depth
          cols: dz
          row_terms: [VB, B, N, G, VG]          # optional, default: the variable's order
          col_terms: [VB, B, N, G, VG]
          values: [[...], ...]                  # rows x cols; null = no rule (partial only)
      other_set:                                # any number of inputs: a list of rules
        inputs: [a, b, c]
        rules:
          - {if: {a: VB, b: N, c: G}, then: -0.5}

Every mistake raises :class:`RuleTableError` naming the source, the key path, what was found and
what is allowed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.fuzzy.errors import RuleTableError, allowed_list, did_you_mean
from mddpg.fuzzy.membership import (
    Trapezoid,
    even_terms,
    left_shoulder,
    right_shoulder,
    triangle,
)
from mddpg.fuzzy.system import AND_OPERATORS, OUT_OF_RANGE, RuleSet, RuleSystem, Variable

TOP_KEYS = ("description", "source", "options", "output", "variables", "sets")
OPTION_KEYS = ("out_of_range",)
VARIABLE_KEYS = ("unit", "universe", "terms", "description")
SET_KEYS = (
    "and",
    "scale",
    "divide_by",
    "no_rule_fires",
    "partial",
    "grid",
    "inputs",
    "rules",
    "description",
)
GRID_KEYS = ("rows", "cols", "row_terms", "col_terms", "values")
RULE_KEYS = ("if", "then")
SHAPE_KEYS = ("left_shoulder", "right_shoulder", "triangle", "trapezoid")
EVEN_KEYS = ("even", "shoulders")


def load_rule_system(source: str | Path | Mapping[str, Any], name: str | None = None) -> RuleSystem:
    """Build a :class:`RuleSystem` from a YAML file path or a mapping (dict or DictConfig).

    ``name`` labels the source in error messages (default: the path, or ``<mapping>``).
    """
    if isinstance(source, (str, Path)):
        path = Path(source)
        label = name or str(path)
        table = _read_yaml(path, label)
    else:
        label = name or "<mapping>"
        table = _to_plain(source)
    return TableReader(label).read(table)


def _read_yaml(path: Path, label: str) -> dict[str, Any]:
    if not path.is_file():
        raise RuleTableError(label, "", "file not found")
    import yaml

    try:
        from omegaconf import OmegaConf

        data = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    except yaml.YAMLError as exc:  # OmegaConf uses PyYAML underneath
        raise RuleTableError(label, "", f"YAML does not parse: {exc}") from None
    except Exception as exc:  # omegaconf errors (interpolation, ...)
        raise RuleTableError(label, "", f"cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise RuleTableError(label, "", f"expected a mapping at the top, found {_kind(data)}")
    return data


def _to_plain(source: Mapping[str, Any]) -> dict[str, Any]:
    try:
        from omegaconf import DictConfig, OmegaConf

        if isinstance(source, DictConfig):
            return OmegaConf.to_container(source, resolve=True)  # type: ignore[return-value]
    except ImportError:  # pragma: no cover - omegaconf is a dependency
        pass
    return dict(source)


def _kind(value: object) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, str):
        return f"the text '{value}'"
    if isinstance(value, (int, float)):
        return f"the number {value}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, Sequence):
        return f"a list of {len(value)}"
    return type(value).__name__


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class TableReader:
    """Checks one table, collecting the key path for messages."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, key: str, message: str) -> RuleTableError:
        return RuleTableError(self.source, key, message)

    # ------------------------------------------------------------------ generic checks
    def keys(
        self, mapping: object, key: str, allowed: Sequence[str], required: Sequence[str] = ()
    ) -> dict[str, Any]:
        if not isinstance(mapping, Mapping):
            raise self.error(key, f"expected a mapping, found {_kind(mapping)}")
        for k in mapping:
            if k not in allowed:
                raise self.error(
                    f"{key}.{k}" if key else str(k),
                    f"unknown key; allowed: {allowed_list(allowed)}{did_you_mean(k, allowed)}",
                )
        for k in required:
            if k not in mapping:
                raise self.error(key, f"missing key '{k}'")
        return dict(mapping)

    def number(self, value: object, key: str) -> float:
        if not _is_number(value):
            raise self.error(key, f"expected a number, found {_kind(value)}")
        return float(value)  # type: ignore[arg-type]

    def name_in(self, value: object, key: str, allowed: Sequence[str], what: str) -> str:
        if not isinstance(value, str) or value not in allowed:
            raise self.error(
                key,
                f"unknown {what} {value!r}; allowed: {allowed_list(allowed)}"
                f"{did_you_mean(value, allowed)}",
            )
        return value

    # ------------------------------------------------------------------ the table
    def read(self, table: Mapping[str, Any]) -> RuleSystem:
        table = self.keys(table, "", TOP_KEYS, required=("variables", "sets"))
        options = self.keys(table.get("options") or {}, "options", OPTION_KEYS)
        out_of_range = self.name_in(
            options.get("out_of_range", "clamp"), "options.out_of_range", OUT_OF_RANGE, "option"
        )
        raw_vars = self.keys(table["variables"], "variables", list(table["variables"] or {}))
        if not raw_vars:
            raise self.error("variables", "no variables defined")
        variables = {str(n): self.variable(str(n), v) for n, v in raw_vars.items()}
        raw_sets = table["sets"]
        if not isinstance(raw_sets, Mapping) or not raw_sets:
            raise self.error("sets", f"expected a mapping of rule sets, found {_kind(raw_sets)}")
        sets = {str(n): self.rule_set(str(n), s, variables) for n, s in raw_sets.items()}
        order = self.dependency_order(sets)
        self.check_all_used(variables, sets)
        output = self.output_name(table.get("output"), sets)
        self.check_cascade_ranges(sets, variables)
        description = str(table.get("description", "") or "")
        return RuleSystem(
            variables=variables,
            sets={n: sets[n] for n in order},
            output=output,
            out_of_range=out_of_range,
            source=self.source,
            description=description,
        )

    # ------------------------------------------------------------------ variables
    def variable(self, name: str, spec: object) -> Variable:
        key = f"variables.{name}"
        spec = self.keys(spec, key, VARIABLE_KEYS, required=("universe", "terms"))
        universe = spec["universe"]
        if not isinstance(universe, Sequence) or isinstance(universe, str) or len(universe) != 2:
            raise self.error(f"{key}.universe", f"expected [low, high], found {_kind(universe)}")
        lo = self.number(universe[0], f"{key}.universe[0]")
        hi = self.number(universe[1], f"{key}.universe[1]")
        if not lo < hi:
            raise self.error(f"{key}.universe", f"low must be below high, found [{lo:g}, {hi:g}]")
        terms = self.terms(key, spec["terms"], lo, hi)
        self.check_coverage(key, terms, lo, hi)
        return Variable(name=name, unit=str(spec.get("unit", "-")), universe=(lo, hi), terms=terms)

    def terms(self, key: str, spec: object, lo: float, hi: float) -> dict[str, Trapezoid]:
        key = f"{key}.terms"
        even = spec.get("even") if isinstance(spec, Mapping) else None
        if (
            isinstance(even, Sequence)
            and not isinstance(even, str)
            and not any(_is_number(n) or isinstance(n, Mapping) for n in even)
        ):  # the shorthand; a term named 'even' has breakpoints or a shape mapping as its value
            spec = self.keys(spec, key, EVEN_KEYS)
            names = spec["even"]
            if not isinstance(names, Sequence) or isinstance(names, str) or len(names) < 2:
                raise self.error(
                    f"{key}.even", f"expected a list of 2 or more term names, found {_kind(names)}"
                )
            names = [self.term_name(n, f"{key}.even") for n in names]
            self.unique(names, f"{key}.even", "term")
            shoulders = spec.get("shoulders", True)
            if not isinstance(shoulders, bool):
                raise self.error(
                    f"{key}.shoulders", f"expected true or false, found {_kind(shoulders)}"
                )
            return even_terms(names, lo, hi, shoulders)
        if not isinstance(spec, Mapping) or not spec:
            raise self.error(key, f"expected a mapping of term name -> shape, found {_kind(spec)}")
        return {self.term_name(n, key): self.shape(f"{key}.{n}", s) for n, s in spec.items()}

    def term_name(self, name: object, key: str) -> str:
        if not isinstance(name, str) or not name:
            raise self.error(
                key,
                f"a term name must be text, found {_kind(name)} (quote names "
                "such as 'no', 'on' or 'yes' in YAML)",
            )
        return name

    def shape(self, key: str, spec: object) -> Trapezoid:
        if isinstance(spec, Mapping):
            spec = self.keys(spec, key, SHAPE_KEYS)
            if len(spec) != 1:
                raise self.error(key, f"give exactly one of {allowed_list(SHAPE_KEYS)}")
            kind, points = next(iter(spec.items()))
            sizes = {"left_shoulder": 2, "right_shoulder": 2, "triangle": 3, "trapezoid": 4}
            pts = self.points(f"{key}.{kind}", points, sizes[kind])
            if kind == "left_shoulder":
                return left_shoulder(*pts)
            if kind == "right_shoulder":
                return right_shoulder(*pts)
            return triangle(*pts) if kind == "triangle" else Trapezoid(*pts)
        if isinstance(spec, Sequence) and not isinstance(spec, str) and len(spec) in (3, 4):
            pts = self.points(key, spec, len(spec))
            return triangle(*pts) if len(pts) == 3 else Trapezoid(*pts)
        raise self.error(
            key,
            f"expected a triangle [a, b, c], a trapezoid [a, b, c, d] or "
            f"{{left_shoulder: [peak, zero]}} / {{right_shoulder: [zero, peak]}}, "
            f"found {_kind(spec)}",
        )

    def points(self, key: str, points: object, size: int) -> list[float]:
        if not isinstance(points, Sequence) or isinstance(points, str) or len(points) != size:
            raise self.error(key, f"expected {size} breakpoints, found {_kind(points)}")
        pts = [self.number(p, f"{key}[{i}]") for i, p in enumerate(points)]
        if any(a > b for a, b in itertools.pairwise(pts)):
            raise self.error(
                key, f"breakpoints out of order: {pts}; they must not decrease (a <= b <= c)"
            )
        if size == 2 and pts[0] == pts[1]:
            pass  # a vertical shoulder edge is allowed
        return pts

    def check_coverage(self, key: str, terms: dict[str, Trapezoid], lo: float, hi: float) -> None:
        """Every point of [lo, hi] must have a positive membership in some term.

        The memberships are piecewise linear between breakpoints, so testing each breakpoint and
        each segment's midpoint is exact.
        """
        cuts = sorted(
            {lo, hi, *(p for t in terms.values() for p in t.breakpoints() if lo < p < hi)}
        )
        probes = cuts + [(a + b) / 2 for a, b in itertools.pairwise(cuts)]
        for x in sorted(probes):
            if max(t.scalar(x) for t in terms.values()) <= 0.0:
                left = max((c for c in cuts if c < x), default=lo)
                right = min((c for c in cuts if c > x), default=hi)
                gap = f"x = {x:g}" if x in cuts else f"({left:g}, {right:g})"
                raise self.error(
                    f"{key}.terms",
                    f"the terms leave {gap} of the universe [{lo:g}, {hi:g}] uncovered (no term "
                    "has a membership above 0 there); widen a term or add one",
                )

    # ------------------------------------------------------------------ rule sets
    def rule_set(self, name: str, spec: object, variables: dict[str, Variable]) -> RuleSet:
        key = f"sets.{name}"
        spec = self.keys(spec, key, SET_KEYS)
        and_op = self.name_in(
            spec.get("and", "product"), f"{key}.and", AND_OPERATORS, "AND operator"
        )
        if "scale" in spec and "divide_by" in spec:
            raise self.error(key, "give 'scale' or 'divide_by', not both")
        scale = 1.0
        if "scale" in spec:
            scale = self.number(spec["scale"], f"{key}.scale")
        if "divide_by" in spec:
            divisor = self.number(spec["divide_by"], f"{key}.divide_by")
            if divisor == 0:
                raise self.error(f"{key}.divide_by", "must not be 0")
            scale = 1.0 / divisor
        no_fire_raw = spec.get("no_rule_fires", "error")
        no_fire = None if no_fire_raw == "error" else None
        if no_fire_raw != "error":
            if not _is_number(no_fire_raw):
                raise self.error(
                    f"{key}.no_rule_fires",
                    f"expected 'error' or a number, found {_kind(no_fire_raw)}",
                )
            no_fire = float(no_fire_raw)
        partial = spec.get("partial", False)
        if not isinstance(partial, bool):
            raise self.error(f"{key}.partial", f"expected true or false, found {_kind(partial)}")
        if ("grid" in spec) == ("rules" in spec):
            raise self.error(
                key,
                "give either 'grid' (two inputs, read like Fig. 4) or "
                "'inputs' and 'rules' (any number of inputs)",
            )
        if "grid" in spec:
            if "inputs" in spec:
                raise self.error(f"{key}.inputs", "a grid names its inputs in 'rows' and 'cols'")
            inputs, ante, cons, grid = self.grid(key, spec["grid"], variables, partial, name)
        else:
            inputs, ante, cons = self.rules(key, spec, variables, partial, name)
            grid = None
        return RuleSet(
            name=name,
            inputs=inputs,
            antecedents=ante,
            consequents=cons,
            and_op=and_op,
            scale=scale,
            no_rule_fires=no_fire,
            grid=grid,
        )

    def input_variable(
        self, value: object, key: str, variables: dict[str, Variable], set_name: str
    ) -> Variable:
        name = self.name_in(value, key, list(variables), "input")
        if name == set_name:
            raise self.error(key, f"set '{set_name}' cannot take its own output as an input")
        return variables[name]

    def term_list(self, value: object, key: str, var: Variable) -> list[str]:
        if value is None:
            return list(var.term_names)
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise self.error(key, f"expected a list of term names, found {_kind(value)}")
        names = [
            self.name_in(t, f"{key}[{i}]", var.term_names, f"term of '{var.name}'")
            for i, t in enumerate(value)
        ]
        self.unique(names, key, "term")
        return names

    def unique(self, names: Sequence[str], key: str, what: str) -> None:
        seen: set[str] = set()
        for n in names:
            if n in seen:
                raise self.error(key, f"{what} '{n}' is listed twice")
            seen.add(n)

    def grid(
        self, key: str, spec: object, variables: dict[str, Variable], partial: bool, set_name: str
    ) -> tuple[tuple[str, str], np.ndarray, np.ndarray, np.ndarray | None]:
        key = f"{key}.grid"
        spec = self.keys(spec, key, GRID_KEYS, required=("rows", "cols", "values"))
        row_var = self.input_variable(spec["rows"], f"{key}.rows", variables, set_name)
        col_var = self.input_variable(spec["cols"], f"{key}.cols", variables, set_name)
        if row_var.name == col_var.name:
            raise self.error(f"{key}.cols", f"rows and cols both name '{row_var.name}'")
        row_terms = self.term_list(spec.get("row_terms"), f"{key}.row_terms", row_var)
        col_terms = self.term_list(spec.get("col_terms"), f"{key}.col_terms", col_var)
        values = spec["values"]
        vkey = f"{key}.values"
        if not isinstance(values, Sequence) or isinstance(values, str):
            raise self.error(vkey, f"expected a list of rows, found {_kind(values)}")
        if len(values) != len(row_terms):
            raise self.error(
                vkey,
                f"grid has {len(values)} rows; expected {len(row_terms)}, "
                f"one per term of '{row_var.name}' ({allowed_list(row_terms)})",
            )
        ante: list[tuple[int, int]] = []
        cons: list[float] = []
        for i, row in enumerate(values):
            if not isinstance(row, Sequence) or isinstance(row, str) or len(row) != len(col_terms):
                raise self.error(
                    f"{vkey}[{i}]",
                    f"row '{row_terms[i]}' has {_kind(row)}; expected {len(col_terms)} values, one "
                    f"per term of '{col_var.name}' ({allowed_list(col_terms)})",
                )
            for j, cell in enumerate(row):
                ckey = (
                    f"{vkey}[{i}][{j}] ({row_var.name}={row_terms[i]}, {col_var.name}="
                    f"{col_terms[j]})"
                )
                if cell is None:
                    if not partial:
                        raise self.error(
                            ckey,
                            "empty cell in a complete grid; fill it or set "
                            "'partial: true' on the set",
                        )
                    continue
                cons.append(self.number(cell, ckey))
                ante.append(
                    (row_var.term_names.index(row_terms[i]), col_var.term_names.index(col_terms[j]))
                )
        if not cons:
            raise self.error(vkey, "the grid has no rules")
        self.check_complete(key, [row_var, col_var], row_terms, col_terms, partial)
        ante_arr = np.array(ante, dtype=np.intp)
        cons_arr = np.array(cons)
        full = None
        if len(cons) == len(row_var.terms) * len(col_var.terms):
            full = np.zeros((len(row_var.terms), len(col_var.terms)))
            full[ante_arr[:, 0], ante_arr[:, 1]] = cons_arr
        return (row_var.name, col_var.name), ante_arr, cons_arr, full

    def check_complete(
        self,
        key: str,
        inputs: list[Variable],
        row_terms: list[str],
        col_terms: list[str],
        partial: bool,
    ) -> None:
        if partial:
            return
        for var, listed, side in (
            (inputs[0], row_terms, "row_terms"),
            (inputs[1], col_terms, "col_terms"),
        ):
            missing = [t for t in var.term_names if t not in listed]
            if missing:
                raise self.error(
                    f"{key}.{side}",
                    f"incomplete grid: no {side[:3]} for term(s) "
                    f"{allowed_list(missing)} of '{var.name}'; add "
                    "them or set 'partial: true' on the set",
                )

    def rules(
        self,
        key: str,
        spec: dict[str, Any],
        variables: dict[str, Variable],
        partial: bool,
        set_name: str,
    ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        if "inputs" not in spec:
            raise self.error(key, "missing key 'inputs' (the list of the rules' inputs)")
        raw_inputs = spec["inputs"]
        if not isinstance(raw_inputs, Sequence) or isinstance(raw_inputs, str) or not raw_inputs:
            raise self.error(
                f"{key}.inputs", f"expected a list of input names, found {_kind(raw_inputs)}"
            )
        inputs = [
            self.input_variable(v, f"{key}.inputs[{i}]", variables, set_name)
            for i, v in enumerate(raw_inputs)
        ]
        names = [v.name for v in inputs]
        self.unique(names, f"{key}.inputs", "input")
        rules = spec["rules"]
        if not isinstance(rules, Sequence) or isinstance(rules, str) or not rules:
            raise self.error(f"{key}.rules", f"expected a list of rules, found {_kind(rules)}")
        seen: dict[tuple[int, ...], tuple[int, float]] = {}
        for r, rule in enumerate(rules):
            rkey = f"{key}.rules[{r}]"
            rule = self.keys(rule, rkey, RULE_KEYS, required=RULE_KEYS)
            cond = self.keys(rule["if"], f"{rkey}.if", names, required=names)
            idx = tuple(
                v.term_names.index(
                    self.name_in(
                        cond[v.name], f"{rkey}.if.{v.name}", v.term_names, f"term of '{v.name}'"
                    )
                )
                for v in inputs
            )
            value = self.number(rule["then"], f"{rkey}.then")
            if idx in seen:
                first, old = seen[idx]
                what = "duplicate rule" if old == value else "conflicting rules"
                raise self.error(
                    rkey, f"{what}: same conditions as rules[{first}] (then {old:g} vs {value:g})"
                )
            seen[idx] = (r, value)
        if not partial:
            for combo in itertools.product(*(range(len(v.terms)) for v in inputs)):
                if combo not in seen:
                    cond = ", ".join(
                        f"{v.name}: {v.term_names[i]}" for v, i in zip(inputs, combo, strict=True)
                    )
                    total = math.prod(len(v.terms) for v in inputs)
                    raise self.error(
                        f"{key}.rules",
                        f"incomplete rule list: {len(seen)} of "
                        f"{total} combinations; no rule for {{{cond}}}"
                        "; add it or set 'partial: true'",
                    )
        ante = np.array(list(seen), dtype=np.intp)
        cons = np.array([v for _, v in seen.values()])
        return tuple(names), ante, cons

    def check_all_used(self, variables: dict[str, Variable], sets: dict[str, RuleSet]) -> None:
        """Every variable is some set's input or output: an unused one would still be demanded
        as an input by :meth:`RuleSystem.evaluate`, which is surely not what the table meant."""
        used = {i for s in sets.values() for i in s.inputs} | set(sets)
        for name in variables:
            if name not in used:
                raise self.error(
                    f"variables.{name}",
                    "not used by any set; remove it or use it as an input of a set",
                )

    # ------------------------------------------------------------------ the cascade
    def dependency_order(self, sets: dict[str, RuleSet]) -> list[str]:
        """Topological order of the sets; a cycle is an error naming it."""
        order: list[str] = []
        state: dict[str, int] = {}  # 1 = visiting, 2 = done

        def visit(name: str, path: list[str]) -> None:
            if state.get(name) == 2:
                return
            if state.get(name) == 1:
                cycle = path[path.index(name) :] + [name]
                raise self.error(
                    f"sets.{name}",
                    "cascade cycle: "
                    + " -> ".join(cycle)
                    + "; a set cannot depend on its own output",
                )
            state[name] = 1
            for dep in sets[name].inputs:
                if dep in sets:
                    visit(dep, [*path, name])
            state[name] = 2
            order.append(name)

        for name in sets:
            visit(name, [])
        return order

    def output_name(self, output: object, sets: dict[str, RuleSet]) -> str:
        if output is not None:
            return self.name_in(output, "output", list(sets), "set")
        consumed = {i for s in sets.values() for i in s.inputs}
        finals = [n for n in sets if n not in consumed]
        if len(finals) != 1:
            raise self.error(
                "output",
                f"several sets feed no other set ({allowed_list(finals)});"
                " name the final one with 'output: <set>'",
            )
        return finals[0]

    def check_cascade_ranges(
        self, sets: dict[str, RuleSet], variables: dict[str, Variable]
    ) -> None:
        """A set's possible outputs must lie in the universe of the variable that carries them."""
        for name, rule_set in sets.items():
            if name not in variables:
                continue
            lo, hi = rule_set.output_range
            ulo, uhi = variables[name].universe
            tol = 1e-9 * max(1.0, abs(ulo), abs(uhi))
            if lo < ulo - tol or hi > uhi + tol:
                raise self.error(
                    f"variables.{name}.universe",
                    f"set '{name}' outputs values in [{lo:g}, {hi:g}] (its scaled consequents), "
                    f"outside the universe [{ulo:g}, {uhi:g}] of the variable that feeds them to "
                    "later sets; widen the universe or fix the consequents/scale",
                )
