"""Where configs and rule tables are found: the user's folders first, then the shipped ones.

The shipped ``conf/`` and ``rules/`` are the repository's top-level folders in a checkout and
``mddpg/_shipped/{conf,rules}`` in an installed wheel. A user's own folders are searched first:
``./conf`` and ``./rules`` in the working directory, or, when the environment variable
:data:`ENV_VAR` is set, ``<dir>/conf`` and ``<dir>/rules`` of each folder it lists
(``os.pathsep``-separated, first wins). ``mddpg-init`` copies the shipped folders to start from.

This module imports nothing of the project but :mod:`mddpg.schema`.
"""

from __future__ import annotations

import os
from pathlib import Path

from mddpg.schema import ConfigError, did_you_mean

__all__ = [
    "ENV_VAR",
    "ConfigNotFoundError",
    "config_dirs",
    "find_file",
    "list_names",
    "rules_dirs",
    "shipped_root",
    "user_roots",
]

ENV_VAR = "MDDPG_CONFIG_PATH"
PACKAGE_DIR = Path(__file__).resolve().parent


class ConfigNotFoundError(ConfigError, FileNotFoundError):
    """A named config or table that is in none of the searched folders."""


def shipped_root() -> Path:
    """The folder holding the shipped ``conf/`` and ``rules/`` (wheel or checkout)."""
    inside = PACKAGE_DIR / "_shipped"
    return inside if (inside / "conf").is_dir() else PACKAGE_DIR.parent


def user_roots() -> list[Path]:
    """Folders whose ``conf/`` and ``rules/`` come before the shipped ones, in order."""
    value = os.environ.get(ENV_VAR)
    if value:
        return [Path(p).expanduser().resolve() for p in value.split(os.pathsep) if p]
    return [Path.cwd().resolve()]


def _dirs(kind: str) -> list[Path]:
    shipped = (shipped_root() / kind).resolve()
    found = [r / kind for r in user_roots() if (r / kind).is_dir() and (r / kind) != shipped]
    return [*found, shipped]


def config_dirs() -> list[Path]:
    """Every ``conf/`` folder searched, the user's first."""
    return _dirs("conf")


def rules_dirs() -> list[Path]:
    """Every ``rules/`` folder searched, the user's first."""
    return _dirs("rules")


def _group_dirs(group: str) -> list[Path]:
    """``"task"`` -> ``<conf>/task`` folders; ``"rules/controller"`` -> ``<rules>/controller``."""
    if group == "rules" or group.startswith("rules/"):
        sub = group[len("rules/") :] if group != "rules" else ""
        return [d / sub for d in rules_dirs()]
    return [d / group for d in config_dirs()]


def list_names(group: str) -> list[str]:
    """Names of the YAML files of a group over every searched folder, sorted, unique."""
    names = {
        p.relative_to(d).with_suffix("").as_posix()
        for d in _group_dirs(group)
        if d.is_dir()
        for p in d.rglob("*.yaml")
    }
    return sorted(names)


def find_file(group: str, name: str | Path, what: str | None = None) -> Path:
    """The YAML file for ``name`` in ``group``: a path (relative to the working directory) or a
    name such as ``dual_peg`` (``group="task"``) or ``paper`` (``group="rules/reward"``).

    Raises :class:`ConfigNotFoundError` listing the folders searched and the names they hold.
    """
    what = what or group
    text = str(name)
    path = Path(text).expanduser()
    if path.suffix in (".yaml", ".yml") or path.is_file():
        if path.is_file():
            return path
        raise ConfigNotFoundError(str(path), "", f"no such {what} file")
    for folder in _group_dirs(group):
        candidate = folder / f"{text}.yaml"
        if candidate.is_file():
            return candidate
    known = list_names(group)
    where = ", ".join(str(d) for d in _group_dirs(group))
    raise ConfigNotFoundError(
        f"{what} '{text}'",
        "",
        f"not found in {where}; known: {', '.join(known) or 'none'}{did_you_mean(text, known)}",
    )
