"""Figures of a rule table: membership functions, each set's output surface, cascade slices.

The grids are computed by :func:`surface_grid` and drawn by the ``plot_*`` functions, which
return the figure so tests can check what was drawn. Convention everywhere: ``Z[i, j]`` is the
output at ``y = ys[i]``, ``x = xs[j]`` (rows follow the vertical axis), drawn with
``origin="lower"`` so that the picture is not transposed.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mddpg.fuzzy import RuleSystem  # noqa: E402
from mddpg.schema import did_you_mean  # noqa: E402


@dataclass(frozen=True)
class Surface:
    """Output ``z`` of shape ``(len(ys), len(xs))`` over inputs ``x_name`` x ``y_name``."""

    x_name: str
    y_name: str
    xs: np.ndarray
    ys: np.ndarray
    z: np.ndarray
    output: str
    fixed: dict[str, float]


def midpoint_inputs(
    system: RuleSystem, fixed: Mapping[str, float] | None = None, key: str = "plot.fixed"
) -> dict:
    """Crisp inputs held at ``fixed`` where given, else at the middle of their universe.

    ``key`` names the config key ``fixed`` came from, for the error on an unknown input.
    """
    fixed = dict(fixed or {})
    unknown = [k for k in fixed if k not in system.inputs]
    if unknown:
        raise ValueError(
            f"{key} names {unknown[0]!r}, not an input of {system.source}; "
            f"inputs: {', '.join(system.inputs)}{did_you_mean(unknown[0], system.inputs)}"
        )
    values = {}
    for name in system.inputs:
        lo, hi = system.variables[name].universe
        values[name] = float(fixed.get(name, (lo + hi) / 2))
    return values


def surface_grid(
    system: RuleSystem,
    x_name: str,
    y_name: str,
    *,
    output: str | None = None,
    fixed: Mapping[str, float] | None = None,
    resolution: int = 81,
) -> Surface:
    """Output of set ``output`` (default: the system's) over ``x_name`` x ``y_name``.

    ``x_name``/``y_name`` are crisp inputs or set outputs; a set's output used as an axis means
    the surface of *that set alone* over its own inputs (its inputs are swept directly).
    """
    output = output or system.output
    base = midpoint_inputs(system, fixed)
    xs = np.linspace(*_universe(system, x_name), resolution)
    ys = np.linspace(*_universe(system, y_name), resolution)
    gx, gy = np.meshgrid(xs, ys)  # gx[i, j] = xs[j], gy[i, j] = ys[i]
    if x_name in system.inputs and y_name in system.inputs:
        inputs = {**base, x_name: gx, y_name: gy}
        z = system.evaluate_all(inputs)[output]
    else:  # a set over intermediate variables: evaluate that set alone
        z = set_surface(system, output, {x_name: gx, y_name: gy}, base)
    upstream = upstream_inputs(system, output)
    held = {k: v for k, v in base.items() if k in upstream and k not in (x_name, y_name)}
    return Surface(x_name, y_name, xs, ys, np.asarray(z), output, held)


def upstream_inputs(system: RuleSystem, set_name: str) -> set[str]:
    """The crisp inputs that the output of ``set_name`` depends on."""
    found: set[str] = set()
    for v in system.sets[set_name].inputs:
        found |= upstream_inputs(system, v) if v in system.sets else {v}
    return found


def set_surface(
    system: RuleSystem, set_name: str, axes: Mapping[str, np.ndarray], base: Mapping[str, float]
) -> np.ndarray:
    """Output of one set with its inputs set directly (others at ``base`` or mid-universe)."""
    rule_set = system.sets[set_name]
    shape = next(iter(axes.values())).shape
    mus = []
    for v in rule_set.inputs:
        var = system.variables[v]
        lo, hi = var.universe
        x = axes[v] if v in axes else np.full(shape, base.get(v, (lo + hi) / 2))
        mus.append(var.bank.evaluate(np.clip(np.ravel(x), lo, hi)))
    return rule_set.evaluate_memberships(mus).reshape(shape)


def _universe(system: RuleSystem, name: str) -> tuple[float, float]:
    return system.variables[name].universe


def term_ticks(system: RuleSystem, name: str) -> tuple[list[float], list[str]]:
    """Tick positions and labels for a variable's axis: each term's name at its peak (the
    middle of the interval where it is largest, inside the universe), e.g. ``VB`` at 0."""
    var = system.variables[name]
    lo, hi = var.universe
    positions, labels = [], []
    for term_name, term in var.terms.items():
        positions.append(_peak(term, lo, hi))
        labels.append(term_name)
    return positions, labels


def _peak(term: object, lo: float, hi: float) -> float:
    """The middle of the part of ``[lo, hi]`` where ``term`` is largest."""
    plateau = getattr(term, "peak", None)
    if isinstance(plateau, tuple) and len(plateau) == 2:
        a, b = (min(max(float(v), lo), hi) for v in plateau)
        return (a + b) / 2
    xs = np.linspace(lo, hi, 4001)  # any other shape: the top of a fine sampling
    mu = np.asarray(term(xs), dtype=float)  # type: ignore[operator]
    top = xs[mu >= mu.max() - 1e-9]
    return float((top.min() + top.max()) / 2)


def _set_term_ticks(ax: Any, system: RuleSystem, x_name: str, y_name: str, values: bool) -> None:
    """Term names at their peaks on the x and y axes of ``ax`` (2-D or 3-D); with ``values``
    the peak's value follows the name (``VB (0)``)."""
    for name, set_ticks in ((x_name, ax.set_xticks), (y_name, ax.set_yticks)):
        positions, labels = term_ticks(system, name)
        if values:
            labels = [f"{t} ({p:g})" for t, p in zip(labels, positions, strict=True)]
        set_ticks(positions, labels)


def _label(system: RuleSystem, name: str) -> str:
    unit = system.unit(name)
    return f"{name} [{unit}]" if unit not in ("-", "") else name


# ---------------------------------------------------------------------- figures
def plot_memberships(system: RuleSystem, name: str, resolution: int = 401) -> plt.Figure:
    """All terms of one variable over its universe."""
    var = system.variables[name]
    lo, hi = var.universe
    xs = np.linspace(lo, hi, resolution)
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    for term_name, term in var.terms.items():
        ax.plot(xs, term(xs), label=f"{term_name}: {term.describe()}")
    kind = "set output" if name in system.sets else "input"
    ax.set(
        xlabel=_label(system, name),
        ylabel="membership",
        ylim=(-0.03, 1.08),
        title=f"{name} ({kind}) - {system.source}",
    )
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_surface(system: RuleSystem, surface: Surface, title: str) -> plt.Figure:
    """A 3-D surface and a heat map of the same grid, side by side."""
    fig = plt.figure(figsize=(11, 4.4))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    gx, gy = np.meshgrid(surface.xs, surface.ys)
    ax3.plot_surface(gx, gy, surface.z, cmap="viridis", linewidth=0, antialiased=True)
    ax3.set_xlabel(_label(system, surface.x_name), labelpad=8)
    ax3.set_ylabel(_label(system, surface.y_name), labelpad=8)
    ax3.set_zlabel(surface.output, labelpad=8)
    _set_term_ticks(ax3, system, surface.x_name, surface.y_name, values=False)
    ax2 = fig.add_subplot(1, 2, 2)
    image = ax2.imshow(
        surface.z,
        origin="lower",
        aspect="auto",
        extent=(surface.xs[0], surface.xs[-1], surface.ys[0], surface.ys[-1]),
        cmap="viridis",
    )
    ax2.set(xlabel=_label(system, surface.x_name), ylabel=_label(system, surface.y_name))
    _set_term_ticks(ax2, system, surface.x_name, surface.y_name, values=True)
    ax2.grid(color="white", alpha=0.35, lw=0.6)  # the term peaks: the cells of the rule grid
    fig.colorbar(image, ax=ax2, label=surface.output)
    held = ", ".join(f"{k}={v:g}" for k, v in surface.fixed.items())
    fig.suptitle(title + (f"  ({held})" if held else ""), fontsize=10)
    fig.tight_layout()
    return fig


def default_slices(system: RuleSystem) -> list[tuple[str, str]]:
    """Every pair of crisp inputs."""
    return list(itertools.combinations(system.inputs, 2))
