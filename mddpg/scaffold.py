"""``mddpg-init [DIR]``: copy the shipped ``conf/`` and ``rules/`` into DIR to edit them.

Folders ``./conf`` and ``./rules`` of the working directory (or of the folders listed in
``$MDDPG_CONFIG_PATH``) are searched before the shipped ones (:mod:`mddpg.resources`), so after
``mddpg-init`` a new ``conf/task/my_task.yaml`` is ``mddpg-train task=my_task``, and an edited
copy replaces the shipped file of the same name. Existing files are never overwritten unless
``--force`` is given.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

from mddpg.resources import ENV_VAR, shipped_root

FOLDERS = ("conf", "rules")


def shipped_files() -> list[Path]:
    """The shipped YAML files as paths relative to :func:`shipped_root` (``conf/train.yaml``...)."""
    root = shipped_root()
    return sorted(
        p.relative_to(root) for folder in FOLDERS for p in (root / folder).rglob("*.yaml")
    )


def init(target: Path, force: bool = False) -> list[Path]:
    """Copy the shipped files into ``target``; returns the files written (relative paths).

    Raises FileExistsError naming the first existing file (unless ``force``), ValueError when
    ``target`` is where the shipped folders are.
    """
    root = shipped_root().resolve()
    target = target.expanduser().resolve()
    if target == root:
        raise ValueError(f"{target} holds the shipped conf/ and rules/ themselves")
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target} is a file, not a folder")
    files = shipped_files()
    for folder in sorted({p for f in files for p in (target / f).parents if p != target}):
        if target in folder.parents and folder.exists() and not folder.is_dir():
            raise ValueError(f"{folder} is a file where a folder of copies goes")
    existing = [f for f in files if (target / f).exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise FileExistsError(f"{target / existing[0]}{more} already exist")
    for f in files:
        (target / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / f, target / f)
    return files


def _summary(target: Path, files: list[Path]) -> str:
    """What was written (one line per folder) and how to use it."""
    by_folder: dict[str, list[str]] = {}
    for f in files:
        by_folder.setdefault(f.parent.as_posix(), []).append(f.name)
    lines = [f"mddpg-init: wrote {len(files)} files into {target}:"]
    lines += [f"  {folder}/: {' '.join(names)}" for folder, names in sorted(by_folder.items())]
    here = target.resolve() == Path.cwd().resolve()
    where = "here" if here else f"in {target} (or set {ENV_VAR}={target})"
    lines += [
        f"Run the commands {where}: ./conf and ./rules come before the shipped ones.",
        "  a new task:  conf/task/my_task.yaml       -> mddpg-train task=my_task",
        "  a new table: rules/reward/mine.yaml       -> mddpg-train rules/reward@reward_rules=mine",
        "               (mddpg-plot-rules rules=reward/mine; load_rule_system('reward/mine'))",
        "An edited copy replaces the shipped file of the same name; delete the copies you do not"
        " change to keep the shipped ones (they may change with new versions).",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point (``mddpg-init``); returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="mddpg-init",
        description="Copy the shipped conf/ and rules/ into DIR, to edit them or add your own "
        "tasks and tables.",
    )
    parser.add_argument("dir", nargs="?", default=".", help="target folder (default: .)")
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    args = parser.parse_args(argv)
    target = Path(args.dir)
    try:
        files = init(target, force=args.force)
    except FileExistsError as exc:
        print(f"mddpg-init: {exc}; nothing written (--force overwrites)", file=sys.stderr)
        return 1
    except ValueError as exc:
        print(f"mddpg-init: {exc}; nothing written", file=sys.stderr)
        return 1
    except OSError as exc:  # a folder that cannot be made or written (read-only, no permission)
        from mddpg.cli import user_path_error

        line = user_path_error(exc, "a folder this user can create and write")
        if line is None:
            raise
        print(f"mddpg-init: {line}", file=sys.stderr)
        return 1
    print(_summary(target, files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
