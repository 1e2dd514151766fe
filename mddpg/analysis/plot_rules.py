"""``mddpg-plot-rules``: write PNGs (and CSVs of the grids) of a rule table into the run folder.

Files: ``membership_<variable>.png`` for every variable, ``set_<name>.png`` (3-D surface and heat
map of each set over its own inputs), ``cascade_<x>_<y>.png`` (the final output over two crisp
inputs, the others held fixed) and a ``.csv`` of every grid beside its picture.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pydantic
from omegaconf import DictConfig

from mddpg.analysis.app import check_names
from mddpg.analysis.rule_plots import (
    Surface,
    default_slices,
    plot_memberships,
    plot_surface,
    surface_grid,
)
from mddpg.cli import hydra_app
from mddpg.config import app_source, group_source, to_plain
from mddpg.fuzzy import RuleSystem, load_rule_system
from mddpg.schema import ConfigError, Int, Num, Schema, allowed_list, did_you_mean, validate


class PlotOptions(Schema):
    """``plot:`` of ``conf/plot_rules.yaml``."""

    resolution: Int = pydantic.Field(ge=2, le=2001)  # grid points per axis
    dpi: Int = pydantic.Field(ge=10, le=1200)
    slices: list[tuple[str, str]] | None = None  # pairs of crisp inputs; null: every pair
    fixed: dict[str, Num] = {}  # crisp input -> value held in slices


class PlotRulesAppSchema(Schema):
    """The composed config of ``mddpg-plot-rules``: the table (checked by its loader) and
    :class:`PlotOptions`."""

    rules: dict[str, Any]
    plot: PlotOptions


def check_plot_options(system: RuleSystem, plot: PlotOptions, source: str) -> None:
    """The inputs named in ``plot.slices`` and ``plot.fixed`` are crisp inputs of ``system``
    (a :class:`ConfigError` naming the key otherwise); a slice's two axes differ."""
    what = f"a crisp input of {system.source}"
    check_names(plot.fixed, system.inputs, source, "plot.fixed", what)
    for i, pair in enumerate(plot.slices or []):
        for j, name in enumerate(pair):
            if name not in system.inputs:
                raise ConfigError(
                    source,
                    f"plot.slices[{i}][{j}]",
                    f"found '{name}', not {what}; allowed: {allowed_list(system.inputs)}"
                    f"{did_you_mean(name, system.inputs)}",
                )
        if pair[0] == pair[1]:
            raise ConfigError(
                source,
                f"plot.slices[{i}]",
                f"found [{pair[0]}, {pair[1]}]; allowed: two different crisp inputs",
            )


def write_surface_csv(surface: Surface, path: Path) -> None:
    """One row per grid point: x, y, output."""
    gx, gy = np.meshgrid(surface.xs, surface.ys)
    data = np.column_stack([gx.ravel(), gy.ravel(), surface.z.ravel()])
    header = f"{surface.x_name},{surface.y_name},{surface.output}"
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")


def plot_rule_system(
    system: RuleSystem,
    out_dir: Path,
    *,
    resolution: int = 81,
    dpi: int = 110,
    slices: list[tuple[str, str]] | None = None,
    fixed: dict[str, float] | None = None,
) -> list[Path]:
    """Write every figure of ``system`` into ``out_dir``; return the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(fig: plt.Figure, name: str) -> None:
        path = out_dir / name
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
        plt.close(fig)
        written.append(path)

    for name in system.variables:
        save(plot_memberships(system, name), f"membership_{name}.png")
    for name, rule_set in system.sets.items():
        x_name, y_name = rule_set.inputs[1], rule_set.inputs[0]  # grid cols across, rows up
        if len(rule_set.inputs) > 2:
            x_name, y_name = rule_set.inputs[0], rule_set.inputs[1]
        surface = surface_grid(
            system, x_name, y_name, output=name, fixed=fixed, resolution=resolution
        )
        title = f"set '{name}' ({rule_set.n_rules} rules, {rule_set.and_op} AND)"
        save(plot_surface(system, surface, title), f"set_{name}.png")
        write_surface_csv(surface, out_dir / f"set_{name}.csv")
        written.append(out_dir / f"set_{name}.csv")
    for x_name, y_name in slices if slices is not None else default_slices(system):
        for axis in (x_name, y_name):
            if axis not in system.inputs:
                raise ValueError(f"slice axis {axis!r} is not a crisp input of {system.source}")
        surface = surface_grid(system, x_name, y_name, fixed=fixed, resolution=resolution)
        title = f"cascade output '{system.output}' over {x_name} x {y_name}"
        save(plot_surface(system, surface, title), f"cascade_{x_name}_{y_name}.png")
        write_surface_csv(surface, out_dir / f"cascade_{x_name}_{y_name}.csv")
        written.append(out_dir / f"cascade_{x_name}_{y_name}.csv")
    return written


@hydra_app("plot_rules", schema=PlotRulesAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-rules``."""
    from hydra.core.hydra_config import HydraConfig

    c = validate(PlotRulesAppSchema, to_plain(cfg), app_source("plot_rules"))
    system = load_rule_system(c.rules, name=group_source("rules"))
    check_plot_options(system, c.plot, app_source("plot_rules", ("plot",)))
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    written = plot_rule_system(
        system,
        out_dir,
        resolution=c.plot.resolution,
        dpi=c.plot.dpi,
        slices=list(c.plot.slices) if c.plot.slices is not None else None,
        fixed=dict(c.plot.fixed),
    )
    pngs = [p for p in written if p.suffix == ".png"]
    print(f"{system.source}: {len(system.sets)} sets, {system.n_rules} rules")
    print(f"wrote {len(pngs)} PNG and {len(written) - len(pngs)} CSV files to {out_dir}")


if __name__ == "__main__":
    main()
