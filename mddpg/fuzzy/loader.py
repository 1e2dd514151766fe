"""Read a rule table (YAML file, shipped table name or mapping), check every part of it, and
build a RuleSystem.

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
          B: [0, 10, 20]                        #   triangle [a, b, c]  (or {triangle: [...]})
          N: [10, 20, 20, 30]                   #   trapezoid [a, b, c, d]  (or {trapezoid: [...]})
          VG: {right_shoulder: [30, 40]}        #   0 up to 30, 1 from 40
          # curves (evaluated on arrays by scikit-fuzzy, see mddpg/fuzzy/curves.py):
          #   {gauss: [mean, sigma]}                  sigma > 0
          #   {gauss2: [mean1, sigma1, mean2, sigma2]}  Gaussian sides, 1 on [mean1, mean2]
          #   {gbell: [width, slope, centre]}         1 / (1 + |(x - centre) / width|^(2 slope))
          #   {sigmoid: [centre, slope]}              slope > 0 rising, < 0 falling
          #   {smf: [foot, ceiling]}                  S-curve from 0 to 1
          #   {zmf: [ceiling, foot]}                  Z-curve from 1 to 0
          #   {pimf: [a, b, c, d]}                    S on [a, b], 1 on [b, c], Z on [c, d]
        # or: terms: {even: [VB, B, N, G, VG], shoulders: true}
      translation_depth: {...}                  # ... or a set's output feeding a later set
    sets:
      translation_depth:
        and: product                            # product (Eq. 10) | min
        scale: 1.0                              # or divide_by: -4 (nonzero, finite)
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

Besides types and names, the loader refuses what would make the engine meaningless: NaN or inf
anywhere, a zero-width universe, a term that is 0 on its whole universe, terms leaving part of a
universe uncovered, ``scale: 0`` (a constant output), scaled consequents that underflow to 0 or
whose weighted sum overflows, a set's outputs outside the universe of the variable they feed. It
warns (:class:`RuleTableWarning`) about a term whose peak lies outside its universe and a set
whose consequents are all equal.

Every mistake raises :class:`RuleTableError` (a :class:`mddpg.schema.ConfigError`) in one line
``<source>: <key>: found ...; allowed: ...``.
"""

from __future__ import annotations

import itertools
import math
import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mddpg.fuzzy.errors import RuleTableError, RuleTableNotFoundError, RuleTableWarning
from mddpg.fuzzy.membership import (
    Trapezoid,
    even_terms,
    left_shoulder,
    right_shoulder,
    triangle,
)
from mddpg.fuzzy.system import AND_OPERATORS, OUT_OF_RANGE, RuleSet, RuleSystem, Variable
from mddpg.resources import ConfigNotFoundError, find_file
from mddpg.schema import (
    ConfigError,
    allowed_list,
    describe,
    did_you_mean,
    is_finite_number,
    read_yaml,
)

if TYPE_CHECKING:
    from mddpg.fuzzy.membership import Term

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
LINE_SIZES = {"left_shoulder": 2, "right_shoulder": 2, "triangle": 3, "trapezoid": 4}
# the keys of mddpg.fuzzy.curves.CURVES, imported only when a table uses one (import time)
CURVE_KEYS = ("gauss", "gauss2", "gbell", "sigmoid", "smf", "zmf", "pimf")
SHAPE_KEYS = (*LINE_SIZES, *CURVE_KEYS)
EVEN_KEYS = ("even", "shoulders")
FLOAT_MAX = sys.float_info.max
FLOAT_MIN = sys.float_info.min  # the smallest normal float; below it precision is lost


