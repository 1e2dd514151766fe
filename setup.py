"""Build glue: the wheel carries the repository's ``conf/`` and ``rules/`` as ``mddpg/_shipped/``.

The folders stay at the top of the repository (where users and the Hydra apps of a checkout read
them); ``build_py`` copies their YAML files into the build tree so that a wheel (``pip install .``,
``pip wheel .``, ``python -m build``) holds ``mddpg/_shipped/conf/**`` and
``mddpg/_shipped/rules/**``, which :func:`mddpg.resources.shipped_root` finds. An editable
install copies nothing and keeps reading the checkout's folders. ``MANIFEST.in`` puts the
folders into the sdist. All metadata is in ``pyproject.toml``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
SHIPPED = ("conf", "rules")  # top-level folders copied into the package
TARGET = Path("mddpg", "_shipped")


def _shipped_files() -> list[tuple[Path, Path]]:
    """``(source, path inside the package tree)`` of every YAML file of the shipped folders."""
    out = []
    for folder in SHIPPED:
        base = ROOT / folder
        if not base.is_dir():
            raise FileNotFoundError(f"{base}: the shipped folder is missing from the source tree")
        for source in sorted(base.rglob("*.yaml")):
            out.append((source, TARGET / folder / source.relative_to(base)))
    return out


class BuildPyWithShipped(build_py):
    """``build_py`` that also copies ``conf/`` and ``rules/`` into ``mddpg/_shipped/``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # editable: the package reads the checkout's folders
        shutil.rmtree(Path(self.build_lib, TARGET), ignore_errors=True)  # no stale files
        for source, relative in _shipped_files():
            target = Path(self.build_lib, relative)
            target.parent.mkdir(parents=True, exist_ok=True)
            self.copy_file(str(source), str(target), preserve_mode=False)

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:
        outputs = list(super().get_outputs(include_bytecode))
        if not getattr(self, "editable_mode", False):
            outputs += [str(Path(self.build_lib, rel)) for _, rel in _shipped_files()]
        return outputs


setup(cmdclass={"build_py": BuildPyWithShipped})
