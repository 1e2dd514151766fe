"""Curved membership functions: Gaussian, two-sided Gaussian, generalised bell, sigmoid, S, Z, pi.

Arrays are evaluated by scikit-fuzzy's membership library (``skfuzzy.membership``, imported on
the first array call, so a table without curves never imports it); one Python float by the same
formulas written for floats (:meth:`Curve.scalar`, equal to scikit-fuzzy's within 1e-12, tested
on grids). Parameters are in scikit-fuzzy's order:

- ``{gauss: [mean, sigma]}``: ``exp(-(x - mean)^2 / (2 sigma^2))``; sigma > 0
- ``{gauss2: [mean1, sigma1, mean2, sigma2]}``: a Gaussian side (mean1, sigma1) up to mean1,
  1 on ``[mean1, mean2]``, a Gaussian side (mean2, sigma2) after; sigmas > 0, mean1 <= mean2
- ``{gbell: [width, slope, centre]}``: ``1 / (1 + |(x - centre) / width|^(2 slope))``;
  width > 0, slope > 0
- ``{sigmoid: [centre, slope]}``: ``1 / (1 + exp(-slope (x - centre)))``; slope != 0
  (> 0 rising, < 0 falling)
- ``{smf: [foot, ceiling]}``: 0 up to foot, a quadratic S-curve, 1 from ceiling; foot < ceiling
- ``{zmf: [ceiling, foot]}``: 1 up to ceiling, a quadratic Z-curve, 0 from foot; ceiling < foot
- ``{pimf: [a, b, c, d]}``: an S-curve on [a, b], 1 on [b, c], a Z-curve on [c, d];
  a < b <= c < d

Each curve also reports its ``peak`` (the interval where it is highest), its ``support`` (the
interval where its float value is above 0: for a Gaussian, where ``exp`` has not underflowed) and
its ``breakpoints`` (the points where its formula changes), for the loader's checks and for plots.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields
from types import ModuleType
from typing import ClassVar

import numpy as np

__all__ = ["CURVES", "Curve", "Gauss", "Gauss2", "GBell", "Pi", "S", "Sigmoid", "Z"]

_LOG_MAX = math.log(sys.float_info.max)  # exp(z) is inf above this (709.78)
_EXP_ZERO = math.log(2.0) - math.log(math.ulp(0.0))  # exp(-z) is 0 above this (745.13)


def _skfuzzy_membership() -> ModuleType:
    """``skfuzzy.membership``, imported on first use (importing scikit-fuzzy takes ~1 s)."""
    from skfuzzy import membership

    return membership


_SIGMA_MIN = math.sqrt(sys.float_info.min / 2.0)  # below it 2 sigma^2 is not a normal float


def _sigma_problem(**sigmas: float) -> str | None:
    """Why Gaussian widths cannot be used (not > 0, or so small that 2 sigma^2 underflows)."""
    bad = {k: v for k, v in sigmas.items() if not v >= _SIGMA_MIN}
    if not bad:
        return None
    found = ", ".join(f"{k} = {v:g}" for k, v in sigmas.items())
    return f"found {found}; allowed: {' and '.join(sigmas)} >= {_SIGMA_MIN:.3g} (> 0)"


def _gauss(x: float, mean: float, sigma: float) -> float:
    d = x - mean
    return math.exp(-(d * d) / (2.0 * sigma * sigma))


def _half_gauss_support(sigma: float) -> float:
    """Distance from the mean beyond which ``exp(-d^2 / (2 sigma^2))`` underflows to 0."""
    return sigma * math.sqrt(2.0 * _EXP_ZERO)


class Curve:
    """Base of the curved shapes (frozen dataclasses whose fields are the parameters)."""

    kind: ClassVar[str]  # the table key, e.g. "gauss"
    skfuzzy_name: ClassVar[str]  # the function in skfuzzy.membership

    @property
    def params(self) -> tuple[float, ...]:
        """The parameters, in the table's (scikit-fuzzy's) order."""
        return tuple(getattr(self, f.name) for f in fields(self))  # type: ignore[arg-type]

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        """Names of the parameters, in order."""
        return tuple(f.name for f in fields(cls))  # type: ignore[arg-type]

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        """What is wrong with finite parameters ``p`` (``"found ...; allowed: ..."``), or None."""
        raise NotImplementedError

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        """Membership degree in [0, 1] of ``x`` (any shape), by scikit-fuzzy."""
        x = np.asarray(x, dtype=float)
        fn = getattr(_skfuzzy_membership(), self.skfuzzy_name)
        with np.errstate(over="ignore", under="ignore"):  # exp / power overflow -> 0 membership
            y = fn(np.ravel(x), *self.params)
        return np.asarray(y, dtype=float).reshape(x.shape)

    def scalar(self, x: float) -> float:
        """Membership degree of one Python float (no numpy)."""
        raise NotImplementedError

    @property
    def peak(self) -> tuple[float, float]:
        """The interval where the membership is highest (1, or approaching 1 for a sigmoid)."""
        raise NotImplementedError

    @property
    def support(self) -> tuple[float, float]:
        """The open interval where the float membership is above 0 (may be infinite)."""
        raise NotImplementedError

    def breakpoints(self) -> list[float]:
        """Finite points where the formula changes or the shape is centred (for probes, plots)."""
        raise NotImplementedError

    def describe(self) -> str:
        """Short human-readable form, e.g. ``gauss (mean 20, sigma 5)``."""
        values = ", ".join(
            f"{n} {v:g}" for n, v in zip(self.param_names(), self.params, strict=True)
        )
        return f"{self.kind} ({values})"


@dataclass(frozen=True)
class Gauss(Curve):
    """``exp(-(x - mean)^2 / (2 sigma^2))``."""

    mean: float
    sigma: float
    kind: ClassVar[str] = "gauss"
    skfuzzy_name: ClassVar[str] = "gaussmf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        return _sigma_problem(sigma=p[1])

    def scalar(self, x: float) -> float:
        return _gauss(x, self.mean, self.sigma)

    @property
    def peak(self) -> tuple[float, float]:
        return (self.mean, self.mean)

    @property
    def support(self) -> tuple[float, float]:
        half = _half_gauss_support(self.sigma)
        return (self.mean - half, self.mean + half)

    def breakpoints(self) -> list[float]:
        return [self.mean]


@dataclass(frozen=True)
class Gauss2(Curve):
    """A left Gaussian side up to ``mean1``, 1 on ``[mean1, mean2]``, a right side after."""

    mean1: float
    sigma1: float
    mean2: float
    sigma2: float
    kind: ClassVar[str] = "gauss2"
    skfuzzy_name: ClassVar[str] = "gauss2mf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        wrong = _sigma_problem(sigma1=p[1], sigma2=p[3])
        if wrong is not None:
            return wrong
        if p[0] > p[2]:
            return f"found mean1 = {p[0]:g} > mean2 = {p[2]:g}; allowed: mean1 <= mean2"
        return None

    def scalar(self, x: float) -> float:
        if x <= self.mean1:
            return _gauss(x, self.mean1, self.sigma1)
        if x > self.mean2:
            return _gauss(x, self.mean2, self.sigma2)
        return 1.0

    @property
    def peak(self) -> tuple[float, float]:
        return (self.mean1, self.mean2)

    @property
    def support(self) -> tuple[float, float]:
        return (
            self.mean1 - _half_gauss_support(self.sigma1),
            self.mean2 + _half_gauss_support(self.sigma2),
        )

    def breakpoints(self) -> list[float]:
        return [self.mean1, self.mean2]


@dataclass(frozen=True)
class GBell(Curve):
    """Generalised bell ``1 / (1 + |(x - centre) / width|^(2 slope))``."""

    width: float
    slope: float
    centre: float
    kind: ClassVar[str] = "gbell"
    skfuzzy_name: ClassVar[str] = "gbellmf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        if p[0] <= 0 or p[1] <= 0:
            return f"found width = {p[0]:g}, slope = {p[1]:g}; allowed: both > 0"
        return None

    def scalar(self, x: float) -> float:
        t = abs((x - self.centre) / self.width)
        try:
            return 1.0 / (1.0 + t ** (2 * self.slope))
        except OverflowError:  # t ** p beyond the float range: numpy's inf, membership 0
            return 0.0

    @property
    def peak(self) -> tuple[float, float]:
        return (self.centre, self.centre)

    @property
    def support(self) -> tuple[float, float]:
        exponent = _LOG_MAX / (2 * self.slope)  # |t| beyond exp(exponent): t^(2 slope) is inf
        if exponent >= _LOG_MAX:
            return (-math.inf, math.inf)
        half = self.width * math.exp(exponent)
        return (self.centre - half, self.centre + half)

    def breakpoints(self) -> list[float]:
        return [self.centre]


@dataclass(frozen=True)
class Sigmoid(Curve):
    """``1 / (1 + exp(-slope (x - centre)))``: rising for slope > 0, falling for slope < 0."""

    centre: float
    slope: float
    kind: ClassVar[str] = "sigmoid"
    skfuzzy_name: ClassVar[str] = "sigmf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        if p[1] == 0:
            return (
                "found slope = 0 (a constant 0.5); allowed: a slope > 0 (rising) or < 0 (falling)"
            )
        return None

    def scalar(self, x: float) -> float:
        try:
            return 1.0 / (1.0 + math.exp(-self.slope * (x - self.centre)))
        except OverflowError:  # exp beyond the float range: numpy's inf, membership 0
            return 0.0

    @property
    def peak(self) -> tuple[float, float]:
        end = math.inf if self.slope > 0 else -math.inf
        return (end, end)

    @property
    def support(self) -> tuple[float, float]:
        reach = _LOG_MAX / abs(self.slope)  # beyond it exp overflows and the value is 0
        if self.slope > 0:
            return (self.centre - reach, math.inf)
        return (-math.inf, self.centre + reach)

    def breakpoints(self) -> list[float]:
        return [self.centre]


def _rise(x: float, a: float, b: float) -> float:
    """The S-curve from 0 at ``a`` to 1 at ``b`` (``a <= x <= b``), scikit-fuzzy's branches."""
    if x >= (a + b) / 2.0:
        t = (x - b) / (b - a)
        return 1.0 - 2.0 * t * t
    t = (x - a) / (b - a)
    return 2.0 * t * t


