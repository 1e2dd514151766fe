"""What every Hydra command of the project shares: one-line errors and the app decorator.

``@hydra_app("train")`` wraps a task function like ``@hydra.main`` and turns every mistake a user
can make (a wrong group option, an unknown key, an override that does not parse, a YAML error, a
:class:`mddpg.schema.ConfigError` raised by the project's own checks) into one line on stderr
and exit code 1, and so is a file-system error on a path outside the package (an output folder
that cannot be made, a file without permission: :func:`user_path_error`). Anything else is a bug
and keeps its traceback (``MDDPG_TRACEBACK=1`` keeps it for those path errors too).
"""

from __future__ import annotations

import functools
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mddpg.schema import ConfigError, did_you_mean
from mddpg.schema import first_line as _first_line

__all__ = ["format_hydra_error", "hydra_app"]


def _schema_keys(schema: Any, dotted: str) -> list[str] | None:
    """The keys a pydantic ``schema`` allows beside the last part of ``dotted``, if known."""
    from mddpg.schema import model_at

    if schema is None:
        return None
    parts = dotted.split(".")
    parent = model_at(schema, parts[:-1]) if parts[:-1] else schema
    return list(parent.model_fields) if parent is not None else None


def format_hydra_error(exc: BaseException, schema: Any = None) -> str:
    """One line for an error Hydra, OmegaConf or PyYAML raised while composing a config."""
    import yaml
    from hydra.errors import MissingConfigException, OverrideParseException

    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file:
        return _missing_option(exc)
    inner = _cause_of(exc, ConfigError)  # a project check inside Hydra (e.g. a resolver)
    if inner is not None:
        return str(inner)
    marked = _cause_of(exc, yaml.MarkedYAMLError)
    if marked is not None:
        mark = marked.problem_mark or marked.context_mark
        where = f"{mark.name}, line {mark.line + 1}" if mark is not None else "a YAML file"
        problem = " ".join(str(p) for p in (marked.context, marked.problem) if p)
        return f"{where}: YAML error: {problem}"
    ambiguous = re.match(r"Ambiguous value for argument '([^=']+)=([^']*)'", str(exc))
    if ambiguous:  # Hydra's three hints, as one line
        key, value = ambiguous[1], ambiguous[2]
        return (
            f"{key}={value}: a value with a comma, given without -m; allowed: a sweep over it "
            f"(-m {key}={value}), a list ({key}=[{value}]) or a string ({key}='{value}')"
        )
    no_group = re.fullmatch(r"Could not override '([^']+)'\. No match in the defaults list\.",
                            _first_line(str(exc)))  # fmt: skip
    if no_group:
        return _not_a_group(no_group[1], schema)
    in_file = re.fullmatch(
        r"In '([^']+)': Could not override '([^']+)'\.(?: No match in the defaults list\.)?",
        _first_line(str(exc)),
    )
    if in_file:  # a user's exp file: '- override /taks: dual_peg'
        return _no_group_to_override(in_file[1], in_file[2])
    twice = re.fullmatch(r"(\S+) appears more than once in the final defaults list",
                         _first_line(str(exc)))  # fmt: skip
    twice = twice or re.match(r"Multiple values for (\S+)\. To override a value use", str(exc))
    if twice:
        return _chosen_twice(twice[1])
    appended = re.search(r"Could not append to config\. An item is already at '([^']+)'", str(exc))
    if appended:
        key = appended[1]
        given = next((a for a in sys.argv[1:] if a.startswith(f"+{key}=")), f"+{key}=...")
        value = given.split("=", 1)[1]
        return (
            f"{given}: {key} is in the config already ('+' adds a key the config lacks); "
            f"allowed: {key}={value} to change it (or ++{key}={value}: set or add)"
        )
    if isinstance(exc, OverrideParseException):
        hint = ""
        if "LexerNoViableAlt" in exc.message or "mismatched input" in exc.message:
            hint = (
                " (quote a value with characters other than letters, digits and _-./: "
                "key='...', in the shell \"key='...'\")"
            )
        return f"override '{exc.override}' does not parse: {_first_line(exc.message)}{hint}"
    unset = re.search(r"Environment variable '([^']+)' not found", str(exc.__cause__ or exc))
    if unset:
        key = getattr(exc, "full_key", None) or "a key"
        var = unset[1]
        return (
            f"{key}: ${{oc.env:{var}}}: the environment variable {var} is not set; allowed: set "
            f"it, or give a default: ${{oc.env:{var},<default>}}"
        )
    missing_key = re.match(r"Interpolation key '([^']+)' not found", _first_line(str(exc)))
    full_key = getattr(exc, "full_key", None)
    if missing_key and full_key:
        return _missing_interpolation(str(full_key), missing_key[1])
    keyed = _keyed_error(exc, schema)
    if keyed is not None:
        return keyed
    line = _first_line(str(exc))  # a project check in a resolver, its type lost on the way
    return line.removeprefix(f"{ConfigError.__name__} raised while resolving interpolation: ")


