"""mddpg.resources: the user's conf/ and rules/ before the shipped ones, and not-found messages."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from mddpg import resources
from mddpg.resources import ENV_VAR, ConfigNotFoundError, find_file, list_names
from mddpg.schema import ConfigError

SHIPPED = resources.shipped_root().resolve()


@pytest.fixture
def empty_cwd(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty working directory, no MDDPG_CONFIG_PATH."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _write(path: Path, text: str = "name: x\n") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_shipped_root_holds_conf_and_rules() -> None:
    assert (SHIPPED / "conf" / "train.yaml").is_file()
    assert (SHIPPED / "rules" / "reward" / "paper.yaml").is_file()


def test_only_shipped_folders_in_an_empty_dir(empty_cwd: Path) -> None:
    assert resources.config_dirs() == [SHIPPED / "conf"]
    assert resources.rules_dirs() == [SHIPPED / "rules"]
    assert find_file("task", "dual_peg") == SHIPPED / "conf" / "task" / "dual_peg.yaml"
    assert find_file("rules", "reward/paper") == SHIPPED / "rules" / "reward" / "paper.yaml"
    assert (
        find_file("rules/controller", "paper_sim")
        == SHIPPED / "rules" / "controller" / "paper_sim.yaml"
    )


def test_checkout_root_as_cwd_is_not_searched_twice(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(SHIPPED)
    assert resources.config_dirs() == [SHIPPED / "conf"]
    assert resources.rules_dirs() == [SHIPPED / "rules"]


def test_user_folders_come_first_and_shadow(empty_cwd: Path) -> None:
    mine = _write(empty_cwd / "conf" / "task" / "my_task.yaml")
    shadow = _write(empty_cwd / "conf" / "task" / "dual_peg.yaml")
    table = _write(empty_cwd / "rules" / "reward" / "mine.yaml")
    assert resources.config_dirs() == [empty_cwd.resolve() / "conf", SHIPPED / "conf"]
    assert resources.rules_dirs() == [empty_cwd.resolve() / "rules", SHIPPED / "rules"]
    assert find_file("task", "my_task").resolve() == mine.resolve()
    assert find_file("task", "dual_peg").resolve() == shadow.resolve()  # the user's copy wins
    assert find_file("rules", "reward/mine").resolve() == table.resolve()
    assert find_file("rules/reward", "mine").resolve() == table.resolve()
    assert find_file("rules", "reward/paper") == SHIPPED / "rules" / "reward" / "paper.yaml"
    names = list_names("task")
    assert "my_task" in names and "single_peg" in names
    assert names.count("dual_peg") == 1
    assert {"reward/mine", "reward/paper", "controller/paper_sim"} <= set(list_names("rules"))


def test_env_var_replaces_the_working_directory(
    empty_cwd: Path, tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    first, second = tmp_path_factory.mktemp("first"), tmp_path_factory.mktemp("second")
    _write(empty_cwd / "conf" / "task" / "cwd_task.yaml")  # not searched when the variable is set
    a = _write(first / "conf" / "task" / "both.yaml")
    _write(second / "conf" / "task" / "both.yaml")
    b = _write(second / "conf" / "task" / "only_second.yaml")
    monkeypatch.setenv(ENV_VAR, os.pathsep.join([str(first), str(second)]))
    assert resources.user_roots() == [first.resolve(), second.resolve()]
    assert resources.config_dirs() == [
        first.resolve() / "conf",
        second.resolve() / "conf",
        SHIPPED / "conf",
    ]
    assert find_file("task", "both").resolve() == a.resolve()  # first listed wins
    assert find_file("task", "only_second").resolve() == b.resolve()
    assert "cwd_task" not in list_names("task")
    with pytest.raises(ConfigNotFoundError):
        find_file("task", "cwd_task")


def test_env_var_empty_means_working_directory(
    empty_cwd: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(ENV_VAR, "")
    assert resources.user_roots() == [empty_cwd.resolve()]


def test_not_found_lists_folders_names_and_a_hint(empty_cwd: Path) -> None:
    _write(empty_cwd / "conf" / "task" / "my_task.yaml")
    with pytest.raises(ConfigNotFoundError) as info:
        find_file("task", "dual_pegg")
    err = info.value
    assert isinstance(err, ConfigError) and isinstance(err, FileNotFoundError)
    msg = str(err)
    assert msg.startswith("task 'dual_pegg': not found; looked in ")
    assert "conf/task (my_task)" in msg  # the user's folder, relative to the cwd, and its names
    assert f"{SHIPPED / 'conf' / 'task'} (" in msg  # the shipped folder and its names
    assert "dual_peg_authors" in msg and "single_peg" in msg
    assert msg.endswith("(did you mean 'dual_peg'?)")
    assert "\n" not in msg


def test_not_found_names_the_thing(empty_cwd: Path) -> None:
    with pytest.raises(ConfigNotFoundError) as info:
        find_file("rules/controller", "paper_simm", what="controller table")
    msg = str(info.value)
    assert msg.startswith("controller table 'paper_simm': not found; looked in ")
    assert "authors_code, paper_robot, paper_sim" in msg
    assert "(did you mean 'paper_sim'?)" in msg


def test_missing_yaml_path_suggests_the_name(empty_cwd: Path) -> None:
    with pytest.raises(ConfigNotFoundError) as info:
        find_file("rules", "rules/reward/paper.yaml", what="rule table")
    msg = str(info.value)
    assert msg.startswith("rule table file 'rules/reward/paper.yaml': no such file (relative to ")
    assert str(empty_cwd) in msg
    assert "reward/authors_code, reward/paper" in msg
    assert msg.endswith("(did you mean 'reward/paper'?)")


def test_paths_relative_to_cwd_and_absolute(empty_cwd: Path) -> None:
    table = _write(empty_cwd / "tables" / "t.yaml")
    assert find_file("rules", "tables/t.yaml") == Path("tables/t.yaml")
    assert find_file("rules", str(table)) == table
    plain = _write(empty_cwd / "no_suffix")
    assert find_file("task", str(plain)) == plain  # an existing file without .yaml: a path


def test_missing_env_var_root_is_reported(empty_cwd: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A mistyped folder in the variable is an error at once, also for a name the shipped
    folders hold (it would silently leave the user's own tables unused)."""
    missing = empty_cwd / "typo"
    monkeypatch.setenv(ENV_VAR, str(missing))
    for name in ("my_task", "dual_peg"):
        with pytest.raises(ConfigError) as info:
            find_file("task", name)
        assert str(info.value) == (
            f"environment: {ENV_VAR}: found '{missing}' (no such folder); allowed: folders "
            f"holding conf/ and/or rules/ (mddpg-init DIR makes one), separated by "
            f"'{os.pathsep}', or {ENV_VAR} unset"
        )
    (missing / "notes").mkdir(parents=True)
    with pytest.raises(ConfigError, match="neither conf/ nor rules/ in it"):
        resources.user_roots()