def load_rule_system(source: str | Path | Mapping[str, Any], name: str | None = None) -> RuleSystem:
    """Build a :class:`RuleSystem` from a table: a YAML file path (relative to the working
    directory), a table's name (``"reward/paper"``: ``rules/reward/paper.yaml`` in the user's
    ``rules/`` folders, then the shipped ones; see :mod:`mddpg.resources`) or a mapping (dict or
    DictConfig).

    ``name`` labels the source in error messages (default: the path, or ``<mapping>``).
    Raises :class:`RuleTableError` (:class:`RuleTableNotFoundError` for a missing file).
    """
    if isinstance(source, (str, Path)):
        try:
            path = find_file("rules", source, "rule table")
        except ConfigNotFoundError as exc:
            raise RuleTableNotFoundError(exc.source, exc.key, exc.detail) from None
        label = name or str(path)
        try:
            table = read_yaml(path, label)
        except ConfigError as exc:  # syntax error or duplicate key, naming the line
            raise RuleTableError(exc.source, exc.key, exc.detail) from None
    else:
        label = name or "<mapping>"
        table = _to_plain(source, label)
    reader = TableReader(label)
    system = reader.read(table)
    for message in reader.warnings:
        warnings.warn(message, RuleTableWarning, stacklevel=2)
    return system


def _to_plain(source: Mapping[str, Any], label: str) -> Any:
    from omegaconf import DictConfig, OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(source, DictConfig):
        try:
            return OmegaConf.to_container(source, resolve=True)
        except OmegaConfBaseException as exc:  # an interpolation that does not resolve
            raise RuleTableError(label, "", f"cannot be resolved: {exc}") from None
    return source