def _missing_interpolation(key: str, target: str) -> str:
    """``key: ${target}`` where the config has no ``target``: named where it was set (the
    command line, or the file of the component whose key it is), with the fix for a table's
    own keys (they are composed under its node, so ``${<node>.<key>}``)."""
    from mddpg.config import COMPONENT_GROUPS, group_source

    given = next((a for a in sys.argv[1:] if a.partition("=")[0].lstrip("+~") == key), None)
    node = key.split(".", 1)[0]
    group = next((g for g, n in COMPONENT_GROUPS if n == node), None)
    if given is not None:
        where = f"command line: {given}"
    elif group is not None:
        where = f"{group_source(group, node if group.startswith('rules/') else None)}: {key}"
    else:
        where = f"{_app_file()}{key}"
    hint = ""
    if given is None and group is not None and not target.startswith(f"{node}."):
        hint = (
            f" (a key of the config's top; this file's own keys are under {node}: "
            f"${{{node}.{target}}})"
        )
    return (
        f"{where}: ${{{target}}}: the config has no key {target}{hint}; allowed: an "
        "interpolation of a key the composed config has, from its top"
    )


def _not_a_group(name: str, schema: Any) -> str:
    """``mddpg-eval task=x``: a group choice that this command does not have (its config is
    the run's, or it has no such group)."""
    given = next((a for a in sys.argv[1:] if a.split("=", 1)[0].lstrip("+~") == name), name)
    keys = _schema_keys(schema, name) or []
    allowed = f"; allowed: {', '.join(keys)}" if keys else ""
    return (
        f"{given}: not a choice of this command ({name} is not one of its config groups: a "
        f"command that reads a run uses the run's own {name}){allowed}" + did_you_mean(name, keys)
    )


def _missing_option(exc: Any) -> str:
    """A group option or table name that does not exist, with the ones that do."""
    missing = str(exc.missing_cfg_file)
    group, _, name = missing.rpartition("/")
    options = [str(o) for o in (exc.options or [])]
    if not options and group:
        from mddpg.resources import list_names

        options = list_names(group)
    if not (group and options):
        return _bad_defaults_entry(missing, group, name, str(exc))
    given = [a for a in sys.argv[1:] if _chooses(a, group, name)]
    shown = given[0] if given else f"{group}={name}"
    options = [o for o in options if ".hydra/" not in o]  # run folders under a searched one
    if not given:  # chosen by a file the command line chose (exp=mine: override /task: x)
        from mddpg.resources import shown_path

        entry = next((e for e in _chosen_entries(group) if e[2] == name), None)
        if entry is not None:
            shown = f"{shown_path(entry[0])}: defaults: '{entry[1]}: {entry[2]}'"
    key, _, value = shown.partition("=")
    if value.endswith((".yaml", ".yml")) and not Path(value).expanduser().is_file():
        from mddpg.resources import list_names

        names = list_names(key.lstrip("+~").split("@")[0])[:3]
        return (
            f"{shown}: no such file (relative to {Path.cwd()}); allowed: an existing file, or "
            f"a name of the group (e.g. {', '.join(names) or 'none'})"
        )
    listed = ", ".join(options[:_SHOWN_OPTIONS])
    if len(options) > _SHOWN_OPTIONS:
        listed += f", ... ({len(options) - _SHOWN_OPTIONS} more)"
    return f"{shown}: no such option; allowed: {listed}{did_you_mean(name, options)}"


