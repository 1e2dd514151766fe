"""Rule sets and cascades: a zero-order Takagi-Sugeno engine (weighted average of Eq. 10).

A :class:`RuleSet` maps crisp inputs to one crisp output::

    f(x) = scale * sum_i C_i * AND_j g_ij(x_j) / sum_i AND_j g_ij(x_j)        (Eq. 10)

with ``AND`` the product (the paper) or the minimum (the authors' code). A :class:`RuleSystem`
chains sets: a set's output is a variable that later sets take as an input, evaluated in
dependency order. Everything is vectorised over arrays of any shape (evaluated in chunks of
``CHUNK`` values), and a call with plain floats takes a pure-Python path.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mddpg.fuzzy.errors import RuleEvaluationError
from mddpg.fuzzy.membership import TermBank
from mddpg.schema import allowed_list, did_you_mean

if TYPE_CHECKING:
    from mddpg.fuzzy.membership import Term

CHUNK = 8192  # values per vectorised block: keeps the (n, rules) work arrays in cache
AND_OPERATORS = ("product", "min")
OUT_OF_RANGE = ("clamp", "raise")


class NoRuleFiredError(RuleEvaluationError):
    """No rule of a set fired for some input, and the set has no ``no_rule_fires`` value."""


@dataclass(frozen=True)
class Variable:
    """A fuzzy variable: a crisp input or a set's output feeding a later set.

    ``universe`` is ``(low, high)`` in ``unit``; ``terms`` keeps the table's order.
    """

    name: str
    unit: str
    universe: tuple[float, float]
    terms: dict[str, Term]
    bank: TermBank = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bank", TermBank(list(self.terms.values())))

    @property
    def term_names(self) -> tuple[str, ...]:
        """Term names in the table's order."""
        return tuple(self.terms)

    @property
    def peaks(self) -> dict[str, float]:
        """Where each term peaks inside the universe, in the variable's unit (tick positions).

        A triangle's peak or a trapezoid's plateau centre (clipped into the universe); for a
        shape that stays at 1 to one side (a shoulder, S, Z, sigmoid) that end of the universe.
        E.g. ``{"VB": 0.0, "B": 10.0, "N": 20.0, "G": 30.0, "VG": 40.0}``.
        """
        lo, hi = self.universe
        out = {}
        for name, term in self.terms.items():
            left, right = term.peak
            if left == -math.inf:
                out[name] = lo
            elif right == math.inf:
                out[name] = hi
            else:
                out[name] = min(max((left + right) / 2.0, lo), hi)
        return out


@dataclass(frozen=True)
class RuleSet:
    """One rule base: rules map a combination of input terms to a crisp consequent.

    ``antecedents`` has shape ``(R, n_inputs)`` (term index per input), ``consequents`` ``(R,)``.
    ``no_rule_fires`` is the output where no rule fires, or ``None`` to raise
    :class:`NoRuleFiredError`. ``grid`` is the ``(T_rows, T_cols)`` matrix of a complete
    two-input grid (``None`` otherwise); it enables a faster product path.
    """

    name: str
    inputs: tuple[str, ...]
    antecedents: np.ndarray
    consequents: np.ndarray
    and_op: str = "product"
    scale: float = 1.0
    no_rule_fires: float | None = None
    grid: np.ndarray | None = None
    lookup: dict[tuple[int, ...], float] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not self.lookup:
            table = {
                tuple(int(i) for i in row): float(c)
                for row, c in zip(self.antecedents, self.consequents, strict=True)
            }
            object.__setattr__(self, "lookup", table)

    @property
    def n_rules(self) -> int:
        """Number of rules."""
        return int(self.consequents.shape[0])

    @property
    def output_range(self) -> tuple[float, float]:
        """Smallest and largest value the set can output (scaled consequents)."""
        vals = self.consequents * self.scale
        lo, hi = float(vals.min()), float(vals.max())
        if self.no_rule_fires is not None:
            lo, hi = min(lo, self.no_rule_fires), max(hi, self.no_rule_fires)
        return lo, hi

    def evaluate_memberships(self, mus: list[np.ndarray]) -> np.ndarray:
        """Output ``(n,)`` from the memberships ``(T_k, n)`` of each input."""
        if self.grid is not None and self.and_op == "product":
            # sum_ij mu0_i C_ij mu1_j = sum_j (C^T mu0)_j mu1_j; weights factor into two sums
            num = np.einsum("jn,jn->n", self.grid.T @ mus[0], mus[1])
            den = mus[0].sum(axis=0)
            den *= mus[1].sum(axis=0)
        else:
            combine = np.multiply if self.and_op == "product" else np.minimum
            w = mus[0][self.antecedents[:, 0]]
            for k in range(1, len(mus)):
                combine(w, mus[k][self.antecedents[:, k]], out=w)
            num = self.consequents @ w
            den = w.sum(axis=0)
        fired = den > 0.0
        if fired.all():
            out = num / den
            out *= self.scale
            return out
        if self.no_rule_fires is None:
            raise NoRuleFiredError(
                f"rule set '{self.name}': no rule fires for {int((~fired).sum())} input "
                "value(s); give the set a 'no_rule_fires: <number>' or add rules that cover them"
            )
        out = np.divide(num, den, out=np.zeros_like(num), where=fired)
        out *= self.scale
        out[~fired] = self.no_rule_fires
        return out

    def evaluate_scalar(self, active: list[list[tuple[int, float]]]) -> float:
        """Output for one input value, from each input's active ``(term index, membership)``."""
        num = den = 0.0
        lookup = self.lookup
        product = self.and_op == "product"
        if len(active) == 2:  # the common case, without itertools
            for i, mi in active[0]:
                for j, mj in active[1]:
                    c = lookup.get((i, j))
                    if c is not None:
                        w = mi * mj if product else (mi if mi < mj else mj)
                        num += w * c
                        den += w
        else:
            for combo in itertools.product(*active):
                c = lookup.get(tuple(i for i, _ in combo))
                if c is None:
                    continue
                if product:
                    w = 1.0
                    for _, m in combo:
                        w *= m
                else:
                    w = min(m for _, m in combo)
                num += w * c
                den += w
        if den > 0.0:
            return self.scale * num / den
        if self.no_rule_fires is None:
            raise NoRuleFiredError(
                f"rule set '{self.name}': no rule fires for this input; give the set a "
                "'no_rule_fires: <number>' or add rules that cover it"
            )
        return self.no_rule_fires


