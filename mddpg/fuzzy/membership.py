"""Membership functions: triangles, trapezoids and shoulders, all as one piecewise-linear shape,
and :class:`TermBank`, a variable's terms evaluated at once (curves from
:mod:`mddpg.fuzzy.curves` may be mixed in; the piecewise-linear ones keep the fast path).

Every shape is a trapezoid ``(a, b, c, d)`` with ``a <= b <= c <= d``: 0 left of ``a``, rising
linearly to 1 at ``b``, 1 up to ``c``, falling linearly to 0 at ``d``. ``a == b`` (or ``c == d``)
is a vertical edge: the value is 1 at ``b`` itself and 0 left of it. ``a = -inf`` (``d = +inf``)
is a shoulder: the value stays 1 beyond the peak.

- triangle ``[a, b, c]``                     -> ``(a, b, b, c)``
- trapezoid ``[a, b, c, d]``                 -> ``(a, b, c, d)``
- ``{left_shoulder: [p, z]}``, 1 up to p     -> ``(-inf, -inf, p, z)``
- ``{right_shoulder: [z, p]}``, 1 from p on  -> ``(z, p, inf, inf)``

Evaluation: ``mu = clip(min((x - b) * s_rise, (c - x) * s_fall) + 1, 0, 1)`` with
``s_rise = 1 / (b - a)`` (``EDGE`` for a vertical edge, 0 for a shoulder), which handles all four
shapes without branches.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # curves are imported only by tables that use them (import time)
    from mddpg.fuzzy.curves import Curve

EDGE = math.inf  # slope of a vertical edge; (x - b) * EDGE is +-inf, and taken as 0 at x == b


@dataclass(frozen=True)
class Trapezoid:
    """One membership function, the general piecewise-linear shape ``(a, b, c, d)``.

    ``kind`` is only for display ("triangle", "trapezoid", "left_shoulder", "right_shoulder").
    """

    a: float
    b: float
    c: float
    d: float
    kind: str = "trapezoid"

    @property
    def rise_slope(self) -> float:
        """Slope of the rising edge (1/unit), ``EDGE`` for a vertical one, 0 for a shoulder."""
        return _slope(self.a, self.b)

    @property
    def fall_slope(self) -> float:
        """Slope of the falling edge (1/unit), ``EDGE`` for a vertical one, 0 for a shoulder."""
        return _slope(self.c, self.d)

    @property
    def b_finite(self) -> float:
        """``b``, or ``c`` for a left shoulder (its slope is 0, so any finite value works)."""
        return self.b if math.isfinite(self.b) else self.c

    @property
    def c_finite(self) -> float:
        """``c``, or ``b`` for a right shoulder."""
        return self.c if math.isfinite(self.c) else self.b

    @property
    def peak(self) -> tuple[float, float]:
        """The interval ``[b, c]`` where the value is 1."""
        return (self.b, self.c)

    @property
    def support(self) -> tuple[float, float]:
        """The open interval ``(a, d)`` where the value is above 0 (and 1 on ``[b, c]``)."""
        return (self.a, self.d)

    def breakpoints(self) -> list[float]:
        """The finite corners of the shape."""
        return [v for v in (self.a, self.b, self.c, self.d) if math.isfinite(v)]

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        """Membership degree in [0, 1] of ``x`` (any shape)."""
        x = np.asarray(x, dtype=float)
        rise = np.clip(_scaled(x - self.b_finite, self.rise_slope) + 1.0, 0.0, 1.0)
        fall = np.clip(_scaled(self.c_finite - x, self.fall_slope) + 1.0, 0.0, 1.0)
        return np.minimum(rise, fall)

    def scalar(self, x: float) -> float:
        """Membership degree of one Python float (fast path, no numpy)."""
        b, c = self.b_finite, self.c_finite
        rise = ((x - b) * self.rise_slope if x != b else 0.0) + 1.0
        fall = ((c - x) * self.fall_slope if x != c else 0.0) + 1.0
        m = rise if rise < fall else fall
        return 0.0 if m <= 0.0 else (1.0 if m >= 1.0 else m)

    def describe(self) -> str:
        """Short human-readable form, e.g. ``triangle [0, 10, 20]``."""
        if self.kind == "triangle":
            return f"triangle [{self.a:g}, {self.b:g}, {self.d:g}]"
        if self.kind == "left_shoulder":
            return f"left shoulder (1 up to {self.c:g}, 0 from {self.d:g})"
        if self.kind == "right_shoulder":
            return f"right shoulder (0 up to {self.a:g}, 1 from {self.b:g})"
        return f"trapezoid [{self.a:g}, {self.b:g}, {self.c:g}, {self.d:g}]"


if TYPE_CHECKING:
    Term = Trapezoid | Curve  # one membership function: piecewise linear (fast path) or a curve


def _scaled(diff: np.ndarray, slope: float) -> np.ndarray:
    """``diff * slope``, with 0 where ``diff == 0`` (so a vertical edge is 1 at its foot)."""
    with np.errstate(invalid="ignore", over="ignore"):  # +-inf is clipped to 0 or 1 later
        out = diff * slope
    if math.isinf(slope):
        out = np.where(diff == 0.0, 0.0, out)
    return out


def _slope(lo: float, hi: float) -> float:
    if math.isinf(lo) or math.isinf(hi):
        return 0.0
    if hi == lo:
        return EDGE
    return 1.0 / (hi - lo)


def triangle(a: float, b: float, c: float) -> Trapezoid:
    """Triangle with feet ``a``, ``c`` and peak ``b`` (``a == b`` or ``b == c`` for an edge)."""
    return Trapezoid(a, b, b, c, "triangle")


def left_shoulder(peak: float, zero: float) -> Trapezoid:
    """1 for ``x <= peak``, falling linearly to 0 at ``zero``."""
    return Trapezoid(-math.inf, -math.inf, peak, zero, "left_shoulder")


def right_shoulder(zero: float, peak: float) -> Trapezoid:
    """0 for ``x <= zero``, rising linearly to 1 at ``peak`` and 1 beyond."""
    return Trapezoid(zero, peak, math.inf, math.inf, "right_shoulder")


def even_terms(
    names: list[str], lo: float, hi: float, shoulders: bool = True
) -> dict[str, Trapezoid]:
    """``len(names)`` triangles with peaks equally spaced from ``lo`` to ``hi``.

    The first and last are shoulders (1 beyond their peak) when ``shoulders`` is true, otherwise
    triangles with a vertical edge at the universe's ends.
    """
    n = len(names)
    peaks = np.linspace(lo, hi, n).tolist() if n > 1 else [lo]
    terms: dict[str, Trapezoid] = {}
    for i, name in enumerate(names):
        left = peaks[i - 1] if i > 0 else peaks[0]
        right = peaks[i + 1] if i < n - 1 else peaks[-1]
        if shoulders and n > 1 and i == 0:
            terms[name] = left_shoulder(peaks[0], right)
        elif shoulders and n > 1 and i == n - 1:
            terms[name] = right_shoulder(left, peaks[-1])
        else:
            terms[name] = triangle(left, peaks[i], right)
    return terms


class TermBank:
    """All terms of one variable as parameter arrays, evaluated at once.

    ``evaluate(x)`` maps ``x`` of shape ``(n,)`` to memberships of shape ``(T, n)`` (one row per
    term: contiguous rows make the sums and products over terms cheap). Piecewise-linear terms
    are evaluated together from parameter arrays; curves, if any, one by one (scikit-fuzzy).
    """

    def __init__(self, terms: list[Term]) -> None:
        self.terms = terms
        self._curves = tuple((i, t) for i, t in enumerate(terms) if not isinstance(t, Trapezoid))
        self._line_rows = [i for i, t in enumerate(terms) if isinstance(t, Trapezoid)]
        lines: list[Trapezoid] = [t for t in terms if isinstance(t, Trapezoid)]
        self.b = np.array([[t.b_finite] for t in lines]).reshape(-1, 1)
        self.c = np.array([[t.c_finite] for t in lines]).reshape(-1, 1)
        self.s_rise = np.array([[t.rise_slope] for t in lines]).reshape(-1, 1)
        self.s_fall = np.array([[t.fall_slope] for t in lines]).reshape(-1, 1)
        # min(rise, fall) > 0 only on a plateau (b < c, a trapezoid or shoulder's flat top is
        # handled by the slope-0 side); only then the value needs clipping at 1
        self._plateau = any(
            t.b_finite < t.c_finite and t.rise_slope > 0 and t.fall_slope > 0 for t in lines
        )
        self._edges = bool(np.isinf(self.s_rise).any() or np.isinf(self.s_fall).any())
        self._scalar = tuple(
            (t.b_finite, t.c_finite, t.rise_slope, t.fall_slope)
            if isinstance(t, Trapezoid)
            else (0.0, 0.0, 0.0, 0.0)  # a curve's slot, never read
            for t in terms
        )
        # for one float: between two consecutive breakpoints every piecewise-linear membership is
        # linear, so it is either 0 or positive on the whole open interval; list the positive
        # terms per interval (curves are tested at every call)
        self._cuts = sorted({p for t in lines for p in t.breakpoints()})
        self._cut_set = frozenset(self._cuts)
        cuts = self._cuts
        mids = [(a + b) / 2 for a, b in itertools.pairwise(cuts)]
        probes = [cuts[0] - 1.0, *mids, cuts[-1] + 1.0] if cuts else [0.0]
        self._candidates = tuple(
            tuple(i for i in self._line_rows if terms[i].scalar(x) > 0.0) for x in probes
        )

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Memberships ``(T, n)`` of ``x`` with shape ``(n,)``."""
        if not self._curves:
            return self._evaluate_lines(x)
        out = np.empty((len(self.terms), x.shape[0]))
        if self._line_rows:
            out[self._line_rows] = self._evaluate_lines(x)
        for i, curve in self._curves:
            out[i] = curve(x)
        return out

    def _evaluate_lines(self, x: np.ndarray) -> np.ndarray:
        """Memberships of the piecewise-linear terms, in their order."""
        rise = x - self.b
        fall = self.c - x
        if self._edges:  # inf * 0 at the foot of a vertical edge: take it as 0
            with np.errstate(invalid="ignore"):
                rise *= self.s_rise
                fall *= self.s_fall
            np.copyto(rise, 0.0, where=np.isnan(rise))
            np.copyto(fall, 0.0, where=np.isnan(fall))
        else:
            rise *= self.s_rise
            fall *= self.s_fall
        np.minimum(rise, fall, out=rise)
        rise += 1.0
        np.maximum(rise, 0.0, out=rise)
        if self._plateau:
            np.minimum(rise, 1.0, out=rise)
        return rise

    def evaluate_scalar(self, x: float) -> list[float]:
        """Memberships of one float, as a list of ``T`` floats."""
        return [t.scalar(x) for t in self.terms]

    def active(self, x: float) -> list[tuple[int, float]]:
        """``(term index, membership)`` of the terms with a membership above 0 at one float."""
        out = []
        if x in self._cut_set:  # on a breakpoint: test every term
            indices: Iterable[int] = self._line_rows
        else:
            indices = self._candidates[bisect.bisect_right(self._cuts, x)]
        params = self._scalar
        for i in indices:
            b, c, sr, sf = params[i]
            r = (x - b) * sr if x != b else 0.0
            f = (c - x) * sf if x != c else 0.0
            m = (r if r < f else f) + 1.0
            if m > 0.0:
                out.append((i, m if m < 1.0 else 1.0))
        if self._curves:
            for i, curve in self._curves:
                m = curve.scalar(x)
                if m > 0.0:
                    out.append((i, m))
            out.sort()
        return out
