"""Where configs and rule tables are found: the user's folders first, then the shipped ones.

The shipped ``conf/`` and ``rules/`` are the repository's top-level folders in a checkout (and in
an editable install) and ``mddpg/_shipped/{conf,rules}`` in an installed wheel (``setup.py``
copies them there at build time). A user's own folders are searched first: ``./conf`` and
``./rules`` in the working directory, or, when the environment variable :data:`ENV_VAR` is set,
``<dir>/conf`` and ``<dir>/rules`` of each folder it lists (``os.pathsep``-separated, first wins;
the working directory is then not searched). ``mddpg-init`` copies the shipped folders to start
from. The Hydra apps search the same folders in the same order
(``hydra_plugins/mddpg_searchpath``).

Groups: ``"task"`` (and any other folder of ``conf/``: ``"exp"``, ``"reward"``...) name files in
``<conf>/<group>/``; ``"rules"`` names files in ``<rules>/`` by their sub-path
(``"reward/paper"``); ``"rules/<sub>"`` names files in ``<rules>/<sub>/`` (``"paper"``).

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
SUFFIXES = (".yaml", ".yml")


class ConfigNotFoundError(ConfigError, FileNotFoundError):
    """A named config or table that is in none of the searched folders."""


def shipped_root() -> Path:
    """The folder holding the shipped ``conf/`` and ``rules/``: ``mddpg/_shipped`` in a wheel,
    else the checkout root (the parent of the package)."""
    inside = PACKAGE_DIR / "_shipped"
    return inside if (inside / "conf").is_dir() else PACKAGE_DIR.parent


def user_roots() -> list[Path]:
    """Folders whose ``conf/`` and ``rules/`` come before the shipped ones, in order: those
    listed by :data:`ENV_VAR` when it is set (and not empty), else the working directory."""
    value = os.environ.get(ENV_VAR, "").strip()
    if not value:
        return [Path.cwd().resolve()]
    roots = [Path(p).expanduser().resolve() for p in value.split(os.pathsep) if p.strip()]
    for root in roots:  # a mistyped folder would silently leave the user's tables unused
        if not ((root / "conf").is_dir() or (root / "rules").is_dir()):
            held = "no such folder" if not root.exists() else "neither conf/ nor rules/ in it"
            raise ConfigError(
                "environment",
                ENV_VAR,
                f"found '{root}' ({held}); allowed: folders holding conf/ and/or rules/ "
                f"(mddpg-init DIR makes one), separated by '{os.pathsep}', or {ENV_VAR} unset",
            )
    return roots


def _dirs(kind: str) -> list[Path]:
    """Every existing ``<root>/<kind>`` of the user's roots, then the shipped one (no repeats)."""
    shipped = (shipped_root() / kind).resolve()
    out: list[Path] = []
    for root in user_roots():
        folder = (root / kind).resolve()
        if folder.is_dir() and folder != shipped and folder not in out:
            out.append(folder)
    return [*out, shipped]


def config_dirs() -> list[Path]:
    """Every ``conf/`` folder searched, the user's first, the shipped one last."""
    return _dirs("conf")


def rules_dirs() -> list[Path]:
    """Every ``rules/`` folder searched, the user's first, the shipped one last."""
    return _dirs("rules")


def _group_dirs(group: str) -> list[Path]:
    """``"task"`` -> ``<conf>/task`` folders; ``"rules/controller"`` -> ``<rules>/controller``."""
    group = group.strip("/")
    if group == "rules" or group.startswith("rules/"):
        sub = group[len("rules/") :] if group != "rules" else ""
        return [d / sub if sub else d for d in rules_dirs()]
    return [d / group for d in config_dirs()]


def _names_in(folder: Path) -> list[str]:
    """The YAML files under ``folder`` as names (sub-path without suffix), sorted."""
    if not folder.is_dir():
        return []
    return sorted(
        p.relative_to(folder).with_suffix("").as_posix()
        for p in folder.rglob("*")
        if p.suffix in SUFFIXES and p.is_file()
    )


