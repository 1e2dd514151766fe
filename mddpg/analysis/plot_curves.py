"""``mddpg-plot-curves``: learning curves of runs and sweeps.

    mddpg-plot-curves 'runs=[outputs/train/<run folder>]'        # one run: all panels
    mddpg-plot-curves 'runs=[multirun/train/<time>]'             # a sweep: variants compared,
                                                                 # seeds pooled into mean +- std
Writes ``curves_<k>.png`` per run, ``compare.png`` and ``compare.csv`` (the final rolling means
per group) into the Hydra run folder.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pydantic
from omegaconf import DictConfig
from pydantic import model_validator

from mddpg.analysis.curves import (
    find_runs,
    load_metrics,
    plot_compare,
    plot_run,
    rolling_mean,
    run_overrides,
    run_title,
    short_labels,
)
from mddpg.cli import hydra_app
from mddpg.config import app_source, to_plain
from mddpg.schema import Bool, ConfigError, Int, Invalid, Schema, did_you_mean, validate

FINAL_KEYS = ("steps", "return", "success")


class PlotCurvesAppSchema(Schema):
    """The composed config of ``mddpg-plot-curves`` (``conf/plot_curves.yaml``)."""

    runs: list[str] | str | None = None  # run folders and/or folders holding runs
    window: Int = pydantic.Field(ge=1)  # episodes of the rolling mean
    pool: list[str] = ["seed"]  # override keys that do not split groups
    each: Bool = True  # also one panel figure per run

    @model_validator(mode="after")
    def _check(self) -> PlotCurvesAppSchema:
        if not self.runs:
            raise Invalid(
                "runs",
                f"found {self.runs!r}; allowed: a list of run or sweep folders, "
                "e.g. 'runs=[outputs/train/<time>]'",
            )
        return self


Metrics = dict[str, np.ndarray]


def check_pool(pool: list[str], runs: list[Path], source: str) -> None:
    """A ``pool`` key (beyond ``seed``) that no run's overrides set is a :class:`ConfigError`
    (a misspelt key would silently pool nothing)."""
    keys = sorted({o.split("=")[0].lstrip("+~") for r in runs for o in run_overrides(r, ()) or []})
    for p in pool:
        if p != "seed" and p not in keys:
            raise ConfigError(
                source,
                "pool",
                f"found '{p}', a key no run's overrides set; allowed: keys they set "
                f"({', '.join(keys) or 'none'}){did_you_mean(p, keys)}",
            )


def group_runs(
    metrics: dict[Path, Metrics], pool: list[str]
) -> tuple[dict[str, list[Metrics]], dict[str, list[str]]]:
    """Runs grouped by their overrides minus the keys in ``pool``: (label -> metrics of its
    runs, label -> its overrides)."""
    groups: dict[str, list[Metrics]] = {}
    overrides: dict[str, list[str]] = {}
    for run, m in metrics.items():
        kept = run_overrides(run, pool)
        label = run.name if kept is None else (" ".join(kept) or "default")
        groups.setdefault(label, []).append(m)
        overrides.setdefault(label, kept if kept is not None else [run.name])
    return groups, overrides


def legend_labels(overrides: dict[str, list[str]]) -> tuple[list[str], list[str]]:
    """Labels for the legend (the groups' overrides without those all share) and the shared
    overrides; the full labels where shortening would make two alike."""
    labels, shared = short_labels(list(overrides.values()))
    if len(set(labels)) < len(labels):
        return list(overrides), []
    return labels, shared


@hydra_app("plot_curves", schema=PlotCurvesAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-curves``."""
    from hydra.core.hydra_config import HydraConfig

    out = Path(HydraConfig.get().runtime.output_dir)
    c = validate(PlotCurvesAppSchema, to_plain(cfg), app_source("plot_curves"))
    given = [c.runs] if isinstance(c.runs, str) else list(c.runs or [])
    runs = find_runs([Path(p) for p in given], source=app_source("plot_curves", ("runs",)))
    metrics = {run: load_metrics(run / "metrics.csv") for run in runs}
    check_pool(c.pool, runs, app_source("plot_curves", ("pool",)))
    groups, overrides = group_runs(metrics, c.pool)
    window = c.window
    if c.each:
        for k, (run, m) in enumerate(metrics.items()):
            plot_run(m, out / f"curves_{k}.png", title=run_title(run), window=window)
    labels, shared = legend_labels(overrides)
    title = f"{len(runs)} runs, rolling mean of {window} episodes"
    if shared:
        title += f"; every group: {' '.join(shared)}"
    plot_compare(
        dict(zip(labels, groups.values(), strict=True)),
        out / "compare.png",
        window=window,
        title=title,
    )
    with (out / "compare.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["group", "runs", *(f"final_{k}" for k in FINAL_KEYS)])
        for label, ms in groups.items():
            final = {k: np.mean([rolling_mean(m[k], window)[-1] for m in ms]) for k in FINAL_KEYS}
            w.writerow([label, len(ms), *(f"{final[k]:.4g}" for k in FINAL_KEYS)])
            print(
                f"{label:40} runs={len(ms)} last-{window} steps {final['steps']:.2f} "
                f"return {final['return']:.3f} success {final['success']:.2f}"
            )
    print(f"wrote {out / 'compare.png'} and compare.csv")


if __name__ == "__main__":
    main()