_SHOWN_OPTIONS = 40  # a group's options listed in an error at most


def _chosen_entries(group: str) -> list[tuple[Path, str, str]]:
    """``(file, entry key, value)`` of the defaults-list entries for ``group`` (``task``,
    ``/task``, ``override /task``) in the files of the options chosen on the command line
    (``exp=mine``: conf/exp/mine.yaml, the user's copy first): where a choice that is not on
    the command line comes from."""
    import yaml

    from mddpg.resources import config_dirs

    out = []
    for arg in sys.argv[1:]:
        key, sep, value = arg.partition("=")
        chosen = key.lstrip("+~").split("@")[0]
        if not sep or not value or chosen.startswith("hydra") or "." in chosen:
            continue
        path = next((d / chosen / f"{value}.yaml" for d in config_dirs()
                     if (d / chosen / f"{value}.yaml").is_file()), None)  # fmt: skip
        try:
            data = yaml.safe_load(path.read_text()) if path else None
        except (OSError, UnicodeDecodeError, yaml.YAMLError):
            continue
        for entry in (data or {}).get("defaults") or [] if isinstance(data, dict) else []:
            if isinstance(entry, dict) and len(entry) == 1:
                ((k, v),) = entry.items()
                if str(k).removeprefix("override ").strip().lstrip("/") == group:
                    out.append((path, str(k), str(v)))
    return out


def _bad_defaults_entry(missing: str, group: str, name: str, message: str) -> str:
    """A defaults-list entry (of a user's own config, say) that names no config: an unknown
    group (``taks: dual_peg``), or no group at all (``task dual_peg``, without the colon)."""
    import re

    from mddpg.resources import config_dirs, list_groups, shown_path

    groups = list_groups()
    given = [a for a in sys.argv[1:] if group and _chooses(a, group, name)]
    if given:  # +taks=dual_peg on the command line
        return (
            f"{given[0]}: no config group '{group}'; allowed: one of {', '.join(groups)}"
            f"{did_you_mean(group, groups)}"
        )
    found = re.search(r"In '([^']+)'", message)
    parent = found.group(1) if found else None
    files = [d / f"{parent}.yaml" for d in config_dirs()] if parent else []
    path = next((f for f in files if f.is_file()), None)
    where = f"{shown_path(path)}: defaults" if path else f"the defaults list of '{parent or '?'}'"
    if group:  # 'taks: dual_peg' -> taks/dual_peg
        return (
            f"{where}: '{group}: {name}': no config group '{group}'; allowed: one of "
            f"{', '.join(groups)}{did_you_mean(group, groups)}"
        )
    head, _, rest = missing.partition(" ")
    hint = f" (did you mean '{head}: {rest.strip()}'?)" if head in groups and rest.strip() else ""
    return (
        f"{where}: '{missing}': no such config; allowed: an entry '<group>: <option>' "
        f"(e.g. 'task: dual_peg') or the name of a config file{hint}"
    )


def _no_group_to_override(parent: str, group: str) -> str:
    """``override /taks: x`` in ``parent``'s defaults list (``exp/mine``): no such group."""
    from mddpg.resources import config_dirs, list_groups, shown_path

    groups = list_groups()
    path = next((d / f"{parent}.yaml" for d in config_dirs() if (d / f"{parent}.yaml").is_file()),
                None)  # fmt: skip
    where = f"{shown_path(path)}: defaults" if path else f"the defaults list of '{parent}'"
    if "@" in group:  # 'task@exp.task': the file is not @package _global_
        group, _, package = group.partition("@")
        return (
            f"{where}: 'override /{group}': the file's keys and overrides land under "
            f"'{package.rsplit('.', 1)[0]}': its first line is not '# @package _global_'; "
            "allowed: that line first (the file then sets keys of the whole config)"
        )
    return (
        f"{where}: 'override /{group}': no config group '{group}' to override; allowed: one "
        f"of {', '.join(groups)}{did_you_mean(group, groups)}"
    )