def _num(value: float) -> str:
    """A number for messages, exactly as given (``4``, ``0.25``, ``1e-320``)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(value)


class TableReader:
    """Checks one table, collecting the key path for messages."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.warnings: list[str] = []  # emitted by load_rule_system, pointing at its caller

    def error(self, key: str, message: str) -> RuleTableError:
        return RuleTableError(self.source, key, message)

    def warn(self, key: str, message: str) -> None:
        where = f"{self.source}: {key}" if key else self.source
        self.warnings.append(f"{where}: {message}")

    # ------------------------------------------------------------------ generic checks
    def keys(
        self,
        mapping: object,
        key: str,
        allowed: Sequence[str],
        required: Sequence[str] = (),
    ) -> dict[str, Any]:
        if not isinstance(mapping, Mapping):
            raise self.error(key, f"found {describe(mapping)}; allowed: a mapping")
        for k in mapping:
            if k not in allowed:
                raise self.error(
                    f"{key}.{k}" if key else str(k),
                    f"unknown key; allowed: {allowed_list(allowed)}{did_you_mean(k, allowed)}",
                )
        for k in required:
            if k not in mapping:
                raise self.error(f"{key}.{k}" if key else k, "missing key")
        return dict(mapping)

    def number(self, value: object, key: str) -> float:
        if not is_finite_number(value):
            raise self.error(key, f"found {describe(value)}; allowed: a finite number")
        return float(value)  # type: ignore[arg-type]

    def boolean(self, value: object, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(key, f"found {describe(value)}; allowed: true or false")
        return value

    def name_in(self, value: object, key: str, allowed: Sequence[str], what: str) -> str:
        if not isinstance(value, str) or value not in allowed:
            raise self.error(
                key,
                f"unknown {what} {value!r}; allowed: {allowed_list(allowed)}"
                f"{did_you_mean(value, allowed)}",
            )
        return value

    @staticmethod
    def is_list(value: object) -> bool:
        return isinstance(value, Sequence) and not isinstance(value, str)

    # ------------------------------------------------------------------ the table
    def read(self, table: object) -> RuleSystem:
        table = self.keys(table, "", TOP_KEYS, required=("variables", "sets"))
        options = self.keys(table.get("options") or {}, "options", OPTION_KEYS)
        out_of_range = self.name_in(
            options.get("out_of_range", "clamp"), "options.out_of_range", OUT_OF_RANGE, "option"
        )
        raw_vars = table["variables"]
        if not isinstance(raw_vars, Mapping) or not raw_vars:
            raise self.error(
                "variables",
                f"found {describe(raw_vars)}; allowed: a mapping of variable name -> "
                "{unit, universe, terms}",
            )
        variables = {str(n): self.variable(str(n), v) for n, v in raw_vars.items()}
        raw_sets = table["sets"]
        if not isinstance(raw_sets, Mapping) or not raw_sets:
            raise self.error(
                "sets", f"found {describe(raw_sets)}; allowed: a mapping of set name -> rule set"
            )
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
        if not self.is_list(universe) or len(universe) != 2:
            raise self.error(f"{key}.universe", f"found {describe(universe)}; allowed: [low, high]")
        lo = self.number(universe[0], f"{key}.universe[0]")
        hi = self.number(universe[1], f"{key}.universe[1]")
        if not lo < hi:
            raise self.error(
                f"{key}.universe",
                f"found [{_num(lo)}, {_num(hi)}]; allowed: [low, high] with low < high",
            )
        if not math.isfinite(hi - lo):
            raise self.error(
                f"{key}.universe",
                f"found [{_num(lo)}, {_num(hi)}], whose width overflows; allowed: a width "
                f"high - low below {FLOAT_MAX:.3g}",
            )
        terms = self.terms(key, spec["terms"], lo, hi)
        self.check_inside(f"{key}.terms", terms, lo, hi)
        self.check_coverage(key, terms, lo, hi)
        return Variable(name=name, unit=str(spec.get("unit", "-")), universe=(lo, hi), terms=terms)

    def terms(self, key: str, spec: object, lo: float, hi: float) -> dict[str, Term]:
        key = f"{key}.terms"
        even = spec.get("even") if isinstance(spec, Mapping) else None
        if self.is_list(even) and not any(
            is_finite_number(n) or isinstance(n, Mapping) for n in even
        ):  # the shorthand; a term named 'even' has breakpoints or a shape mapping as its value
            spec = self.keys(spec, key, EVEN_KEYS)
            names = spec["even"]
            if len(names) < 2:
                raise self.error(
                    f"{key}.even",
                    f"found {describe(names)}; allowed: a list of 2 or more term names",
                )
            names = [self.term_name(n, f"{key}.even") for n in names]
            self.unique(names, f"{key}.even", "term")
            shoulders = self.boolean(spec.get("shoulders", True), f"{key}.shoulders")
            return even_terms(names, lo, hi, shoulders)
        if not isinstance(spec, Mapping) or not spec:
            raise self.error(
                key,
                f"found {describe(spec)}; allowed: a mapping of term name -> shape, or "
                "{even: [names], shoulders: true}",
            )
        return {self.term_name(n, key): self.shape(f"{key}.{n}", s) for n, s in spec.items()}

    def term_name(self, name: object, key: str) -> str:
        if not isinstance(name, str) or not name:
            raise self.error(
                key,
                f"found {describe(name)} as a term name; allowed: a text (quote names "
                "such as 'no', 'on' or 'yes' in YAML)",
            )
        return name

    def shape(self, key: str, spec: object) -> Term:
        if isinstance(spec, Mapping):
            spec = self.keys(spec, key, SHAPE_KEYS)
            if len(spec) != 1:
                raise self.error(
                    key,
                    f"found {len(spec)} shape keys ({allowed_list(spec)}); allowed: exactly one "
                    f"of {allowed_list(SHAPE_KEYS)}",
                )
            kind, params = next(iter(spec.items()))
            if kind in CURVE_KEYS:
                return self.curve(f"{key}.{kind}", kind, params)
            pts = self.points(f"{key}.{kind}", params, LINE_SIZES[kind])
            if kind == "left_shoulder":
                return left_shoulder(*pts)
            if kind == "right_shoulder":
                return right_shoulder(*pts)
            return triangle(*pts) if kind == "triangle" else Trapezoid(*pts)
        if self.is_list(spec) and len(spec) in (3, 4):
            pts = self.points(key, spec, len(spec))
            return triangle(*pts) if len(pts) == 3 else Trapezoid(*pts)
        raise self.error(
            key,
            f"found {describe(spec)}; allowed: a triangle [a, b, c], a trapezoid [a, b, c, d], "
            "{left_shoulder: [peak, zero]}, {right_shoulder: [zero, peak]} or a curve "
            f"({allowed_list(CURVE_KEYS)})",
        )

    def params(self, key: str, values: object, names: Sequence[str]) -> list[float]:
        if not self.is_list(values) or len(values) != len(names):
            raise self.error(
                key, f"found {describe(values)}; allowed: [{', '.join(names)}] (finite numbers)"
            )
        return [self.number(p, f"{key}[{i}]") for i, p in enumerate(values)]

    def points(self, key: str, points: object, size: int) -> list[float]:
        names = "abcd"[:size]
        pts = self.params(key, points, list(names))
        if any(a > b for a, b in itertools.pairwise(pts)):
            order = " <= ".join(names)
            raise self.error(
                key,
                f"breakpoints out of order: found [{', '.join(map(_num, pts))}]; allowed: "
                f"breakpoints that do not decrease ({order})",
            )
        return pts

    def curve(self, key: str, kind: str, values: object) -> Term:
        from mddpg.fuzzy.curves import CURVES

        cls = CURVES[kind]
        params = self.params(key, values, cls.param_names())
        problem = cls.problem(params)
        if problem is not None:
            raise self.error(key, problem)
        return cls(*params)

    def check_inside(self, key: str, terms: dict[str, Term], lo: float, hi: float) -> None:
        """Each term must be above 0 somewhere in the universe (an error), and should reach its
        peak there (a warning).

        Every shape rises to its peak interval and falls after it, so its highest value in
        ``[lo, hi]`` is at the point of the peak interval nearest to the universe, clipped into it.
        """
        for name, term in terms.items():
            p_lo, p_hi = term.peak
            x = min(max(min(max(lo, p_lo), p_hi), lo), hi)
            top = term.scalar(x)
            if top <= 0.0:
                raise self.error(
                    f"{key}.{name}",
                    f"found {term.describe()}, which is 0 on the whole universe "
                    f"[{_num(lo)}, {_num(hi)}] (no rule with it can fire); allowed: a term above "
                    "0 somewhere in the universe",
                )
            peak_inside = p_lo <= hi and p_hi >= lo
            if not peak_inside and (math.isfinite(p_lo) or math.isfinite(p_hi)):
                where = _num(p_lo) if p_lo == p_hi else f"[{_num(p_lo)}, {_num(p_hi)}]"
                self.warn(
                    f"{key}.{name}",
                    f"{term.describe()} peaks at {where}, outside the universe "
                    f"[{_num(lo)}, {_num(hi)}]: inside it the membership reaches only "
                    f"{top:.3g} (at {_num(x)}); move the peak inside if that is not meant",
                )

    def check_coverage(self, key: str, terms: dict[str, Term], lo: float, hi: float) -> None:
        """Every point of [lo, hi] must have a positive membership in some term.

        Piecewise-linear memberships are linear between breakpoints, and each curve is positive
        exactly on its support, so testing every breakpoint and support end and each segment's
        midpoint is exact.
        """
        corners = {p for t in terms.values() for p in (*t.breakpoints(), *t.support)}
        cuts = sorted({lo, hi, *(p for p in corners if lo < p < hi)})
        probes = cuts + [(a + b) / 2 for a, b in itertools.pairwise(cuts)]
        bare = [x for x in sorted(probes) if max(t.scalar(x) for t in terms.values()) <= 0.0]
        if bare:
            between = [x for x in bare if x not in cuts]  # an open interval, else a single point
            x = between[0] if between else bare[0]
            left = max((c for c in cuts if c < x), default=lo)
            right = min((c for c in cuts if c > x), default=hi)
            gap = f"x = {_num(x)}" if x in cuts else f"({_num(left)}, {_num(right)})"
            raise self.error(
                f"{key}.terms",
                f"the terms leave {gap} of the universe [{_num(lo)}, {_num(hi)}] uncovered "
                "(no term has a membership above 0 there); allowed: terms covering the "
                "whole universe (widen a term or add one)",
            )

    # ------------------------------------------------------------------ rule sets
    def rule_set(self, name: str, spec: object, variables: dict[str, Variable]) -> RuleSet:
        key = f"sets.{name}"
        spec = self.keys(spec, key, SET_KEYS)
        and_op = self.name_in(
            spec.get("and", "product"), f"{key}.and", AND_OPERATORS, "AND operator"
        )
        scale, scale_key = self.scale(key, spec)
        no_fire_raw = spec.get("no_rule_fires", "error")
        no_fire = None
        if no_fire_raw != "error":
            if not is_finite_number(no_fire_raw):
                raise self.error(
                    f"{key}.no_rule_fires",
                    f"found {describe(no_fire_raw)}; allowed: error | a finite number",
                )
            no_fire = float(no_fire_raw)
        partial = self.boolean(spec.get("partial", False), f"{key}.partial")
        if ("grid" in spec) == ("rules" in spec):
            raise self.error(
                key,
                "give either 'grid' (two inputs, read like Fig. 4) or "
                "'inputs' and 'rules' (any number of inputs)",
            )
        if "grid" in spec:
            if "inputs" in spec:
                raise self.error(f"{key}.inputs", "a grid names its inputs in 'rows' and 'cols'")
            inputs, ante, cons, cons_keys, grid = self.grid(
                key, spec["grid"], variables, partial, name
            )
        else:
            inputs, ante, cons, cons_keys = self.rules(key, spec, variables, partial, name)
            grid = None
        self.check_consequents(name, cons, cons_keys, scale, scale_key, no_fire)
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

    def scale(self, key: str, spec: Mapping[str, Any]) -> tuple[float, str]:
        """The set's output factor and the key that gave it (``scale`` or ``divide_by``)."""
        if "scale" in spec and "divide_by" in spec:
            raise self.error(key, "give 'scale' or 'divide_by', not both")
        constant = "every output of the set would be 0 whatever the inputs (a constant reward)"
        if "divide_by" in spec:
            dkey = f"{key}.divide_by"
            divisor = self.number(spec["divide_by"], dkey)
            if divisor == 0:
                raise self.error(dkey, "found the number 0; allowed: a nonzero number")
            scale = 1.0 / divisor
            if not math.isfinite(scale):
                raise self.error(
                    dkey,
                    f"found {_num(divisor)}, whose inverse overflows; allowed: |divide_by| "
                    f"above {1 / FLOAT_MAX:.3g}",
                )
            return scale, dkey
        if "scale" in spec:
            skey = f"{key}.scale"
            scale = self.number(spec["scale"], skey)
            if scale == 0:
                raise self.error(skey, f"found the number 0: {constant}; allowed: a nonzero number")
            return scale, skey
        return 1.0, f"{key}.scale"

    def check_consequents(
        self,
        name: str,
        cons: np.ndarray,
        keys: list[str],
        scale: float,
        scale_key: str,
        no_fire: float | None,
    ) -> None:
        """The weighted average and its scaling stay finite, and the scaled outputs do not
        vanish.

        With memberships in [0, 1], every partial sum of ``sum_i w_i C_i`` (both evaluation
        paths) is at most ``S = sum_i |C_i|`` in magnitude, and the scaled result at most
        ``S * |scale|``; so ``S * max(1, |scale|)`` below the largest float keeps every step
        finite.
        """
        magnitudes = np.abs(cons)
        biggest = int(np.argmax(magnitudes))
        with np.errstate(over="ignore"):
            total = float(magnitudes.sum())
            bound = total * max(1.0, abs(scale))
        if not math.isfinite(total):
            raise self.error(
                keys[biggest],
                f"found {_num(cons[biggest])}: the {len(cons)} consequents' magnitudes sum to "
                f"more than {FLOAT_MAX:.3g}, so the weighted sum overflows to inf; allowed: "
                f"consequents whose magnitudes sum below {FLOAT_MAX:.3g}",
            )
        if not math.isfinite(bound):
            raise self.error(
                scale_key,
                f"found a scale of {_num(scale)}: times the weighted sum of the consequents "
                f"(up to {total:.3g}) it overflows to inf; allowed: |scale| below "
                f"{FLOAT_MAX / total:.3g}",
            )
        scaled = np.abs(cons * scale)
        if scaled.max() > 0.0 and scaled.max() < FLOAT_MIN:
            raise self.error(
                scale_key,
                f"found a scale of {_num(scale)}: it takes every consequent below "
                f"{FLOAT_MIN:.3g} (the smallest normal float), so the set's output is 0 to "
                f"within rounding (a constant reward); allowed: |scale| x max |consequent| of "
                f"{FLOAT_MIN:.3g} or more",
            )
        outputs = set((cons * scale).tolist()) | (set() if no_fire is None else {no_fire})
        if len(outputs) == 1:
            self.warn(
                f"sets.{name}",
                f"every consequent is {_num(cons[0])}: the set's output is "
                f"{_num(cons[0] * scale)} whatever the inputs; vary the consequents if that is "
                "not meant",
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
        if not self.is_list(value):
            raise self.error(
                key,
                f"found {describe(value)}; allowed: a list of terms of '{var.name}' "
                f"({allowed_list(var.term_names)})",
            )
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
                raise self.error(key, f"{what} '{n}' is listed twice; allowed: each once")
            seen.add(n)

    def grid(
        self, key: str, spec: object, variables: dict[str, Variable], partial: bool, set_name: str
    ) -> tuple[tuple[str, str], np.ndarray, np.ndarray, list[str], np.ndarray | None]:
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
        if not self.is_list(values) or len(values) != len(row_terms):
            raise self.error(
                vkey,
                f"found {describe(values)}; allowed: a list of {len(row_terms)} rows, one per "
                f"term of '{row_var.name}' ({allowed_list(row_terms)})",
            )
        ante: list[tuple[int, int]] = []
        cons: list[float] = []
        keys: list[str] = []
        for i, row in enumerate(values):
            if not self.is_list(row) or len(row) != len(col_terms):
                raise self.error(
                    f"{vkey}[{i}]",
                    f"found {describe(row)} in row '{row_terms[i]}'; allowed: {len(col_terms)} "
                    f"values, one per term of '{col_var.name}' ({allowed_list(col_terms)})",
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
                keys.append(ckey)
                ante.append(
                    (row_var.term_names.index(row_terms[i]), col_var.term_names.index(col_terms[j]))
                )
        if not cons:
            raise self.error(vkey, "the grid has no rules; allowed: at least one filled cell")
        self.check_complete(key, [row_var, col_var], row_terms, col_terms, partial)
        ante_arr = np.array(ante, dtype=np.intp)
        cons_arr = np.array(cons)
        full = None
        if len(cons) == len(row_var.terms) * len(col_var.terms):
            full = np.zeros((len(row_var.terms), len(col_var.terms)))
            full[ante_arr[:, 0], ante_arr[:, 1]] = cons_arr
        return (row_var.name, col_var.name), ante_arr, cons_arr, keys, full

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
    ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, list[str]]:
        if "inputs" not in spec:
            raise self.error(f"{key}.inputs", "missing key (the list of the rules' inputs)")
        raw_inputs = spec["inputs"]
        if not self.is_list(raw_inputs) or not raw_inputs:
            raise self.error(
                f"{key}.inputs", f"found {describe(raw_inputs)}; allowed: a list of input names"
            )
        inputs = [
            self.input_variable(v, f"{key}.inputs[{i}]", variables, set_name)
            for i, v in enumerate(raw_inputs)
        ]
        names = [v.name for v in inputs]
        self.unique(names, f"{key}.inputs", "input")
        rules = spec["rules"]
        if not self.is_list(rules) or not rules:
            raise self.error(
                f"{key}.rules",
                f"found {describe(rules)}; allowed: a list of rules {{if: {{...}}, then: number}}",
            )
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
                    rkey,
                    f"{what}: same conditions as rules[{first}] (then {_num(old)} vs "
                    f"{_num(value)}); allowed: one rule per combination of terms",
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
        keys = [f"{key}.rules[{r}].then" for r, _ in seen.values()]
        return tuple(names), ante, cons, keys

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
                    f"set '{name}' outputs values in [{_num(lo)}, {_num(hi)}] (its scaled "
                    f"consequents), outside the universe [{_num(ulo)}, {_num(uhi)}] of the "
                    "variable that feeds them to later sets; widen the universe or fix the "
                    "consequents/scale",
                )
