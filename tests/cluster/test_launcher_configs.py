"""The launcher configs: the default (joblib), the shipped ones (conf/hydra/launcher/), the
dependencies that install them, and a user's own launcher file in ./conf."""

from __future__ import annotations

import dataclasses
import importlib
import subprocess
import warnings
from pathlib import Path
from typing import Any

import pytest
from omegaconf import OmegaConf

from mddpg.config import CONF_DIR, REPO_ROOT, register_resolvers

from .conftest import mddpg_train, need

SHIPPED = ("submitit_slurm", "submitit_local", "ray")
# each shipped file completes the plugin's built-in config of the same name
SUBMITIT = ("hydra_plugins.hydra_submitit_launcher", "hydra-submitit-launcher")
RAY = ("hydra_plugins.hydra_ray_launcher", "hydra-ray-launcher")
SCHEMAS = {  # name: (plugin, its schema's module and class)
    "submitit_slurm": (SUBMITIT, "config", "SlurmQueueConf"),
    "submitit_local": (SUBMITIT, "config", "LocalQueueConf"),
    "ray": (RAY, "_config", "RayLauncherConf"),
}


def launcher(*overrides: str) -> dict[str, Any]:
    """``hydra.launcher`` of the train app composed with ``overrides``, unresolved."""
    from hydra import compose, initialize_config_dir

    register_resolvers()
    with warnings.catch_warnings():  # as mddpg.cli: the shipped files complete the plugins' own
        warnings.filterwarnings("ignore", r"\s*'hydra/launcher/[\w-]+' is validated against")
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = compose("train", overrides=list(overrides), return_hydra_config=True)
    assert cfg.train.threads == 1  # one torch thread per job: n jobs fill n cores
    return OmegaConf.to_container(cfg.hydra.launcher, resolve=False)


def test_the_default_launcher_is_joblib_with_one_job_per_core() -> None:
    cfg = launcher()
    assert cfg["_target_"] == "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"
    assert cfg["n_jobs"] == -1  # joblib: every core this process may use


def test_joblib_is_a_dependency_and_the_cluster_launchers_an_extra() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    names = [d.split(">")[0].split("=")[0].strip() for d in project["dependencies"]]
    assert "hydra-joblib-launcher" in names
    extras = project["optional-dependencies"]
    for extra in ("cluster", "dev"):  # dev too: CI runs the slow cluster tests
        joined = " ".join(extras[extra])
        assert "hydra-submitit-launcher" in joined and "hydra-ray-launcher" in joined, extra


def test_slurm_asks_for_the_resources_of_one_training_run() -> None:
    cfg = launcher("hydra/launcher=submitit_slurm")
    assert cfg["_target_"].endswith("submitit_launcher.SlurmLauncher")
    assert (cfg["tasks_per_node"], cfg["cpus_per_task"], cfg["nodes"]) == (1, 1, 1)
    assert cfg["mem_gb"] == 2
    assert cfg["timeout_min"] == 30
    assert cfg["partition"] is None  # the user's: hydra.launcher.partition=<name>
    assert cfg["max_num_timeout"] == 0
    assert cfg["submitit_folder"] == "${hydra.sweep.dir}/.submitit/%j"
    local = launcher("hydra/launcher=submitit_local")
    assert local["_target_"].endswith("submitit_launcher.LocalLauncher")
    assert (local["cpus_per_task"], local["mem_gb"], local["timeout_min"]) == (1, 2, 30)


def test_ray_reserves_one_cpu_per_job_and_can_join_an_existing_instance() -> None:
    cfg = launcher("hydra/launcher=ray")
    assert cfg["_target_"] == "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
    assert cfg["ray"]["remote"] == {"num_cpus": 1, "memory": 2 * 1024**3}
    # set, so that the launcher does not put its 75 MB default there, which ray.init refuses
    # when it joins a running instance
    assert cfg["ray"]["init"] == {"address": None, "object_store_memory": None}


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_config_has_exactly_the_plugins_keys(name: str) -> None:
    (plugin, package), module, cls = SCHEMAS[name]
    need(plugin, package)
    schema = getattr(importlib.import_module(f"{plugin}.{module}"), cls)
    shipped = OmegaConf.to_container(
        OmegaConf.load(CONF_DIR / "hydra" / "launcher" / f"{name}.yaml")
    )
    assert set(shipped) == {f.name for f in dataclasses.fields(schema)}
    if name == "ray":  # ray.init and ray.remote: keyword arguments of Ray's functions
        assert set(shipped["ray"]) == {"init", "remote"}


def test_an_override_of_a_resource_is_checked_against_the_plugins_types() -> None:
    need(*SUBMITIT)
    assert launcher("hydra/launcher=submitit_slurm", "hydra.launcher.partition=cpu")[
        "partition"
    ] == "cpu"  # fmt: skip
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException) as err:
        launcher("hydra/launcher=submitit_slurm", "hydra.launcher.timeout_min=long")
    assert "timeout_min" in str(err.value.__cause__) + str(err.value)


def test_a_users_launcher_file_in_conf_extends_a_shipped_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "conf" / "hydra" / "launcher"
    folder.mkdir(parents=True)
    (folder / "my_slurm.yaml").write_text(
        "defaults:\n  - submitit_slurm\n  - _self_\npartition: gpu\ntimeout_min: 90\n"
    )
    monkeypatch.chdir(tmp_path)
    cfg = launcher("hydra/launcher=my_slurm")
    assert (cfg["partition"], cfg["timeout_min"], cfg["mem_gb"]) == ("gpu", 90, 2)
    assert cfg["_target_"].endswith("submitit_launcher.SlurmLauncher")


def test_the_command_shows_the_slurm_resources_without_hydra_warnings(tmp_path: Path) -> None:
    result = subprocess.run(
        [mddpg_train(), "hydra/launcher=submitit_slurm", "--cfg", "hydra", "-p", "hydra.launcher"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    shown = OmegaConf.create(result.stdout.split("\n", 1)[1])  # after '# @package hydra.launcher'
    assert (shown.cpus_per_task, shown.mem_gb, shown.timeout_min) == (1, 2, 30)
    # the shipped file completes the plugin's config of the same name on purpose
    assert "ConfigStore schema" not in result.stderr, result.stderr
