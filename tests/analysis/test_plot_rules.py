"""The rule-table figures: the right numbers in the right places, and the files written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.analysis.plot_rules import plot_rule_system
from mddpg.analysis.rule_plots import plot_surface, surface_grid, upstream_inputs
from mddpg.config import REPO_ROOT
from mddpg.fuzzy import load_rule_system

PAPER = REPO_ROOT / "rules" / "reward" / "paper.yaml"


def asymmetric_table() -> dict:
    """Two inputs on different universes; the output depends on x only through one cell."""
    return {
        "variables": {
            "x": {
                "unit": "mm",
                "universe": [0, 10],
                "terms": {"lo": [0, 0, 10], "hi": [0, 10, 10]},
            },
            "y": {"unit": "N", "universe": [0, 1], "terms": {"lo": [0, 0, 1], "hi": [0, 1, 1]}},
        },
        "sets": {
            "out": {
                "grid": {"rows": "y", "cols": "x", "values": [[0.0, 1.0], [0.0, 0.0]]},
            }
        },
    }


def test_surface_grid_is_not_transposed() -> None:
    system = load_rule_system(asymmetric_table())
    surface = surface_grid(system, "x", "y", resolution=11)
    # rows = y, cols = x: z[i, j] = f(x = xs[j], y = ys[i]); only (y=lo, x=hi) is 1
    assert surface.z.shape == (11, 11)
    assert surface.z[0, -1] == pytest.approx(1.0)  # y = 0, x = 10
    assert surface.z[-1, 0] == pytest.approx(0.0)  # y = 1, x = 0
    assert surface.z[-1, -1] == pytest.approx(0.0)
    for i, y in enumerate(surface.ys):
        for j, x in enumerate(surface.xs):
            assert surface.z[i, j] == pytest.approx(float(system.evaluate({"x": x, "y": y})))


def test_heat_map_draws_grid_with_origin_lower() -> None:
    system = load_rule_system(asymmetric_table())
    surface = surface_grid(system, "x", "y", resolution=7)
    fig = plot_surface(system, surface, "t")
    image = fig.axes[1].images[0]
    assert image.origin == "lower"
    np.testing.assert_array_equal(image.get_array(), surface.z)
    x0, x1, y0, y1 = image.get_extent()
    assert (x0, x1, y0, y1) == (0.0, 10.0, 0.0, 1.0)  # x across, y up
    assert fig.axes[1].get_xlabel() == "x [mm]" and fig.axes[1].get_ylabel() == "y [N]"


def test_set_surface_matches_the_set_alone() -> None:
    system = load_rule_system(PAPER)
    surface = surface_grid(
        system, "translation_depth", "force_moment", output="reward", resolution=5
    )
    # at the corners the second layer sees its extreme terms: (-1, -1) is the worst cell
    # (VB, VB) = 3 / -3 = -1; (0, 0) is the best cell (VG, VG) = 0.33 / -3
    assert surface.z[0, 0] == pytest.approx(-1.0)
    assert surface.z[-1, -1] == pytest.approx(0.33 / -3)


def test_upstream_inputs() -> None:
    system = load_rule_system(PAPER)
    assert upstream_inputs(system, "force_moment") == {"force", "moment"}
    assert upstream_inputs(system, "reward") == {"depth", "dz", "force", "moment"}


def test_plot_rule_system_writes_every_file(tmp_path: Path) -> None:
    system = load_rule_system(PAPER)
    written = plot_rule_system(system, tmp_path, resolution=9, dpi=40)
    names = {p.name for p in written}
    for var in system.variables:
        assert f"membership_{var}.png" in names
    for name in system.sets:
        assert f"set_{name}.png" in names and f"set_{name}.csv" in names
    assert (
        "cascade_depth_force.png" in names
        and len([n for n in names if n.startswith("cascade_")]) == 12
    )
    for path in written:
        assert path.stat().st_size > 0
    rows = np.loadtxt(tmp_path / "cascade_depth_force.csv", delimiter=",", skiprows=1)
    assert rows.shape == (81, 3)
    x, y, z = rows[10]
    fixed = {"dz": 1.2, "moment": 2.5}
    assert z == pytest.approx(float(system.evaluate({"depth": x, "force": y, **fixed})))


def test_plot_command_writes_into_the_run_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_rules",
            f"hydra.run.dir={out}",
            "plot.resolution=7",
            "plot.dpi=30",
            "rules=reward/authors_code",
            "plot.slices=[[depth,force]]",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert (out / "set_reward.png").is_file()
    assert (out / "cascade_depth_force.png").is_file()
    assert (out / ".hydra" / "config.yaml").is_file()
    assert not (out / "cascade_dz_force.png").exists()
    assert "75 rules" in result.stdout


def test_plot_command_reports_a_bad_override_in_one_line(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_rules",
            f"hydra.run.dir={tmp_path}",
            "rules.sets.reward.and=prod",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode != 0
    assert "rules/reward/paper.yaml with overrides rules.sets.reward.and=prod" in result.stderr
    assert "did you mean 'product'?" in result.stderr
    assert "Traceback" not in result.stderr


def test_eval_command_prints_every_set(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.eval_rules",
            "at={depth: [0, 40], dz: 1, force: 30, moment: 1}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert "translation_depth" in lines[1] and "reward" in lines[1]
    assert len(lines) == 4
    system = load_rule_system(PAPER)
    expected = float(system.evaluate({"depth": 40.0, "dz": 1.0, "force": 30.0, "moment": 1.0}))
    assert float(lines[3].split()[-1]) == pytest.approx(expected, rel=1e-5)
    assert list(tmp_path.iterdir()) == []  # nothing written
