"""The rule-table figures: the right numbers in the right places, and the files written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.analysis.plot_rules import (
    PlotOptions,
    PlotRulesAppSchema,
    check_plot_options,
    plot_rule_system,
)
from mddpg.analysis.rule_plots import plot_surface, surface_grid, term_ticks, upstream_inputs
from mddpg.config import REPO_ROOT
from mddpg.fuzzy import load_rule_system
from mddpg.schema import ConfigError, validate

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


def tick_texts(axis: object) -> list[str]:
    return [t.get_text() for t in axis.get_ticklabels()]  # type: ignore[attr-defined]


def test_surfaces_label_their_axes_with_the_term_names() -> None:
    system = load_rule_system(PAPER)
    surface = surface_grid(system, "dz", "depth", output="translation_depth", resolution=9)
    fig = plot_surface(system, surface, "t")
    ax3, heat = fig.axes[0], fig.axes[1]
    depth_peaks, depth_terms = term_ticks(system, "depth")
    assert depth_terms == ["VB", "B", "N", "G", "VG"]
    assert depth_peaks == [0.0, 10.0, 20.0, 30.0, 40.0]
    # heat map: the name and the value of each peak; 3-D: the names (x = dz, y = depth)
    assert tick_texts(heat.yaxis) == ["VB (0)", "B (10)", "N (20)", "G (30)", "VG (40)"]
    np.testing.assert_allclose(heat.get_yticks(), depth_peaks)
    dz_peaks, dz_terms = term_ticks(system, "dz")
    assert tick_texts(heat.xaxis) == [
        f"{t} ({p:g})" for t, p in zip(dz_terms, dz_peaks, strict=True)
    ]
    assert tick_texts(ax3.xaxis) == dz_terms and tick_texts(ax3.yaxis) == depth_terms
    np.testing.assert_allclose(ax3.get_xticks(), dz_peaks)
    # a set over set outputs: the intermediate variables' terms
    surface = surface_grid(system, "translation_depth", "force_moment", output="reward")
    fig = plot_surface(system, surface, "t")
    assert tick_texts(fig.axes[0].xaxis) == term_ticks(system, "translation_depth")[1]
    assert tick_texts(fig.axes[1].yaxis)[0].startswith("VB (")


def test_term_ticks_of_shoulders_and_curves() -> None:
    table = asymmetric_table()
    table["variables"]["x"]["terms"] = {
        "lo": {"trapezoid": [-5, -5, 2, 4]},  # 1 on [-5, 2]: only [0, 2] is in the universe
        "mid": {"gauss": [6, 1]},
        "hi": [4, 10, 10],
    }
    table["sets"]["out"]["grid"]["values"] = [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]
    system = load_rule_system(table)
    peaks, names = term_ticks(system, "x")
    assert names == ["lo", "mid", "hi"]
    assert peaks == pytest.approx([1.0, 6.0, 10.0], abs=1e-2)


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


def test_plot_options_name_the_wrong_key() -> None:
    system = load_rule_system(PAPER)
    src = "conf/plot_rules.yaml"

    def options(**plot: object) -> PlotOptions:
        raw = {"resolution": 81, "dpi": 110, "slices": None, "fixed": {}, **plot}
        return validate(PlotRulesAppSchema, {"rules": {}, "plot": raw}, src).plot

    with pytest.raises(ConfigError) as err:
        check_plot_options(system, options(fixed={"dzz": 1.0}), src)
    assert str(err.value) == (
        f"{src}: plot.fixed.dzz: not a crisp input of {system.source}; "
        "allowed: depth, dz, force, moment (did you mean 'dz'?)"
    )
    with pytest.raises(ConfigError, match=r"plot\.slices\[1\]\[1\]: found 'frce'.*'force'"):
        check_plot_options(system, options(slices=[["depth", "dz"], ["depth", "frce"]]), src)
    with pytest.raises(ConfigError, match=r"plot\.slices\[0\]: found \[dz, dz\]"):
        check_plot_options(system, options(slices=[["dz", "dz"]]), src)
    with pytest.raises(
        ConfigError, match="plot.resolution: found the number 1; allowed: a number >= 2"
    ):
        options(resolution=1)
    with pytest.raises(ConfigError, match="plot.fixed.dz: found the number nan"):
        options(fixed={"dz": float("nan")})
    with pytest.raises(ConfigError, match="plot.dpii: unknown key.*did you mean 'dpi'"):
        options(dpii=3)
    check_plot_options(system, options(slices=[["dz", "force"]], fixed={"moment": 1.0}), src)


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


def test_plot_command_names_a_wrong_slice(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.analysis.plot_rules",
            f"hydra.run.dir={tmp_path}",
            "plot.slices=[[depth,frce]]",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 1 and "Traceback" not in result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(
        "error: conf/plot_rules.yaml with overrides plot.slices=[[depth,frce]]: "
        "plot.slices[0][1]: found 'frce', not a crisp input of "
    )
    assert line.endswith(
        "rules/reward/paper.yaml; allowed: depth, dz, force, moment (did you mean 'force'?)"
    )
    assert not list(tmp_path.glob("*.png"))


def test_a_missing_table_file_is_one_short_line(tmp_path: Path) -> None:
    """``rules=<path>.yaml`` that does not exist: "no such file", not every YAML file under the
    working directory (run folders' .hydra/ included) as "allowed" options."""
    for k in range(60):  # run folders under the working directory
        (tmp_path / "runs" / f"r{k}" / ".hydra").mkdir(parents=True)
        (tmp_path / "runs" / f"r{k}" / ".hydra" / "config.yaml").write_text("a: 1\n")
    missing = tmp_path / "nope.yaml"
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.analysis.plot_rules", f"hydra.run.dir={tmp_path}/out",
         f"rules={missing}"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert result.returncode == 1 and "Traceback" not in result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"error: rules={missing}: no such file (relative to {tmp_path}); ")
    assert ".hydra" not in line and line.endswith(
        "(e.g. controller/authors_code, controller/paper_robot, controller/paper_sim)"
    )