def _as_float(x: object) -> float:
    """One number as a float (``.item()`` for a size-1 array, without numpy's warning)."""
    return float(x.item()) if isinstance(x, np.ndarray) else float(x)  # type: ignore[arg-type]


def _one_value_shape(inputs: Mapping[str, object], names: tuple[str, ...]) -> tuple | None:
    """The output shape if every input is a single number (a float or a size-1 array)."""
    shape: tuple = ()
    for n in names:
        x = inputs[n]
        if isinstance(x, float) or (isinstance(x, int) and not isinstance(x, bool)):
            continue
        if isinstance(x, np.ndarray) and x.size == 1 and x.dtype.kind in "fiu":
            if x.ndim > len(shape):
                shape = x.shape
            continue
        return None
    return shape


@dataclass(frozen=True)
class RuleSystem:
    """A cascade of rule sets, evaluated in dependency order.

    ``inputs`` are the crisp input names (variables no set produces); ``output`` names the set
    whose output :meth:`evaluate` returns. ``out_of_range``: ``"clamp"`` (default) clips each
    input into its variable's universe, ``"raise"`` rejects values outside it.
    """

    variables: dict[str, Variable]
    sets: dict[str, RuleSet]  # in evaluation (dependency) order
    output: str
    out_of_range: str = "clamp"
    source: str = "<mapping>"
    description: str = ""
    inputs: tuple[str, ...] = field(init=False)
    """Crisp input names (variables no set produces), in the order the table declares them."""

    def __post_init__(self) -> None:
        names = tuple(name for name in self.variables if name not in self.sets)
        object.__setattr__(self, "inputs", names)

    @property
    def n_rules(self) -> int:
        """Total number of rules over all sets."""
        return sum(s.n_rules for s in self.sets.values())

    def unit(self, name: str) -> str:
        """Unit of a variable (input or set output)."""
        return self.variables[name].unit if name in self.variables else "-"

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, inputs: Mapping[str, object]) -> np.ndarray:
        """Final output for ``inputs`` (name -> array-like); the broadcast shape of the inputs."""
        self._check_names(inputs)
        scalar_shape = _one_value_shape(inputs, self.inputs)
        if scalar_shape is not None:  # one value: the pure-Python path
            values = self._evaluate_scalar({n: _as_float(inputs[n]) for n in self.inputs})
            return np.full(scalar_shape, values[self.output])
        return self.evaluate_all(inputs)[self.output]

    def evaluate_point(self, inputs: Mapping[str, float]) -> float:
        """Final output at one point given as numbers, as a Python float (the fastest call)."""
        self._check_names(inputs)
        return self._evaluate_scalar({n: float(inputs[n]) for n in self.inputs})[self.output]

    def evaluate_all(self, inputs: Mapping[str, object]) -> dict[str, np.ndarray]:
        """Every set's output, keyed by set name, each of the broadcast shape of the inputs."""
        self._check_names(inputs)
        scalar_shape = _one_value_shape(inputs, self.inputs)
        if scalar_shape is not None:  # one value: the pure-Python path
            values = self._evaluate_scalar({n: _as_float(inputs[n]) for n in self.inputs})  # type: ignore[arg-type]
            return {k: np.full(scalar_shape, v) for k, v in values.items()}
        arrays = np.broadcast_arrays(*(np.asarray(inputs[n]) for n in self.inputs))
        shape = arrays[0].shape
        flat = {
            n: self._prepare(n, a.ravel()).astype(float, copy=False)
            for n, a in zip(self.inputs, arrays, strict=True)
        }
        total = arrays[0].size
        out = {name: np.empty(total) for name in self.sets}
        for start in range(0, max(total, 1), CHUNK):
            stop = min(start + CHUNK, total)
            known = {n: v[start:stop] for n, v in flat.items()}
            for name, rule_set in self.sets.items():
                mus = [
                    self.variables[v].bank.evaluate(self._clip_internal(v, known[v]))
                    for v in rule_set.inputs
                ]
                try:
                    known[name] = rule_set.evaluate_memberships(mus)
                except NoRuleFiredError as exc:
                    raise NoRuleFiredError(f"{self.source}: {exc}") from None
                out[name][start:stop] = known[name]
        return {name: values.reshape(shape) for name, values in out.items()}

    def _evaluate_scalar(self, known: dict[str, float]) -> dict[str, float]:
        for name in self.inputs:
            known[name] = self._prepare_scalar(name, known[name])
        result: dict[str, float] = {}
        variables = self.variables
        for name, rule_set in self.sets.items():
            active = []
            for v in rule_set.inputs:
                var = variables[v]
                x = known[v]
                lo, hi = var.universe
                active.append(var.bank.active(lo if x < lo else (hi if x > hi else x)))
            try:
                known[name] = result[name] = rule_set.evaluate_scalar(active)
            except NoRuleFiredError as exc:
                raise NoRuleFiredError(f"{self.source}: {exc}") from None
        return result

    # ------------------------------------------------------------------ input checks
    def _check_names(self, inputs: Mapping[str, object]) -> None:
        if len(inputs) == len(self.inputs) and all(n in inputs for n in self.inputs):
            return
        missing = [n for n in self.inputs if n not in inputs]
        extra = [n for n in inputs if n not in self.inputs]
        if extra:
            name = extra[0]
            raise ValueError(
                f"{self.source}: unknown input '{name}'; this system takes "
                f"{allowed_list(self.inputs)}{did_you_mean(name, self.inputs)}"
            )
        if missing:
            raise ValueError(
                f"{self.source}: missing input(s) {allowed_list(missing)}; this system takes "
                f"{allowed_list(self.inputs)}"
            )

    def _prepare(self, name: str, x: np.ndarray) -> np.ndarray:
        if x.dtype.kind not in "fiu":
            raise ValueError(
                f"{self.source}: input '{name}' must be numbers, found an array of {x.dtype}"
            )
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{self.source}: input '{name}' has non-finite values (NaN or inf)")
        lo, hi = self.variables[name].universe
        if self.out_of_range == "raise" and (x.min(initial=lo) < lo or x.max(initial=hi) > hi):
            bad = x[(x < lo) | (x > hi)][0]
            raise RuleEvaluationError(
                f"{self.source}: input '{name}' = {bad:g} is outside its universe [{lo:g}, {hi:g}]"
                f" {self.unit(name)} (options.out_of_range is 'raise'; 'clamp' clips instead)"
            )
        return np.clip(x, lo, hi)

    def _prepare_scalar(self, name: str, x: float) -> float:
        if x != x or x in (float("inf"), float("-inf")):
            raise ValueError(f"{self.source}: input '{name}' is not finite ({x})")
        lo, hi = self.variables[name].universe
        if lo <= x <= hi:
            return x
        if self.out_of_range == "raise":
            raise RuleEvaluationError(
                f"{self.source}: input '{name}' = {x:g} is outside its universe [{lo:g}, {hi:g}]"
                f" {self.unit(name)} (options.out_of_range is 'raise'; 'clamp' clips instead)"
            )
        return lo if x < lo else hi

    def _clip_internal(self, name: str, x: np.ndarray) -> np.ndarray:
        """Crisp inputs are already clipped; a set's output feeding another set is clipped here."""
        if name in self.sets:
            lo, hi = self.variables[name].universe
            return np.clip(x, lo, hi)
        return x
