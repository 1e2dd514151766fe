"""Hydra search path of mddpg's apps: the user's folders first, then the shipped ones.

For an app whose primary config folder is mddpg's shipped ``conf/`` (every ``mddpg-*`` command,
and ``initialize_config_dir(mddpg.config.CONF_DIR)``), :class:`MddpgSearchPathPlugin` makes the
search path (``mddpg-train --info searchpath``)::

    hydra         pkg://hydra.conf
    mddpg-user    file://<user>/conf              each user conf/ folder (mddpg.resources)
    main          <shipped>/conf
    mddpg-rules   mddpg-rules://<user>/rules      each user rules/ folder, then the shipped one
    mddpg-rules   mddpg-rules://<shipped>/rules
    schema        structured://

Hydra takes a config from the first entry that has it, so a user's ``conf/task/my_task.yaml`` or
``rules/reward/paper.yaml`` is found, and shadows a shipped file of the same name. The folders
are :func:`mddpg.resources.config_dirs` and :func:`mddpg.resources.rules_dirs`.
:class:`RulesConfigSource` serves a ``rules/`` folder as the config group ``rules``
(``rules/reward/paper`` -> ``<dir>/reward/paper.yaml``) without making the folder around it a
config root. Other Hydra apps are left untouched, and this module does not import mddpg unless
the app is one of mddpg's (``import mddpg`` loads gymnasium).
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from hydra.core.config_search_path import ConfigSearchPath, SearchPathQuery
from hydra.core.object_type import ObjectType
from hydra.plugins.config_source import ConfigLoadError, ConfigResult, ConfigSource
from hydra.plugins.search_path_plugin import SearchPathPlugin
from omegaconf import OmegaConf

USER_PROVIDER = "mddpg-user"
RULES_PROVIDER = "mddpg-rules"
RULES_SCHEME = "mddpg-rules"
RULES_GROUP = "rules"


class RulesConfigSource(ConfigSource):
    """A folder of rule tables as the config group ``rules``: ``mddpg-rules://<dir>``.

    The config path ``rules/<sub>/<name>`` is the file ``<dir>/<sub>/<name>.yaml``; nothing
    outside the group ``rules`` is served.
    """

    def __init__(self, provider: str, path: str) -> None:
        if "://" not in path:
            path = f"{self.scheme()}://{path}"
        super().__init__(provider=provider, path=path)

    @staticmethod
    def scheme() -> str:
        return RULES_SCHEME

    def _local(self, config_path: str) -> str | None:
        """The file-system path of a config path, or None outside the group ``rules``."""
        config_path = config_path.strip("/")
        if config_path == RULES_GROUP:
            return self.path
        if config_path.startswith(RULES_GROUP + "/"):
            return os.path.join(self.path, config_path[len(RULES_GROUP) + 1 :])
        return None

    def available(self) -> bool:
        return os.path.isdir(self.path)

    def is_group(self, config_path: str) -> bool:
        if config_path.strip("/") == "":
            return self.available()
        local = self._local(config_path)
        return local is not None and os.path.isdir(local)

    def is_config(self, config_path: str) -> bool:
        local = self._local(self._normalize_file_name(config_path))
        return local is not None and os.path.isfile(local)

    def load_config(self, config_path: str) -> ConfigResult:
        local = self._local(self._normalize_file_name(config_path))
        if local is None or not os.path.isfile(local):
            raise ConfigLoadError(f"Config not found: {config_path} in {self.full_path()}")
        with open(local, encoding="utf-8") as f:
            header = ConfigSource._get_header_dict(f.read(512))
            f.seek(0)
            cfg = OmegaConf.load(f)
        return ConfigResult(
            config=cfg, path=self.full_path(), provider=self.provider, header=header
        )

    def list(self, config_path: str, results_filter: ObjectType | None) -> list[str]:
        files: list[str] = []
        if config_path.strip("/") == "":
            if self.available() and results_filter in (None, ObjectType.GROUP):
                files.append(RULES_GROUP)
            return files
        local = self._local(config_path)
        if local is None or not os.path.isdir(local):
            return files
        for name in os.listdir(local):
            self._list_add_result(
                files=files,
                file_path=f"{config_path.strip('/')}/{name}",
                file_name=name,
                results_filter=results_filter,
            )
        return sorted(set(files))


def _mddpg_conf_candidates() -> set[str]:
    """Where mddpg's shipped ``conf/`` can be, found without importing mddpg."""
    try:
        spec = importlib.util.find_spec("mddpg")
    except (ImportError, ValueError):
        return set()
    out: set[str] = set()
    for location in (spec.submodule_search_locations or []) if spec else []:
        package = Path(location).resolve()
        out.add(str(package / "_shipped" / "conf"))
        out.add(str(package.parent / "conf"))
    return out


def _local_path(path: str) -> str | None:
    """A ``file://`` or plain search-path entry as a resolved folder, else None."""
    if path.startswith("file://"):
        path = path[len("file://") :]
    elif "://" in path:
        return None
    return str(Path(path).resolve())


class MddpgSearchPathPlugin(SearchPathPlugin):
    """Puts the user's ``conf/`` folders before mddpg's primary one and every ``rules/`` folder
    (user's first) after it, for mddpg's apps only."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        entries = list(search_path.get_path())
        if any(e.provider in (USER_PROVIDER, RULES_PROVIDER) for e in entries):
            return  # already done (the plugin registered twice)
        main = [e for e in entries if e.provider == "main"]
        if not main:
            return
        primary = _local_path(main[0].path)
        if primary is None or primary not in _mddpg_conf_candidates():
            return
        try:
            from mddpg import resources
        except ImportError:  # an mddpg older than this plugin (e.g. a past commit on PYTHONPATH)
            return
        shipped_conf = (resources.shipped_root() / "conf").resolve()
        if primary != str(shipped_conf):
            return
        for folder in resources.config_dirs()[:-1]:
            search_path.prepend(USER_PROVIDER, f"file://{folder}", anchor=SearchPathQuery("main"))
        anchor = SearchPathQuery("main")
        for folder in resources.rules_dirs():
            search_path.append(RULES_PROVIDER, f"{RULES_SCHEME}://{folder}", anchor=anchor)
            anchor = SearchPathQuery(RULES_PROVIDER)
