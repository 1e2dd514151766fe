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

from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

from mddpg.schema import ConfigError

SWEEP_RECORD = "multirun.yaml"  # what Hydra's sweepers write at the top of hydra.sweep.dir


def check_sweep_folder(sweep_dir: Path) -> None:
    """Refuse a ``hydra.sweep.dir`` that holds a sweep already (its ``multirun.yaml``)."""
    if (sweep_dir / SWEEP_RECORD).is_file():
        raise ConfigError(
            "command line",
            "hydra.sweep.dir",
            f"found {sweep_dir}, which holds a sweep already ({SWEEP_RECORD}); allowed: a new "
            "folder (nothing of that sweep is changed)",
        )


def empty_sweeps(overrides: list[str], params: dict[str, Any]) -> list[tuple[str, str, str]]:
    """``(source, key, value)`` of every discrete sweep without values, among the command
    line's ``overrides`` and the sweeper's ``params`` (``hydra.sweeper.params``)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    given = [("command line", o) for o in overrides]
    given += [("hydra.sweeper.params", f"{k}={v}") for k, v in params.items() if v is not None]
    found = []
    for source, text in given:
        (override,) = parser.parse_overrides([text])
        if not (override.is_sweep_override() and override.is_discrete_sweep()):
            continue  # a value, or an interval (a tuning sweeper draws from it)
        if not list(override.sweep_string_iterator()):
            found.append((source, override.get_key_element(), text.split("=", 1)[1]))
    return found


class SweepGuard(Callback):
    """``on_multirun_start``: :func:`check_sweep_folder` and no empty sweep."""

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        try:
            check_multirun(config.hydra)
        except ConfigError as exc:
            raise SystemExit(f"error: {exc}") from None


def check_multirun(hc: Any) -> None:
    """The checks of :class:`SweepGuard` on the composed ``hydra`` node: ConfigError."""
    check_sweep_folder(Path(str(hc.sweep.dir)))
    params = dict(hc.sweeper.get("params") or {})
    for source, key, value in empty_sweeps(list(hc.overrides.task), params):
        raise ConfigError(
            source,
            key,
            f"found {value}, a sweep of no values (no job would run); allowed: a sweep of one "
            "value or more, e.g. range(0,5) for 0..4 or 0,1,2",
        )