@dataclass(frozen=True)
class S(Curve):
    """0 up to ``foot``, a quadratic S-curve, 1 from ``ceiling`` on."""

    foot: float
    ceiling: float
    kind: ClassVar[str] = "smf"
    skfuzzy_name: ClassVar[str] = "smf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        if not p[0] < p[1]:
            return f"found [{p[0]:g}, {p[1]:g}]; allowed: foot < ceiling"
        return None

    def scalar(self, x: float) -> float:
        if x < self.foot:
            return 0.0
        if x > self.ceiling:
            return 1.0
        return _rise(x, self.foot, self.ceiling)

    @property
    def peak(self) -> tuple[float, float]:
        return (self.ceiling, math.inf)

    @property
    def support(self) -> tuple[float, float]:
        return (self.foot, math.inf)

    def breakpoints(self) -> list[float]:
        return [self.foot, (self.foot + self.ceiling) / 2.0, self.ceiling]


@dataclass(frozen=True)
class Z(Curve):
    """1 up to ``ceiling``, a quadratic Z-curve, 0 from ``foot`` on."""

    ceiling: float
    foot: float
    kind: ClassVar[str] = "zmf"
    skfuzzy_name: ClassVar[str] = "zmf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        if not p[0] < p[1]:
            return f"found [{p[0]:g}, {p[1]:g}]; allowed: ceiling < foot"
        return None

    def scalar(self, x: float) -> float:
        a, b = self.ceiling, self.foot
        if x < a:
            return 1.0
        if x >= b:
            return 0.0
        if x < (a + b) / 2.0:
            t = (x - a) / (b - a)
            return 1.0 - 2.0 * t * t
        t = (x - b) / (b - a)
        return 2.0 * t * t

    @property
    def peak(self) -> tuple[float, float]:
        return (-math.inf, self.ceiling)

    @property
    def support(self) -> tuple[float, float]:
        return (-math.inf, self.foot)

    def breakpoints(self) -> list[float]:
        return [self.ceiling, (self.ceiling + self.foot) / 2.0, self.foot]


