"""A launcher or sweeper of an extra that is not installed: one line naming the extra."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mddpg.cli import missing_plugin

SLURM = "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"


def test_hydras_unknown_plugin_error_names_the_extra() -> None:
    line = missing_plugin(RuntimeError(f"Unknown plugin class : '{SLURM}'"))
    assert line is not None
    assert line.startswith("hydra/launcher=submitit_slurm|submitit_local: its plugin is not")
    assert "pip install 'mddpg[cluster]'" in line and "hydra/launcher=joblib" in line


@pytest.mark.parametrize(
    ("module", "extra"), [("submitit", "cluster"), ("ray", "cluster"), ("optuna", "tune")]
)
def test_a_plugins_missing_package_names_the_extra(module: str, extra: str) -> None:
    exc = ModuleNotFoundError(f"No module named '{module}'", name=module)
    line = missing_plugin(exc)
    assert line is not None and f"pip install 'mddpg[{extra}]'" in line


def test_other_errors_are_not_taken_for_a_missing_plugin() -> None:
    """Catches: every RuntimeError or missing module turned into an install hint (a bug's
    traceback hidden)."""
    assert missing_plugin(RuntimeError("shapes do not match")) is None
    assert missing_plugin(ModuleNotFoundError("No module named 'foo'", name="foo")) is None
    assert missing_plugin(ImportError("cannot import name 'x'")) is None
    # ray installed but another version: a missing submodule is not a missing plugin
    assert (
        missing_plugin(ModuleNotFoundError("No module named 'ray.util.x'", name="ray.util.x"))
        is None
    )


def test_mddpg_train_without_the_submitit_plugin_is_one_line(tmp_path: Path) -> None:
    """Catches: ``hydra/launcher=submitit_slurm`` without the cluster extra ending in Hydra's
    RuntimeError traceback. ``mddpg-train``'s main runs in a subprocess with the plugin removed
    from Hydra's plugin registry (in this process Hydra's logging setup would outlive the test).
    """
    code = textwrap.dedent(
        f"""
        import sys
        from hydra.core.plugins import Plugins

        registry = Plugins.instance().class_name_to_class
        for name in [n for n in registry if "submitit" in n]:
            del registry[name]
        sys.argv = ["mddpg-train", "-m", "hydra/launcher=submitit_slurm", "train.episodes=1",
                    "hydra.sweep.dir={tmp_path / "sweep"}"]
        from mddpg.train import main

        main()
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 1, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("error: hydra/launcher=submitit_slurm|submitit_local: its plugin"), last
    assert "pip install 'mddpg[cluster]'" in last
    assert not list(tmp_path.glob("sweep/*/metrics.csv"))  # nothing ran