def _chosen_twice(group: str) -> str:
    """A group chosen a second time by a file's defaults list without ``override``."""
    from mddpg.resources import shown_path

    entry = next((e for e in _chosen_entries(group) if not e[1].startswith("override")), None)
    if entry is None:
        return (
            f"{group}: chosen twice in the defaults lists; allowed: 'override /{group}: <name>' "
            "in a config that changes another's choice"
        )
    path, key, value = entry
    return (
        f"{shown_path(path)}: defaults: '{key}: {value}': {group} is chosen already (by "
        f"{_app_file().rstrip(': ') or 'the command'}'s defaults); allowed: 'override "
        f"/{group}: {value}' (a choice of another config's group is an override)"
    )


def _keyed_error(exc: BaseException, schema: Any) -> str | None:
    """An OmegaConf error that names a key: unknown key, wrong container shape, ..."""
    from omegaconf.errors import OmegaConfBaseException

    cause = exc.__cause__ or exc.__context__
    full_key = getattr(cause, "full_key", None) or getattr(exc, "full_key", None)
    if not (full_key and isinstance(cause or exc, OmegaConfBaseException)):
        return None
    key = str(full_key)
    if "not in struct" in str(cause) or "Could not override" in str(exc):
        top = key.split(".", 1)[0]
        app_groups = _APP_KEYS_OF_GROUPS.get(_config_name() or "", {})
        if top in app_groups:  # mddpg-eval eval.episodes=10: most likely episodes=10
            given = re.search(r"Could not override '([^']+)'", str(exc))
            name = given[1] if given else key
            own = [
                k
                for k in _schema_keys(schema, top) or []
                if k not in app_groups and k not in _KEYS_OF_GROUPS
            ]
            return (
                f"{_app_file()}{name}: not a key of this command ({app_groups[top]}); allowed: "
                f"one of {', '.join(own)}" + did_you_mean(name.rsplit(".", 1)[-1], own)
            )
        if top in _KEYS_OF_GROUPS:
            choice, file = _KEYS_OF_GROUPS[top]
            return (
                f"{top}.*: in the composed config only with {choice} ({file}); "
                f"allowed: add {choice} to the command line (also with resume=/run= of such a "
                "run)"
            )
        allowed = _schema_keys(schema, key)
        if allowed:
            last = key.rsplit(".", 1)[-1]
            return f"{_app_file()}{key}: unknown key; allowed: {', '.join(allowed)}" + (
                did_you_mean(last, allowed)
            )
        return (
            f"{key}: not in the composed config (its file does not set it); to add a key the "
            f"file leaves out, use +{key}=<value>"
        )
    merge = re.search(r"Cannot merge (\w+)Config with (\w+)Config", str(cause))
    if merge:
        found, wanted = ("a list", "a mapping") if merge[1] == "Dict" else ("a mapping", "a list")
        return (
            f"{key}: found {found} where the file has {wanted}; allowed: {wanted} (an override "
            "keeps the file's shape: edit a copy of the file for another shape)"
        )
    return f"{key}: {_first_line(getattr(cause, 'msg', None) or str(cause))}"


