"""``mddpg-report``: one report folder from training runs and sweeps.

    mddpg-report 'runs=[multirun/train/<time>]'                     # -> outputs/report/<time>/
    mddpg-report 'runs=[multirun/train/<t1>,outputs/train/<t2>]' out=reports/paper claims=paper

Writes ``index.html`` (one self-contained page), ``report.md``, the figures (PNG) and a CSV of
every number into the report folder (``out``, or ``outputs/report/<time>``). See
:mod:`mddpg.report` for what the report holds and ``conf/report.yaml`` for the settings.
"""

from __future__ import annotations

from pathlib import Path

import pydantic
from omegaconf import DictConfig
from pydantic import model_validator

from mddpg.cli import hydra_app
from mddpg.config import app_source, to_plain
from mddpg.report import html, markdown
from mddpg.report.build import ReportSettings, build_report
from mddpg.report.stats import Bootstrap
from mddpg.schema import Bool, Int, Invalid, Num, Schema, describe, validate


class BootstrapSchema(Schema):
    """``bootstrap`` of ``conf/report.yaml``."""

    reps: Int = pydantic.Field(ge=100)
    confidence: Num = pydantic.Field(gt=0, lt=1)
    seed: Int = pydantic.Field(ge=0)


class ReportAppSchema(Schema):
    """The composed config of ``mddpg-report`` (``conf/report.yaml``)."""

    runs: list[str] | str | None = None
    out: str | None = None
    claims: str | None = "paper"
    last_n: Int = pydantic.Field(ge=1)
    window: Int = pydantic.Field(ge=1)
    min_runs: Int = pydantic.Field(ge=1)
    traces: Bool = True
    jobs: Int = pydantic.Field(default=2, ge=1, le=2)
    bootstrap: BootstrapSchema
    pool: list[str] = []

    @model_validator(mode="after")
    def _check(self) -> ReportAppSchema:
        if not self.runs:
            raise Invalid(
                "runs",
                f"found {describe(self.runs)}; allowed: a list of run or sweep folders, "
                "e.g. 'runs=[multirun/train/<time>]'",
            )
        return self


def settings_of(c: ReportAppSchema, source: str) -> ReportSettings:
    """The checked app config as :class:`ReportSettings`."""
    given = [c.runs] if isinstance(c.runs, str) else list(c.runs or [])
    b = c.bootstrap
    return ReportSettings(
        runs=[Path(p) for p in given],
        claims=c.claims,
        last_n=c.last_n,
        window=c.window,
        min_runs=c.min_runs,
        bootstrap=Bootstrap(b.reps, float(b.confidence), b.seed),
        traces=c.traces,
        pool=list(c.pool),
        source=source,
        jobs=c.jobs,
    )


def write_report(settings: ReportSettings, out: Path) -> Path:
    """Build the report into ``out``; returns the path of ``index.html``."""
    doc = build_report(settings, out)
    markdown.write(doc, out / "report.md")
    return html.write(doc, out / "index.html")


@hydra_app("report", schema=ReportAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-report``."""
    from hydra.core.hydra_config import HydraConfig

    out = Path(HydraConfig.get().runtime.output_dir)
    source = app_source("report")
    c = validate(ReportAppSchema, to_plain(cfg), source)
    page = write_report(settings_of(c, app_source("report", ("runs",))), out)
    print(f"wrote {page} and report.md, figures and CSVs into {out}")


if __name__ == "__main__":
    main()
