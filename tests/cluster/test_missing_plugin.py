"""A launcher or sweeper of an extra that is not installed: one line naming the extra."""

from __future__ import annotations

import sys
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


def test_mddpg_train_without_the_submitit_plugin_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    """Catches: ``hydra/launcher=submitit_slurm`` without the cluster extra ending in Hydra's
    RuntimeError traceback. The plugin is hidden from Hydra's plugin registry."""
    from hydra.core.plugins import Plugins

    registry = Plugins.instance().class_name_to_class
    for name in [n for n in registry if "submitit" in n]:
        monkeypatch.delitem(registry, name)
    monkeypatch.chdir(tmp_path)
    argv = ["mddpg-train", "-m", "hydra/launcher=submitit_slurm", "train.episodes=1"]
    monkeypatch.setattr(sys, "argv", [*argv, f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    from mddpg.train import main

    with pytest.raises(SystemExit) as exited:
        main()
    message = str(exited.value.code)
    assert message.startswith("error: hydra/launcher=submitit_slurm|submitit_local: its plugin")
    assert "pip install 'mddpg[cluster]'" in message and "\n" not in message
    assert not list(tmp_path.glob("sweep/*/metrics.csv"))  # nothing ran