def list_names(group: str) -> list[str]:
    """Names of the YAML files of a group over every searched folder, sorted, unique."""
    return sorted({n for d in _group_dirs(group) for n in _names_in(d)})


def list_groups() -> list[str]:
    """The config groups of every searched ``conf/`` (folders holding YAML files) and the rule
    tables' ``rules/<kind>`` groups, sorted (claims files and run folders left out)."""
    found: set[str] = set()
    for prefix, roots in (("", config_dirs()), ("rules/", rules_dirs())):
        for root in roots:
            for f in root.rglob("*"):
                if f.suffix in SUFFIXES and f.is_file() and f.parent != root:
                    found.add(prefix + f.parent.relative_to(root).as_posix())
    return sorted(g for g in found if ".hydra" not in g and g != "report/claims")


def shown_path(path: Path) -> str:
    """A path for messages: relative to the working directory when inside it."""
    try:
        return path.relative_to(Path.cwd().resolve()).as_posix() or "."
    except ValueError:
        return str(path)


def _looked_in(group: str) -> str:
    """``'<folder> (a, b), <folder> (nothing)'`` over the searched folders of a group, plus the
    user roots that hold no folder of that kind (a mistyped :data:`ENV_VAR` shows here)."""
    parts = []
    for d in _group_dirs(group):
        names = _names_in(d)
        held = ", ".join(names) if names else ("nothing" if d.is_dir() else "no such folder")
        parts.append(f"{shown_path(d)} ({held})")
    kind = "rules" if group.strip("/").split("/")[0] == "rules" else "conf"
    missing = [r for r in user_roots() if not (r / kind).is_dir()]
    if os.environ.get(ENV_VAR, "").strip() and missing:
        roots = ", ".join(str(r) for r in missing)
        parts.append(f"{ENV_VAR} lists {roots} without a {kind}/ folder")
    return "; ".join(parts)


def _as_name(text: str, group: str) -> str:
    """A path-like text reduced to a name of ``group``, for "did you mean" hints:
    ``rules/reward/paper.yaml`` -> ``reward/paper`` (group ``rules``)."""
    stem = text[: -len(Path(text).suffix)] if Path(text).suffix in SUFFIXES else text
    parts = [p for p in Path(stem).as_posix().split("/") if p not in ("", ".")]
    if parts[:1] == ["conf"]:
        parts = parts[1:]
    for component in group.strip("/").split("/"):
        if len(parts) < 2 or parts[0] != component:
            break
        parts = parts[1:]
    return "/".join(parts)


def find_file(group: str, name: str | Path, what: str | None = None) -> Path:
    """The YAML file for ``name`` in ``group``.

    ``name`` is either a path (ending in ``.yaml``/``.yml``, relative to the working directory or
    absolute) or a name looked up in the group's folders, the user's first: ``"dual_peg"``
    (``group="task"``), ``"reward/paper"`` (``group="rules"``), ``"paper"``
    (``group="rules/reward"``). ``what`` names the thing in messages (default: the group).

    Raises :class:`ConfigNotFoundError` naming the folders searched and the names they hold.
    """
    what = what or group
    text = str(name)
    path = Path(text).expanduser()
    if path.suffix in SUFFIXES:
        if path.is_file():
            return path
        known = list_names(group)
        hint = did_you_mean(_as_name(text, group), known)
        raise ConfigNotFoundError(
            f"{what} file '{text}'",
            "",
            f"no such file (relative to {Path.cwd()}); a table in the searched folders is given by"
            f" its name without '.yaml': {', '.join(known) or 'none'}{hint}",
        )
    for folder in _group_dirs(group):
        for suffix in SUFFIXES:
            candidate = folder / f"{text}{suffix}"
            if candidate.is_file():
                return candidate
    if path.is_file():  # a path without a YAML suffix
        return path
    known = list_names(group)
    raise ConfigNotFoundError(
        f"{what} '{text}'",
        "",
        f"not found; looked in {_looked_in(group)}{did_you_mean(_as_name(text, group), known)}",
    )