def _config_name() -> str | None:
    """The running command's config name (``train``, ``eval``, ...), if known."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return getattr(_app_file, "config_name", None)
    return str(HydraConfig.get().job.config_name)


def _app_file() -> str:
    """``"conf/<config>.yaml: "``, the running command's config (whose keys an override
    names), as a message prefix; ``""`` before Hydra has one."""
    name = _config_name()
    return f"conf/{name}.yaml: " if name else ""


# top-level keys that a group option brings into the composed config -> (the choice, its file)
_KEYS_OF_GROUPS = {"robot": ("env=robot", "conf/env/robot.yaml")}
_APP_KEYS_OF_GROUPS = {  # one command's top-level keys that only a group option brings
    "eval": {
        "eval": "eval.* holds only eval.start, which env=robot sets (conf/env/robot.yaml)",
        "train": "train.* holds env=robot's training settings, which mddpg-eval does not use",
    },
}


def _chooses(arg: str, group: str, name: str) -> bool:
    """Whether the command-line ``arg`` picks ``name`` in ``group`` (``task=x``,
    ``rules/reward@reward_rules=x``, ``rules=reward/x``)."""
    if "=" not in arg:
        return False
    key, value = arg.split("=", 1)
    key = key.lstrip("+~").split("@")[0]
    return (key == group and value == name) or f"{key}/{value}" == f"{group}/{name}"


def _cause_of(exc: BaseException, kind: type) -> Any:
    """The first exception of ``kind`` in ``exc``'s chain of causes, or None."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, kind):
            return seen
        seen = seen.__cause__ or seen.__context__
    return None


# the launcher and sweeper plugins of the extras: a module of theirs -> (what it is, the extra)
_PLUGINS = {
    "hydra_submitit_launcher": ("hydra/launcher=submitit_slurm|submitit_local", "cluster"),
    "submitit": ("hydra/launcher=submitit_slurm|submitit_local", "cluster"),
    "hydra_ray_launcher": ("hydra/launcher=ray", "cluster"),
    "ray": ("hydra/launcher=ray", "cluster"),
    "hydra_optuna_sweeper": ("hydra/sweeper=optuna (exp=tune_exploration)", "tune"),
    "optuna": ("hydra/sweeper=optuna (exp=tune_exploration)", "tune"),
}


def missing_plugin(exc: BaseException) -> str | None:
    """One line for a launcher or sweeper plugin (or its package) that is not installed:
    Hydra raises ``RuntimeError('Unknown plugin class ...')`` for a plugin it did not find and
    the plugin a ``ModuleNotFoundError`` for its package; None for other errors."""
    text = str(exc)
    name = getattr(exc, "name", None) if isinstance(exc, ModuleNotFoundError) else None
    if not (name or "Unknown plugin class" in text or "IS THE PLUGIN INSTALLED" in text):
        return None
    for module, (what, extra) in _PLUGINS.items():
        if name == module or (name is None and (f".{module}." in text or f"'{module}" in text)):
            return (
                f"{what}: its plugin is not installed ({_first_line(text)}); "
                f"allowed: install the {extra} extra (pip install 'mddpg[{extra}]'), or the "
                "default launcher (hydra/launcher=joblib)"
            )
    return None


def known_value_error(exc: ValueError) -> str | None:
    """One line for the ValueErrors of a user's mistake that Hydra, its launchers or logging
    raise without naming it (:func:`null_group_choice`, ``hydra.launcher.n_jobs=0``, a log
    file that cannot be written, a config file that is not UTF-8); None for others (bugs)."""
    cause = exc.__cause__ or exc.__context__
    if "Unable to configure handler" in str(exc) and isinstance(cause, OSError):
        return user_path_error(cause)
    if "n_jobs == 0" in str(exc):
        return (
            "hydra.launcher.n_jobs: found 0; allowed: a number >= 1 (jobs at a time), or -1 "
            "(one per core)"
        )
    if isinstance(exc, UnicodeDecodeError):
        return unreadable_config(exc)
    return list_item_by_name(exc, sys.argv[1:]) or null_group_choice(exc)


def list_item_by_name(exc: ValueError, args: list[str]) -> str | None:
    """One line for an override that names a list's item by a word (``agent.actor_hidden.
    first=32``: OmegaConf's ``int('first')``); None for other errors."""
    found = re.fullmatch(r"invalid literal for int\(\) with base 10: '(.*)'", str(exc))
    if found is None:
        return None
    word = found.group(1)
    for arg in args:
        key = arg.partition("=")[0].lstrip("+~")
        parts = key.split(".")
        if word in parts[1:]:
            at = parts.index(word, 1)
            where = ".".join(parts[:at])
            return (
                f"{key}: {where} is a list, whose items are numbered 0, 1, ...; found "
                f"'{word}'; allowed: {where}.<number>=<value>, or {where}=[...] for all of it"
            )
    return None


