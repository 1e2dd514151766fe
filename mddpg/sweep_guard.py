"""Checks of a multirun before its sweeper writes or launches anything (a Hydra callback).

Configured in ``conf/train.yaml`` and ``conf/train_sb3.yaml`` (``hydra.callbacks.sweep_guard``).
Hydra's sweepers save ``multirun.yaml`` into ``hydra.sweep.dir`` before their first job, so a
sweep into a folder that holds one already would overwrite the earlier sweep's record (its jobs'
folders are then refused one by one, by ``hydra.output_subdir``'s resolver); and a swept key
with no values (``seed='range(0,0)'``) would launch nothing and exit 0. Both are refused here,
in one line (a :class:`~mddpg.schema.ConfigError`'s), before anything is written. Hydra turns
an exception of a callback into a warning and goes on, so the refusal leaves as ``SystemExit``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

from mddpg.schema import ConfigError

SWEEP_RECORD = "multirun.yaml"  # what Hydra's sweepers write at the top of hydra.sweep.dir


def check_sweep_folder(sweep_dir: Path) -> None:
    """Refuse a ``hydra.sweep.dir`` that holds a sweep already (its ``multirun.yaml``) or is a
    run's folder (its jobs would be written inside the run)."""
    from mddpg.config import RUN_MARKS, marks_in

    for what, marks in (("a sweep already", (SWEEP_RECORD,)), ("a run", RUN_MARKS)):
        found = marks_in(sweep_dir, marks)
        if found:
            noun = what.split()[1]
            raise ConfigError(
                "command line",
                "hydra.sweep.dir",
                f"found {sweep_dir}, which holds {what} ({', '.join(found)}); allowed: a new "
                f"folder (nothing of that {noun} is changed)",
            )


def check_not_resumed(overrides: list[str]) -> None:
    """``resume=`` in a ``-m`` sweep: a resumed run writes into its own folder, not a job's."""
    from mddpg.config import override_key

    for text in overrides:
        value = text.partition("=")[2]
        if override_key(text) == "resume" and value not in ("", "null"):
            raise ConfigError(
                "command line",
                "resume",
                f"found {value} with -m; allowed: resume without -m, one run "
                "at a time (mddpg-train resume=<run folder>; a parallel run's folder resumes "
                "all its seeds)",
            )


