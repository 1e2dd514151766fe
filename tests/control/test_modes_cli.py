"""``controller.mode`` from the command line: mddpg-train and mddpg-eval in each composition."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

QUICK = [
    "train.episodes=3",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=1",
]


def run_app(module: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [sys.executable, "-m", module, *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def summary(path: Path) -> dict[str, dict[str, float]]:
    with path.open() as fh:
        return {r.pop("policy"): {k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)}


@pytest.mark.parametrize("mode", ["residual", "direct"])
def test_train_and_eval_run_in_each_mode(tmp_path: Path, mode: str) -> None:
    run = tmp_path / "run"
    args = [f"controller.mode={mode}", "controller.residual_scale.x=0.3", *QUICK]
    run_app("mddpg.train", [*args, f"hydra.run.dir={run}"], tmp_path)
    composed = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())["controller"]
    assert composed["mode"] == mode and composed["residual_scale"]["x"] == 0.3
    with (run / "metrics.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 3
    s = summary(run / "eval_summary.csv")
    if mode == "residual":
        # the untrained actor outputs about 0: a_bar = a_e + c a is the P controller, which
        # inserts from the default start (both reach the goal in the same number of steps)
        assert s["p_controller"]["success_rate"] == 1.0
        assert s["mddpg"]["mean_steps"] == pytest.approx(s["p_controller"]["mean_steps"], abs=2)
    else:
        # a_bar = c a: an untrained actor barely moves and runs out of steps (K_max = 50)
        assert s["mddpg"]["success_rate"] == 0.0 and s["mddpg"]["mean_steps"] == 50
        # the baseline row is still the P controller (Eq. 7's zero action), not "stand still"
        assert s["p_controller"]["success_rate"] == 1.0 and s["p_controller"]["mean_steps"] < 50

    run_app("mddpg.evaluate", [f"run={run}", "episodes=1", "start=robustness"], tmp_path)
    out = next((run / "eval").glob("robustness_*"))
    assert set(summary(out / "eval_robustness_summary.csv")) == {"mddpg", "p_controller"}


def test_a_bad_mode_override_is_one_config_error(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.train", "controller.mode=residul", *QUICK],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode != 0
    assert "mode: found the text 'residul'; allowed: multiplicative | residual | direct" in (
        result.stderr
    )
    assert "(did you mean 'residual'?)" in result.stderr and "Traceback" not in result.stderr
