"""``mddpg-report`` as a command: a report folder from ``out=``, one-line config errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from .runs import config, make_run


def report_app(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mddpg.report.app", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=180,
    )


def test_the_command_writes_the_report_folder_given_by_out(tmp_path: Path) -> None:
    for seed in (0, 1):
        make_run(tmp_path / "sweep" / str(seed), config(seed=seed))
    result = report_app(
        tmp_path, "runs=[sweep]", "out=rep", "bootstrap.reps=100", "traces=false", "window=2"
    )
    assert result.returncode == 0, result.stderr[-3000:]
    out = tmp_path / "rep"
    assert f"wrote {out / 'index.html'}" in result.stdout
    assert (out / "index.html").is_file() and (out / "report.md").is_file()
    assert (out / ".hydra" / "config.yaml").is_file()  # the report's own settings
    claims = (out / "claims.csv").read_text()
    assert claims.count("not run") >= 4  # the paper's claims need variants these runs lack


def one_line(result: subprocess.CompletedProcess[str]) -> str:
    assert result.returncode == 1, result.stderr[-3000:]
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    return lines[0]


def test_config_mistakes_are_one_line(tmp_path: Path) -> None:
    assert one_line(report_app(tmp_path)) == (
        "error: conf/report.yaml: runs: found nothing (null); allowed: a list of run or sweep "
        "folders, e.g. 'runs=[multirun/train/<time>]'"
    )
    line = one_line(report_app(tmp_path, "runs=[x]", "bootstrap.reps=10"))
    assert line == (
        "error: conf/report.yaml with overrides runs=[x] bootstrap.reps=10: bootstrap.reps: "
        "found the number 10; allowed: a number >= 100"
    )
    line = one_line(report_app(tmp_path, "runs=[x]", "claims=papr"))
    assert line.startswith("error: claims 'papr': not found; looked in ")
    assert line.endswith("(did you mean 'paper'?)")
    line = one_line(report_app(tmp_path, "runs=[nowhere]"))
    assert line.startswith("error: conf/report.yaml with overrides runs=[nowhere]: runs[0]: ")
    make_run(tmp_path / "cut", evals={})
    line = one_line(report_app(tmp_path, "runs=[cut]"))
    assert "runs: found 1 run folder(s), none complete (first: cut: no evaluation files" in line


def test_a_users_claims_file_is_found_in_conf_and_checked(tmp_path: Path) -> None:
    make_run(tmp_path / "run")
    mine = tmp_path / "conf" / "report" / "claims" / "mine.yaml"
    mine.parent.mkdir(parents=True)
    mine.write_text(
        "claims:\n"
        "  - id: X\n"
        "    statement: s\n"
        "    comparisons:\n"
        "      - metric: {source: train, column: steps, better: lower}\n"
        "        a: {reward.kind: fuzzy}\n"
        "        b: {reward.kind: time}\n"
        "        expct: better\n"
    )
    line = one_line(report_app(tmp_path, "runs=[run]", "claims=mine"))
    assert line.startswith(
        "error: conf/report/claims/mine.yaml: claims[0].comparisons[0].expct: unknown key; "
        "allowed: label, metric, where, a, b, expect, margin"
    )
