"""Where the project's configs live, and the small Hydra glue every command shares.

The Hydra apps take their primary configs from the shipped ``conf/`` (:data:`CONF_DIR`: the
checkout's ``conf/`` or the wheel's ``mddpg/_shipped/conf``) and compose them with the rule
tables (the config group ``rules``). mddpg's Hydra plugin
(``hydra_plugins/mddpg_searchpath``) puts the user's ``./conf`` and ``./rules`` (or those of
``$MDDPG_CONFIG_PATH``) before the shipped ones: see :mod:`mddpg.resources`.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from mddpg.resources import ConfigNotFoundError, find_file, shipped_root

REPO_ROOT = shipped_root()  # holds the shipped conf/ and rules/ (the checkout root in a checkout)
CONF_DIR = REPO_ROOT / "conf"
RULES_DIR = REPO_ROOT / "rules"


def register_resolvers() -> None:
    """Register the ``mddpg_or`` resolver and make sure mddpg's Hydra plugins are registered
    (idempotent; call before ``hydra.main`` or ``initialize_config_dir``)."""
    if not OmegaConf.has_resolver("mddpg_or"):  # the first value that is set: ${mddpg_or:${a},b}
        OmegaConf.register_new_resolver("mddpg_or", lambda value, default: value or default)
    register_run_resolvers()
    register_plugins()


def register_plugins() -> None:
    """Register mddpg's search-path plugin and ``mddpg-rules://`` config source with Hydra when
    its plugin scan did not find them (e.g. an editable install whose import hook hides the
    ``hydra_plugins`` namespace from the scan). Idempotent."""
    from hydra.core.plugins import Plugins
    from hydra.plugins.search_path_plugin import SearchPathPlugin

    plugins = Plugins.instance()
    if any(c.__name__ == "MddpgSearchPathPlugin" for c in plugins.discover(SearchPathPlugin)):
        return
    from hydra_plugins.mddpg_searchpath.mddpg_searchpath import (
        MddpgSearchPathPlugin,
        RulesConfigSource,
    )

    plugins.register(RulesConfigSource)
    plugins.register(MddpgSearchPathPlugin)


def _source_file(group: str, choice: str) -> str:
    """The file a group's choice was composed from, as Hydra finds it (user folders first):
    relative to the working directory when inside it, else absolute."""
    try:
        path = find_file(group, choice).resolve()
    except ConfigNotFoundError:
        return f"{group}/{choice}.yaml"
    try:
        return path.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)


def group_source(group: str, package: str | None = None) -> str:
    """Label naming the file a config group was composed from, for error messages.

    ``group_source("rules")`` gives e.g. ``"rules/reward/paper.yaml"`` (the path of the file
    used: relative to the working directory when inside it, so a user's copy shows as such),
    followed by the command-line overrides that touched it
    (``"... with overrides rules.sets.x.and=min"``). Outside a Hydra app it returns
    ``"<group>"``.
    """
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return f"<{group}>"
    hc = HydraConfig.get()
    choices = hc.runtime.choices
    choice = choices.get(f"{group}@{package}") if package else None
    choice = choice or choices.get(group)
    label = _source_file(group, choice) if choice else f"<{group}>"
    prefix = f"{package or group}."
    touched = [o for o in hc.overrides.task if o.lstrip("+~").startswith(prefix)]
    if touched:
        label += " with overrides " + " ".join(touched)
    return label


SETTING_GROUPS = ("variant", "exp")  # group files that set keys of other files (_global_)


def setter_of(full_key: str) -> str | None:
    """The file of the chosen ``variant=`` or ``exp=`` (``@package _global_``) that sets
    ``full_key`` (a dotted path of the composed config) or a node above it, as
    :func:`group_source` labels it; None when neither does (or outside a Hydra app). The
    variant first: it is composed after the experiment."""
    for group in SETTING_GROUPS:
        found = _global_file_setting(group, None, full_key)
        if found is not None:
            return found
    return None


COMPONENT_GROUPS = (  # (group, the node its files are composed under)
    ("task", "task"),
    ("reward", "reward"),
    ("exploration", "exploration"),
    ("rules/controller", "controller"),
    ("rules/reward", "reward_rules"),
    ("rules/exploration", "exploration_rules"),
)


def stray_global_of(full_key: str) -> tuple[str, str] | None:
    """A chosen component file (``task=``, ``reward=``, a rule table, ...) whose first line is
    ``# @package _global_`` and that sets ``full_key`` at the top of the config: (its label,
    the node its keys belong under); None when no such file does."""
    for group, node in COMPONENT_GROUPS:
        found = _global_file_setting(group, node, full_key)
        if found is not None:
            return found, node
    return None


def unpackaged_setter(group: str) -> str | None:
    """The label of ``group``'s chosen file (a :data:`SETTING_GROUPS` group: ``exp``,
    ``variant``) when its first line is not ``# @package _global_``, so that its keys land
    under ``group`` (an unknown key of the config); else None (also outside a Hydra app)."""
    from hydra.core.hydra_config import HydraConfig

    if group not in SETTING_GROUPS or not HydraConfig.initialized():
        return None
    choice = HydraConfig.get().runtime.choices.get(group)
    if not choice or choice == "null":
        return None
    try:
        first = find_file(group, choice).read_text().split("\n", 1)[0]
    except (ConfigNotFoundError, OSError, UnicodeDecodeError):
        return None
    return None if "@package _global_" in first else _source_file(group, choice)


def _global_file_setting(group: str, package: str | None, full_key: str) -> str | None:
    """The label of ``group``'s chosen file when it is ``@package _global_`` and sets
    ``full_key`` or a node above it; else None (also outside a Hydra app)."""
    import yaml
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    choices = HydraConfig.get().runtime.choices
    choice = (choices.get(f"{group}@{package}") if package else None) or choices.get(group)
    if not choice or choice == "null":
        return None
    try:
        path = find_file(group, choice)
        text = path.read_text()
        data = yaml.safe_load(text)
    except (ConfigNotFoundError, OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    if "@package _global_" not in text.split("\n", 1)[0] or not isinstance(data, dict):
        return None
    keys = _dotted_keys({k: v for k, v in data.items() if k not in ("defaults", "hydra")})
    if any(full_key == k or full_key.startswith(f"{k}.") for k in keys):
        return _source_file(group, choice)
    return None


def _dotted_keys(tree: dict, prefix: str = "") -> list[str]:
    """The leaf keys of a nested mapping as dotted paths (a dotted YAML key is a path too)."""
    out = []
    for key, value in tree.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out += _dotted_keys(value, f"{path}.")
        else:
            out.append(path)
    return out


def command_overrides() -> list[str]:
    """The command-line overrides of the running Hydra app (``hydra.*`` left out); ``[]``
    outside one."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return []
    return [str(o) for o in HydraConfig.get().overrides.task if not str(o).startswith("hydra.")]