def _parsed(overrides: list[str], params: dict[str, Any]) -> list[tuple[str, str, Any]]:
    """``(source, text, parsed override)`` of the sweeper's ``params`` (``hydra.sweeper.params``)
    and the command line's ``overrides``, in the order Hydra's basic sweeper gives a job its
    overrides."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    given = [("hydra.sweeper.params", f"{k}={v}") for k, v in params.items() if v is not None]
    given += [("command line", o) for o in overrides]
    return [(source, text, parser.parse_overrides([text])[0]) for source, text in given]


def _discrete(override: Any) -> bool:
    """A sweep of listed values (not a value, nor an interval a tuning sweeper draws from)."""
    return override.is_sweep_override() and override.is_discrete_sweep()


def empty_sweeps(overrides: list[str], params: dict[str, Any]) -> list[tuple[str, str, str]]:
    """``(source, key, value)`` of every discrete sweep without values, among the command
    line's ``overrides`` and the sweeper's ``params`` (``hydra.sweeper.params``)."""
    found = [
        (source, o.get_key_element(), text.split("=", 1)[1])
        for source, text, o in _parsed(overrides, params)
        if _discrete(o) and not list(o.sweep_string_iterator())
    ]
    return sorted(found, key=lambda f: f[0] != "command line")  # what the user typed first


class SweepGuard(Callback):
    """``on_multirun_start``: :func:`check_sweep_folder`, no empty sweep, and (``check_job``:
    the dotted name of a function of a job's config) every swept value's job checked."""

    def __init__(self, check_job: str | None = None) -> None:
        self.check_job = check_job

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        import yaml
        from hydra.errors import HydraException
        from omegaconf.errors import OmegaConfBaseException

        try:
            check_multirun(config.hydra)
            if self.check_job:
                from hydra.utils import get_method

                check_swept_values(config, get_method(self.check_job))
        except ConfigError as exc:
            raise SystemExit(f"error: {exc}") from None
        except (HydraException, OmegaConfBaseException, yaml.YAMLError) as exc:  # a job's
            from mddpg.cli import format_hydra_error  # composition (task=<no such option>)

            raise SystemExit(f"error: {format_hydra_error(exc)}") from None


def swept_jobs(overrides: list[str], params: dict[str, Any]) -> list[list[str]]:
    """The jobs that try every value of every discrete sweep once: for each swept value, that
    value and the first value of each other sweep, in the order Hydra's basic sweeper gives a
    job its overrides (the sweeper's ``params``, then the command line's); an interval that a
    tuning sweeper draws from is left at the config's value. Without a discrete sweep: []."""
    parsed = _parsed(overrides, params)
    values = {
        i: list(o.sweep_string_iterator()) for i, (_, _, o) in enumerate(parsed) if _discrete(o)
    }
    firsts = {i: v[0] for i, v in values.items() if v}

    def job(chosen: dict[int, str]) -> list[str]:
        out = []
        for i, (_, text, o) in enumerate(parsed):
            if i in chosen:
                out.append(f"{o.get_key_element()}={chosen[i]}")
            elif not o.is_sweep_override():
                out.append(text)
        return out

    jobs: list[list[str]] = []
    for i, vals in values.items():
        for value in vals:
            candidate = job({**firsts, i: value})
            if candidate not in jobs:
                jobs.append(candidate)
    return jobs


def check_swept_values(master: Any, check_job: Callable[[Any], None]) -> None:
    """Compose each of :func:`swept_jobs` as Hydra's sweeper will and run ``check_job`` on it
    (the app's checks before training): a mistake in any swept value is refused before the
    first job runs, not after the others have trained. Error labels name that job's files
    and overrides (Hydra's config is that job's while it is checked)."""
    import copy

    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict, read_write

    hc = master.hydra
    jobs = swept_jobs(list(hc.overrides.task), dict(hc.sweeper.get("params") or {}))
    if not jobs:
        return
    loader = GlobalHydra.instance().config_loader()
    saved = HydraConfig.instance().cfg
    try:
        for job in jobs:
            cfg = loader.load_sweep_config(master, job)
            HydraConfig.instance().set_config(cfg)
            task_cfg = copy.deepcopy(cfg)
            with read_write(task_cfg), open_dict(task_cfg):
                del task_cfg["hydra"]
            check_job(task_cfg)
    finally:
        HydraConfig.instance().cfg = saved


def check_job_subdir(hc: Any) -> None:
    """``hydra.sweep.subdir`` must differ between the jobs: a constant (no ``${...}``, e.g.
    ``hydra.sweep.subdir=same``) puts every job of the sweep into one folder, where the
    second finds the first's run (refused as "in use" at run time). ConfigError."""
    from omegaconf import OmegaConf

    raw = OmegaConf.to_container(hc.sweep, resolve=False).get("subdir")  # type: ignore[union-attr]
    if raw is None or "${" in str(raw):
        return
    params = dict(hc.sweeper.get("params") or {})
    parsed = _parsed(list(hc.overrides.task), params)
    listed = any(_discrete(o) and len(list(o.sweep_string_iterator())) > 1 for _, _, o in parsed)
    drawn = any(o.is_sweep_override() and not _discrete(o) for _, _, o in parsed)  # a tuner's
    if not (listed or drawn):
        return  # one job: a folder of its own name is fine
    raise ConfigError(
        "command line",
        "hydra.sweep.subdir",
        f"found {str(raw)!r}, the same folder for every job of the sweep; allowed: a subdir "
        "that differs per job, e.g. ${hydra.job.num} (the default) or "
        "${hydra.job.override_dirname}",
    )


def check_multirun(hc: Any) -> None:
    """The checks of :class:`SweepGuard` on the composed ``hydra`` node: ConfigError."""
    check_sweep_folder(Path(str(hc.sweep.dir)))
    check_job_subdir(hc)
    check_not_resumed(list(hc.overrides.task))
    params = dict(hc.sweeper.get("params") or {})
    for source, key, value in empty_sweeps(list(hc.overrides.task), params):
        raise ConfigError(
            source,
            key,
            f"found {value}, a sweep of no values (no job would run); allowed: a sweep of one "
            "value or more, e.g. range(0,5) for 0..4 or 0,1,2",
        )