def unreadable_config(exc: BaseException) -> str | None:
    """One line for a config file Hydra read but could not load: not UTF-8 text, or YAML that
    is a number or a string instead of a mapping (the file is taken from the loader's frame);
    None for other errors."""
    text = str(exc)
    if not (isinstance(exc, UnicodeDecodeError) or text.startswith("Invalid loaded object type")):
        return None
    where = "a config file"
    tb = exc.__traceback__
    while tb is not None:  # innermost frame that names the file being loaded
        path = tb.tb_frame.f_locals.get("full_path")
        if isinstance(path, str):
            where = path
        tb = tb.tb_next
    if isinstance(exc, UnicodeDecodeError):
        return f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start}); allowed: a YAML file"
    kind = text.rsplit(":", 1)[-1].strip()
    return f"{where}: holds a single {kind}, not a mapping; allowed: a YAML mapping (key: value)"


def group_list_choice(args: list[str]) -> str | None:
    """One line for a config group given a list (``task=[dual_peg,single_peg]``), which Hydra
    merges into one config (the last wins key by key) where a sweep was meant; None when no
    argument does that. Hydra's own groups (``hydra/...``) are left alone."""
    from mddpg.resources import list_names

    for arg in args:
        key, _, value = arg.partition("=")
        group = key.lstrip("+~").split("@")[0]
        if not value.startswith("[") or group.startswith("hydra") or not group:
            continue
        if list_names(group):
            inner = value.strip("[]")
            return (
                f"{arg}: a list merges the options into one config; allowed: one option "
                f"({group}=<name>), or a sweep over them: -m {key}={inner}"
            )
    return None


GUARDED_HYDRA_KEYS = ("hydra.output_subdir",)
"""Hydra keys the commands set themselves: ``hydra.output_subdir``'s resolver takes the run
folder's lock and refuses a folder that holds a run, a report or an evaluation
(:func:`mddpg.config._output_subdir`); overriding it would switch those guards off."""


def guarded_override(args: list[str]) -> str | None:
    """One line for a command-line override of a :data:`GUARDED_HYDRA_KEYS` key (set, added,
    forced or deleted) or an empty ``hydra.run.dir`` / ``hydra.sweep.dir``; None when no
    argument does that."""
    for arg in args:
        key, sep, value = arg.partition("=")
        if (
            sep
            and key.lstrip("+") in ("hydra.run.dir", "hydra.sweep.dir")
            and not value.strip("'\" ")
        ):
            name = key.lstrip("+")
            return (
                f"command line: {name}: found an empty path (the job would write into the "
                f"working directory); allowed: a folder, e.g. {name}=outputs/mine ({name}=. "
                "for the working directory itself)"
            )
        if key.lstrip("+~") in GUARDED_HYDRA_KEYS:
            found = f"found {value!r}" if value else "found a deletion"
            return (
                f"command line: {key.lstrip('+~')}: {found}; allowed: no {key.lstrip('+~')} "
                "(mddpg sets it: the run folder's lock, and the checks that keep a run's, a "
                "report's or an evaluation's files from being written over, are made there)"
            )
    return None


def null_group_choice(exc: ValueError) -> str | None:
    """One line for a config group set to null on the command line (``task=null``), which
    Hydra refuses with a ValueError that names neither the group nor its options; None for
    other errors."""
    from mddpg.resources import list_names

    if "Config group override must be a string" not in str(exc):
        return None
    for arg in sys.argv[1:]:
        key, _, value = arg.partition("=")
        group = key.lstrip("+~").split("@")[0]
        if value.strip() in ("null", "~", "None") and group and list_names(group):
            options = ", ".join(list_names(group))
            return f"{arg}: a config group needs one of its options; allowed: {options}"
    return f"a config group set to null; allowed: one of its options ({_first_line(str(exc))})"


