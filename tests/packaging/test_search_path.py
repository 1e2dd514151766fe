"""mddpg's Hydra plugin: user conf/ and rules/ before the shipped ones, for mddpg's apps only."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.object_type import ObjectType

from hydra_plugins.mddpg_searchpath.mddpg_searchpath import RulesConfigSource
from mddpg.config import CONF_DIR, RULES_DIR, group_source, register_resolvers
from mddpg.resources import ENV_VAR


@pytest.fixture
def user_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working directory with a user task, a user table and a shadow of the shipped table."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "conf" / "task").mkdir(parents=True)
    (tmp_path / "rules" / "reward").mkdir(parents=True)
    task = (CONF_DIR / "task" / "dual_peg.yaml").read_text()
    (tmp_path / "conf" / "task" / "my_task.yaml").write_text(
        task.replace("name: dual_peg", "name: my_task")
    )
    table = (RULES_DIR / "reward" / "paper.yaml").read_text()
    mine = re.sub(r"(?m)^description: .*$", "description: MINE", table)
    (tmp_path / "rules" / "reward" / "mine.yaml").write_text(mine)
    return tmp_path


def _sources() -> list[tuple[str, str]]:
    loader = GlobalHydra.instance().config_loader()
    return [(s.provider, s.full_path()) for s in loader.get_sources()]  # type: ignore[attr-defined]


@pytest.fixture
def mddpg_hydra() -> Iterator[None]:
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        yield


def test_search_path_order(user_dir: Path) -> None:
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        sources = _sources()
    here = user_dir.resolve()
    assert sources == [
        ("hydra", "pkg://hydra.conf"),
        ("mddpg-user", f"file://{here / 'conf'}"),
        ("main", f"file://{CONF_DIR}"),
        ("mddpg-rules", f"mddpg-rules://{here / 'rules'}"),
        ("mddpg-rules", f"mddpg-rules://{RULES_DIR.resolve()}"),
        ("schema", "structured://"),
    ]


def test_no_user_entries_in_an_empty_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, mddpg_hydra: None
) -> None:
    providers = [p for p, _ in _sources()]
    assert providers == ["hydra", "main", "mddpg-rules", "schema"]


def test_env_var_folders_in_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for root in (a, b):
        (root / "conf").mkdir(parents=True)
        (root / "rules").mkdir()
    monkeypatch.setenv(ENV_VAR, os.pathsep.join([str(a), str(b)]))
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        sources = _sources()
    assert sources[1:6] == [
        ("mddpg-user", f"file://{a.resolve() / 'conf'}"),
        ("mddpg-user", f"file://{b.resolve() / 'conf'}"),
        ("main", f"file://{CONF_DIR}"),
        ("mddpg-rules", f"mddpg-rules://{a.resolve() / 'rules'}"),
        ("mddpg-rules", f"mddpg-rules://{b.resolve() / 'rules'}"),
    ]


def test_other_apps_are_left_alone(user_dir: Path) -> None:
    other = user_dir / "other_app"
    other.mkdir()
    (other / "app.yaml").write_text("x: 1\n")
    register_resolvers()
    with initialize_config_dir(config_dir=str(other), version_base="1.3"):
        providers = [p for p, _ in _sources()]
    assert providers == ["hydra", "main", "schema"]


def test_user_task_and_table_are_found(user_dir: Path, mddpg_hydra: None) -> None:
    cfg = compose("train", overrides=["task=my_task", "rules/reward@reward_rules=mine"])
    assert cfg.task.name == "my_task"
    assert cfg.reward_rules.description == "MINE"
    rules = compose("plot_rules", overrides=["rules=reward/mine"])
    assert rules.rules.description == "MINE"
    default = compose("train")
    assert default.task.name == "dual_peg"
    assert default.reward_rules.description != "MINE"


def test_user_copy_shadows_the_shipped_file(user_dir: Path, mddpg_hydra: None) -> None:
    shutil.copy(user_dir / "rules" / "reward" / "mine.yaml", user_dir / "rules/reward/paper.yaml")
    train = (CONF_DIR / "train.yaml").read_text().replace("seed: 0", "seed: 7")
    (user_dir / "conf" / "train.yaml").write_text(train)
    cfg = compose("train")
    assert cfg.seed == 7  # the user's primary config
    assert cfg.reward_rules.description == "MINE"  # the user's rules/reward/paper.yaml
    assert compose("plot_rules").rules.description == "MINE"


def test_group_options_list_user_and_shipped(user_dir: Path, mddpg_hydra: None) -> None:
    repo = GlobalHydra.instance().config_loader()
    assert "my_task" in repo.get_group_options("task")  # type: ignore[attr-defined]
    assert "dual_peg" in repo.get_group_options("task")  # type: ignore[attr-defined]
    assert {"mine", "paper", "authors_code"} <= set(
        repo.get_group_options("rules/reward")  # type: ignore[attr-defined]
    )


def test_group_source_names_the_file_used(user_dir: Path, mddpg_hydra: None) -> None:
    cfg = compose(
        "train",
        overrides=["task=my_task", "rules/reward@reward_rules=mine", "reward_rules.output=reward"],
        return_hydra_config=True,
    )
    HydraConfig.instance().set_config(cfg)
    try:
        assert group_source("task") == "conf/task/my_task.yaml"  # the user's, relative to cwd
        assert (
            group_source("rules/reward", "reward_rules")
            == "rules/reward/mine.yaml with overrides reward_rules.output=reward"
        )
        shipped = group_source("rules/controller", "controller")  # shipped: absolute
        assert shipped == str((RULES_DIR / "controller" / "paper_sim.yaml").resolve())
    finally:
        HydraConfig.instance().cfg = None  # type: ignore[assignment]


def test_rules_source_serves_only_the_rules_group() -> None:
    source = RulesConfigSource("mddpg-rules", f"mddpg-rules://{RULES_DIR}")
    assert source.available()
    assert source.list("", ObjectType.GROUP) == ["rules"]
    assert source.list("", ObjectType.CONFIG) == []
    assert source.list("rules", ObjectType.GROUP) == ["controller", "exploration", "reward"]
    assert source.list("rules/reward", ObjectType.CONFIG) == ["authors_code", "paper"]
    assert source.is_group("rules/reward") and not source.is_group("task")
    assert source.is_config("rules/reward/paper") and not source.is_config("reward/paper")
    result = source.load_config("rules/reward/paper")
    assert result.config["output"] == "reward"
    assert result.path == f"mddpg-rules://{RULES_DIR}"


def test_cli_info_searchpath(user_dir: Path) -> None:
    """``mddpg-eval-rules --info searchpath`` (the same plugin as every command) shows the order."""
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    script = Path(sys.executable).parent / "mddpg-eval-rules"
    out = subprocess.run(
        [str(script), "--info", "searchpath"],
        cwd=user_dir,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("| ") and "://" in ln]
    providers = [ln.split("|")[1].strip() for ln in lines]
    assert providers == ["hydra", "mddpg-user", "main", "mddpg-rules", "mddpg-rules", "schema"]
    assert str(user_dir.resolve() / "conf") in lines[1]
    assert str(user_dir.resolve() / "rules") in lines[3]