def override_key(override: str) -> str:
    """The key of an override: ``+plot.x=1`` -> ``plot.x``, ``task@x=y`` -> ``task@x``."""
    return override.split("=", 1)[0].lstrip("+~")


def app_source(config_name: str, keys: Iterable[str] | None = None) -> str:
    """``conf/<config_name>.yaml``, followed by the overrides given for ``keys`` (all when
    ``None``): the source named in the app's error messages."""
    wanted = tuple(keys) if keys is not None else None
    given = [
        o
        for o in command_overrides()
        if wanted is None or any(_under(override_key(o), k) for k in wanted)
    ]
    label = f"conf/{config_name}.yaml"
    return f"{label} with overrides {' '.join(given)}" if given else label


def _under(key: str, prefix: str) -> bool:
    return key == prefix or key.startswith((f"{prefix}.", f"{prefix}@", f"{prefix}["))


def compose_plain(config_name: str = "train", overrides: Iterable[str] = ()) -> dict:
    """The plain composed ``conf/<config_name>.yaml`` with command-line style ``overrides``
    (the user's folders first, as the commands see it), e.g. for notebooks and tests::

        cfg = compose_plain("train", ["task=triple_peg", "train.episodes=10"])
    """
    from hydra import compose, initialize_config_dir

    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return to_plain(compose(config_name=config_name, overrides=list(overrides)))


def _resume_dir(resume: Any, default: str) -> str:
    """``hydra.run.dir``: the resumed run's folder (it must hold a checkpoint, or be a run of
    seeds in lockstep with one per seed), or ``default``."""
    from mddpg.runs.files import run_folder
    from mddpg.runs.parallel import is_parallel_run

    if resume and is_parallel_run(Path(str(resume))):
        return str(resume)
    if resume:
        return str(run_folder(resume, "resume", ""))
    return _new_dir(default)


def _eval_dir(run: Any) -> str:
    """``hydra.run.dir`` of ``mddpg-eval``: inside the run folder, which must hold a checkpoint."""
    from mddpg.runs.files import run_folder

    return str(run_folder(run, "conf/eval.yaml", "run"))