_PATH_ALLOWED = (
    "a path this user can read, or create and write (outputs: hydra.run.dir, hydra.sweep.dir, "
    "out= of mddpg-report)"
)


def user_path_error(exc: OSError, allowed: str = _PATH_ALLOWED) -> str | None:
    """One line for a file-system error on a user's path (an output folder that cannot be made,
    a file without permission): the path(s), the reason and what is allowed. None, to keep the
    traceback, for an error without a path, on a path inside the installed package (a bug or a
    broken install), or with ``MDDPG_TRACEBACK=1``."""
    from pathlib import Path

    if exc.filename is None or os.environ.get("MDDPG_TRACEBACK") == "1":
        return None
    package = Path(__file__).resolve().parent
    paths = [str(exc.filename)] + ([str(exc.filename2)] if exc.filename2 is not None else [])
    if any(Path(p).resolve().is_relative_to(package) for p in paths):
        return None
    return f"{' -> '.join(paths)}: {exc.strerror or exc}; allowed: {allowed}"


MEMORY_KEYS = ("agent.replay_size", "agent.actor_hidden", "agent.critic_hidden",
               "agent.batch_size", "train.parallel_seeds")  # fmt: skip
"""What sizes a training run's memory (the replay buffer, the networks, the seeds at once)."""


def out_of_memory(exc: BaseException) -> str | None:
    """One line for an allocation this machine cannot make (numpy's ``MemoryError``, torch's
    ``can't allocate memory``), naming what sizes it; None for other errors."""
    text = str(exc)
    if not (isinstance(exc, MemoryError) or "can't allocate memory" in text):
        return None
    first = text.strip().splitlines()[0] if text.strip() else type(exc).__name__
    first = re.sub(r"^\[enforce fail at [^\]]*\] ", "", first)
    return (
        f"not enough memory: {first}; allowed: sizes that fit this machine's memory "
        f"({', '.join(MEMORY_KEYS)})"
    )


def unknown_env_value(exc: BaseException) -> str | None:
    """One line for an ``MDDPG_*`` environment variable set to a value the project cannot use
    (``MDDPG_TORCH_KERNELS=foo``: a RuntimeError whose message starts with ``NAME=``); None for
    other errors."""
    text = str(exc)
    if re.match(r"MDDPG_[A-Z_]+=", text) is None:
        return None
    return f"environment variable {_first_line(text)}"


def check_no_chdir() -> None:
    """``hydra.job.chdir=true`` is refused: the commands read the paths of the command line
    (``resume=``, ``init_from=``, ``run=``, ``runs=``) and the user's ``./conf``, ``./rules``
    relative to where they were started, and write into the run's folder by its path."""
    from hydra.core.hydra_config import HydraConfig

    if HydraConfig.initialized() and HydraConfig.get().job.get("chdir"):
        raise ConfigError(
            "command line",
            "hydra.job.chdir",
            "found true; allowed: false (paths on the command line, ./conf and ./rules are "
            "read from where the command runs; outputs go to hydra.run.dir by its path)",
        )


class JobRefused(Exception):
    """A job of a sweep (``-m``) that its command refused: raised as a job's failure, so that
    Hydra's launcher lets the sweep's other jobs run to their end (a ``SystemExit`` in a
    joblib worker stops the whole pool, killing the jobs beside it mid-run); the sweep then
    ends with this one line."""

    def __init__(self, line: str) -> None:
        super().__init__(line)
        self.line = line


