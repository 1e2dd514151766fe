"""``mddpg-plot-rules``: write PNGs (and CSVs of the grids) of a rule table into the run folder.

Files: ``membership_<variable>.png`` for every variable, ``set_<name>.png`` (3-D surface and heat
map of each set over its own inputs), ``cascade_<x>_<y>.png`` (the final output over two crisp
inputs, the others held fixed) and a ``.csv`` of every grid beside its picture.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
import matplotlib.pyplot as plt
import numpy as np
from omegaconf import DictConfig

from mddpg.analysis.rule_plots import (
    Surface,
    default_slices,
    plot_memberships,
    plot_surface,
    surface_grid,
)
from mddpg.config import CONF_DIR, group_source, register_resolvers, to_plain
from mddpg.fuzzy import RuleSystem, RuleTableError, load_rule_system

log = logging.getLogger(__name__)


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
                raise ValueError(
                    f"plot.slices names {axis!r}, not a crisp input of "
                    f"{system.source}; inputs: {', '.join(system.inputs)}"
                )
        surface = surface_grid(system, x_name, y_name, fixed=fixed, resolution=resolution)
        title = f"cascade output '{system.output}' over {x_name} x {y_name}"
        save(plot_surface(system, surface, title), f"cascade_{x_name}_{y_name}.png")
        write_surface_csv(surface, out_dir / f"cascade_{x_name}_{y_name}.csv")
        written.append(out_dir / f"cascade_{x_name}_{y_name}.csv")
    return written


register_resolvers()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="plot_rules")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-rules``."""
    from hydra.core.hydra_config import HydraConfig

    try:
        system = load_rule_system(to_plain(cfg.rules), name=group_source("rules"))
    except RuleTableError as exc:
        raise SystemExit(f"error: {exc}") from None
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    slices = cfg.plot.slices
    try:
        written = plot_rule_system(
            system,
            out_dir,
            resolution=int(cfg.plot.resolution),
            dpi=int(cfg.plot.dpi),
            slices=[tuple(s) for s in slices] if slices is not None else None,
            fixed={k: float(v) for k, v in to_plain(cfg.plot.fixed).items()},
        )
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    pngs = [p for p in written if p.suffix == ".png"]
    print(f"{system.source}: {len(system.sets)} sets, {system.n_rules} rules")
    print(f"wrote {len(pngs)} PNG and {len(written) - len(pngs)} CSV files to {out_dir}")


if __name__ == "__main__":
    main()