@dataclass(frozen=True)
class Pi(Curve):
    """An S-curve from ``a`` to ``b``, 1 on ``[b, c]``, a Z-curve from ``c`` to ``d``."""

    a: float
    b: float
    c: float
    d: float
    kind: ClassVar[str] = "pimf"
    skfuzzy_name: ClassVar[str] = "pimf"

    @classmethod
    def problem(cls, p: list[float]) -> str | None:
        if not (p[0] < p[1] <= p[2] < p[3]):
            return f"found [{', '.join(f'{v:g}' for v in p)}]; allowed: a < b <= c < d"
        return None

    def scalar(self, x: float) -> float:
        a, b, c, d = self.a, self.b, self.c, self.d
        # scikit-fuzzy's branches, the later ones winning where two apply (as its assignments)
        if x >= d or x < a:
            return 0.0
        if x >= (c + d) / 2.0:
            t = (x - d) / (d - c)
            return 2.0 * t * t
        if x >= c:
            t = (x - c) / (d - c)
            return 1.0 - 2.0 * t * t
        if x > b:
            return 1.0
        if x > (a + b) / 2.0:
            t = (x - b) / (b - a)
            return 1.0 - 2.0 * t * t
        t = (x - a) / (b - a)
        return 2.0 * t * t

    @property
    def peak(self) -> tuple[float, float]:
        return (self.b, self.c)

    @property
    def support(self) -> tuple[float, float]:
        return (self.a, self.d)

    def breakpoints(self) -> list[float]:
        a, b, c, d = self.a, self.b, self.c, self.d
        return [a, (a + b) / 2.0, b, c, (c + d) / 2.0, d]


CURVES: dict[str, type[Curve]] = {c.kind: c for c in (Gauss, Gauss2, GBell, Sigmoid, S, Z, Pi)}
"""Table key -> curve class."""