def _refused(line: str) -> BaseException:
    """The exit of a job its command refused: the job folder goes too when it holds only what
    Hydra wrote for the job (:func:`mddpg.job_folder.discard_refused_job`). In a sweep, a
    :class:`JobRefused` naming the job instead of an exit."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from mddpg.job_folder import discard_refused_job

    if not HydraConfig.initialized():
        return SystemExit(f"error: {line}")
    hydra = HydraConfig.get()
    discard_refused_job(hydra.runtime.output_dir)
    if hydra.mode == RunMode.MULTIRUN:
        return JobRefused(
            f"job {hydra.job.num} of the sweep ({hydra.runtime.output_dir}): {line}; the "
            "sweep's other jobs ran to their end"
        )
    return SystemExit(f"error: {line}")


def hydra_app(
    config_name: str, schema: Any = None
) -> Callable[[Callable[[Any], Any]], Callable[[], Any]]:
    """``@hydra.main`` for the project's commands, with one-line errors (see module docstring).

    ``schema`` (a pydantic model of the composed config) names the allowed keys when an
    override names an unknown one.
    """

    def decorate(task: Callable[[Any], Any]) -> Callable[[], Any]:
        import hydra
        import yaml
        from hydra.errors import HydraException
        from omegaconf.errors import OmegaConfBaseException

        from mddpg.config import CONF_DIR, register_resolvers
        from mddpg.job_folder import note_command_line

        register_resolvers()
        import warnings

        # conf/hydra/launcher/*.yaml size the launcher plugins' configs of the same names on
        # purpose (Hydra checks them against the plugins' schemas), which Hydra 1.3 calls
        # deprecated in a warning; set at import, so also in a launcher's workers
        warnings.filterwarnings("ignore", r"\s*'hydra/launcher/[\w-]+' is validated against")

        @functools.wraps(task)
        def checked_task(cfg: Any) -> Any:
            from mddpg.fuzzy.errors import RuleEvaluationError
            from mddpg.runs.lock import release_runs

            try:
                check_no_chdir()
                return task(cfg)
            except (ConfigError, RuleEvaluationError) as exc:  # exit here: Hydra would add a
                raise _refused(str(exc)) from None  # line of its own
            except OmegaConfBaseException as exc:  # resolving the job's config (${oc.env:X})
                raise _refused(format_hydra_error(exc, schema)) from None
            except (RuntimeError, MemoryError) as exc:  # MDDPG_TORCH_KERNELS=foo (no Hydra
                line = unknown_env_value(exc) or out_of_memory(exc)  # "Error executing")
                if line is None:
                    raise
                raise _refused(line) from None
            finally:
                release_runs()  # a launcher's worker may run another job next

        hydra_main = hydra.main(
            version_base="1.3", config_path=str(CONF_DIR), config_name=config_name
        )(checked_task)

        @functools.wraps(task)
        def main() -> Any:
            os.environ.setdefault("HYDRA_FULL_ERROR", "1")  # errors reach us, not Hydra's printer
            _app_file.config_name = config_name  # type: ignore[attr-defined]
            try:
                listed = group_list_choice(sys.argv[1:]) or guarded_override(sys.argv[1:])
                if listed is not None:
                    raise SystemExit(f"error: {listed}")
                note_command_line(sys.argv[1:])  # a new hydra.run.dir goes if refused
                return hydra_main()
            except ConfigError as exc:
                raise SystemExit(f"error: {exc}") from None
            except JobRefused as exc:  # a sweep's job, after the sweep's other jobs ended
                raise SystemExit(f"error: {exc.line}") from None
            except (HydraException, OmegaConfBaseException, yaml.YAMLError) as exc:
                raise SystemExit(f"error: {format_hydra_error(exc, schema)}") from None
            except ValueError as exc:
                line = known_value_error(exc)
                if line is None:
                    raise  # a bug: keep its traceback
                raise SystemExit(f"error: {line}") from None
            except OSError as exc:
                line = unreadable_config(exc) or user_path_error(exc)
                if line is None:
                    raise  # not a path of the user's: keep its traceback
                raise SystemExit(f"error: {line}") from None
            except (RuntimeError, ImportError) as exc:
                line = missing_plugin(exc) or unknown_env_value(exc)
                if line is None:
                    raise  # a bug: keep its traceback
                raise SystemExit(f"error: {line}") from None
            except KeyboardInterrupt:  # (mddpg-train says more: where its episodes are)
                raise SystemExit(
                    f"interrupted: {Path(sys.argv[0]).name} stopped before it finished; what it "
                    "was writing may be incomplete (run it again)"
                ) from None

        return main

    return decorate
