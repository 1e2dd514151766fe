"""mddpg-init: copies the shipped conf/ and rules/, never overwrites unasked; copies are used."""

from __future__ import annotations

from pathlib import Path

import pytest

from mddpg.resources import ENV_VAR, find_file, shipped_root
from mddpg.scaffold import main, shipped_files

SHIPPED = shipped_root()


def test_copies_every_shipped_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "new" / "project"  # created
    assert main([str(target)]) == 0
    files = shipped_files()
    assert Path("conf/train.yaml") in files and Path("rules/reward/paper.yaml") in files
    assert Path("conf/task/dual_peg.yaml") in files
    for f in files:
        assert (target / f).read_bytes() == (SHIPPED / f).read_bytes()
    written = sorted(p.relative_to(target) for p in target.rglob("*") if p.is_file())
    assert written == files
    out = capsys.readouterr().out
    assert out.startswith(f"mddpg-init: wrote {len(files)} files into {target}:")
    assert "  conf/task/: dual_peg.yaml dual_peg_authors.yaml" in out
    assert "  rules/reward/: authors_code.yaml paper.yaml" in out
    assert f"{ENV_VAR}={target}" in out  # not the working directory: how to point at it
    assert "mddpg-train task=my_task" in out


def test_default_is_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    assert "Run the commands here" in capsys.readouterr().out
    assert (tmp_path / "conf" / "train.yaml").is_file()
    # the copies are what the loaders now find
    assert find_file("task", "dual_peg").resolve() == (tmp_path / "conf/task/dual_peg.yaml")
    assert find_file("rules", "reward/paper").resolve() == (tmp_path / "rules/reward/paper.yaml")


def test_refuses_to_overwrite_then_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([str(tmp_path)]) == 0
    edited = tmp_path / "conf" / "train.yaml"
    edited.write_text("edited\n")
    capsys.readouterr()
    assert main([str(tmp_path)]) == 1
    err = capsys.readouterr().err
    files = shipped_files()  # sorted: the first one is named
    assert err == (
        f"mddpg-init: {tmp_path.resolve() / files[0]} and {len(files) - 1} more already exist;"
        " nothing written (--force overwrites)\n"
    )
    assert edited.read_text() == "edited\n"  # untouched
    assert main([str(tmp_path), "--force"]) == 0
    assert edited.read_bytes() == (SHIPPED / "conf" / "train.yaml").read_bytes()


def test_one_existing_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "rules" / "reward").mkdir(parents=True)
    (tmp_path / "rules" / "reward" / "paper.yaml").write_text("mine\n")
    assert main([str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path.resolve() / 'rules/reward/paper.yaml'} already exist" in err
    assert not (tmp_path / "conf").exists()  # nothing written


def test_refuses_the_shipped_folder_and_a_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([str(SHIPPED), "--force"]) == 1
    assert "holds the shipped conf/ and rules/ themselves" in capsys.readouterr().err
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert main([str(plain)]) == 1
    assert "is a file, not a folder" in capsys.readouterr().err


def test_a_folder_that_cannot_be_made_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "afile").write_text("x\n")
    assert main([str(tmp_path / "afile" / "sub")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"mddpg-init: {tmp_path / 'afile' / 'sub'}")
    assert err.endswith(": Not a directory; allowed: a folder this user can create and write")


def test_a_file_where_a_folder_goes_writes_nothing(tmp_path: Path) -> None:
    """``conf/task`` as a file: refused before any copy (it wrote 32 files, then said "nothing
    written"), with or without --force."""
    from mddpg.scaffold import init

    (tmp_path / "conf").mkdir()
    (tmp_path / "conf" / "task").write_text("not a folder\n")
    for force in (False, True):
        with pytest.raises(ValueError, match=r"conf/task is a file where a folder of copies goes"):
            init(tmp_path, force=force)
        assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
            "conf",
            "conf/task",
        ]