def _new_dir(path: Any) -> str:
    """``${mddpg_new_dir:<path>}``: ``path``, a job's default folder, noted as missing (with
    its missing parents) before Hydra makes it, so that a refused command removes it
    (:mod:`mddpg.job_folder`)."""
    from mddpg.job_folder import note_missing

    note_missing(str(path))
    return str(path)


def _job_log() -> str | None:
    """The running job's log file (``hydra.job_logging.handlers.file.filename``), if any."""
    from hydra.core.hydra_config import HydraConfig

    try:
        name = OmegaConf.select(HydraConfig.get(), "job_logging.handlers.file.filename")
    except Exception:  # no Hydra job here (a test calling the resolver), no file handler
        return None
    return None if name is None else str(name)


RUN_MARKS = ("metrics.csv", "checkpoint.pt", "parallel.yaml")  # files that make a folder a run
REPORT_MARKS = ("report.md", "index.html")  # what mddpg-report writes
EVAL_MARKS = "eval_*episodes.csv"  # what mddpg-eval writes (a glob: one file per start)


def marks_in(folder: Path, marks: Iterable[str]) -> list[str]:
    """The files of ``marks`` that ``folder`` holds (what makes it a run, a report, ...)."""
    return [m for m in marks if (folder / m).is_file()]


def _output_subdir(resume: Any, output_dir: Any = None, key: Any = "RUN") -> str:
    """``hydra.output_subdir``: ``.hydra``, or ``.hydra/resume_<time>`` for a resumed run (the
    run's own ``.hydra/`` is kept as it was). A new job whose ``output_dir`` already holds a
    run (:data:`RUN_MARKS`) is refused here, before Hydra writes its ``.hydra/`` over the
    run's: a :class:`~mddpg.schema.ConfigError` on ``key``, what the user set to that folder
    (``hydra.mode`` ``RUN``: hydra.run.dir, ``MULTIRUN``: hydra.sweep.dir, else as given).
    The folder's lock (:mod:`mddpg.runs.lock`) is taken here too, new or resumed: a folder
    another process writes is refused. What the folder held before is recorded
    (:func:`mddpg.job_folder.note_job_folder`) so that a refused command leaves nothing."""
    import time

    mode = str(key).removeprefix("RunMode.")
    key = {"RUN": "hydra.run.dir", "MULTIRUN": "hydra.sweep.dir"}.get(mode, str(key))

    from mddpg.job_folder import note_job_folder
    from mddpg.runs.lock import lock_run

    if resume:
        subdir = f".hydra/resume_{time.strftime('%Y-%m-%d_%H-%M-%S')}"
        if output_dir is not None:  # a run still training elsewhere: refused
            note_job_folder(Path(str(output_dir)), subdir, _job_log())
            lock_run(Path(str(output_dir)), "resume")
        return subdir
    if output_dir is not None:
        folder = Path(str(output_dir))
        note_job_folder(folder, ".hydra", _job_log())  # before Hydra saves its configs there
        evaluations = sorted(p.name for p in folder.glob(EVAL_MARKS))  # mddpg-eval's results
        for what, found in (
            ("run", marks_in(folder, RUN_MARKS)),
            ("report", marks_in(folder, REPORT_MARKS)),
            ("evaluation", evaluations[:3]),
        ):
            if found:
                from mddpg.schema import ConfigError

                resumable = {"checkpoint.pt", "parallel.yaml"} & set(found)  # mddpg-train's
                hint = f"; mddpg-train resume={folder} continues it" if resumable else ""
                raise ConfigError(
                    "command line",
                    key,
                    f"found {folder}, which holds {'an' if what[0] in 'aeiou' else 'a'} {what} "
                    f"already ({', '.join(found)}); "
                    f"allowed: a new folder (nothing of that {what} is changed{hint})",
                )
        lock_run(folder, key)  # a run started into it a moment ago (no files yet) holds it
    return ".hydra"


def register_run_resolvers() -> None:
    """``${mddpg_run_dir:${resume},<default>}`` and ``${mddpg_output_subdir:${resume}}``."""
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("mddpg_run_dir"):
        OmegaConf.register_new_resolver("mddpg_run_dir", _resume_dir)
    if not OmegaConf.has_resolver("mddpg_eval_dir"):
        OmegaConf.register_new_resolver("mddpg_eval_dir", _eval_dir)
    if not OmegaConf.has_resolver("mddpg_output_subdir"):
        OmegaConf.register_new_resolver("mddpg_output_subdir", _output_subdir)
    if not OmegaConf.has_resolver("mddpg_new_dir"):
        OmegaConf.register_new_resolver("mddpg_new_dir", _new_dir)


def to_plain(cfg: DictConfig) -> dict:
    """A resolved plain-dict copy of a config node."""
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
