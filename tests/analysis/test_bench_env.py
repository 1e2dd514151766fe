"""bench/env.py --p-controller: any task file, unknown names refused before any episode."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.config import REPO_ROOT

BENCH = REPO_ROOT / "bench" / "env.py"


def bench(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(BENCH), "--p-controller", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )


@pytest.mark.skipif(not BENCH.is_file(), reason="bench/ is not shipped in the wheel")
def test_any_task_name_or_file(tmp_path: Path) -> None:
    own = tmp_path / "my_task.yaml"
    text = (REPO_ROOT / "conf" / "task" / "single_peg.yaml").read_text()
    own.write_text(text.replace("name: single_peg", "name: my_task"))
    result = bench(
        tmp_path,
        "--task",
        "triple_peg",
        "--task",
        f"{own},quad_peg",
        "-n",
        "4",
        "--start",
        "random",
    )
    assert result.returncode == 0, result.stderr
    rows = result.stdout.strip().splitlines()
    assert [r.split()[:3] for r in rows] == [
        ["triple_peg", "paper_sim", "random"],
        ["my_task", "paper_sim", "random"],
        ["quad_peg", "paper_sim", "random"],
    ]
    assert all("success" in r for r in rows)


@pytest.mark.skipif(not BENCH.is_file(), reason="bench/ is not shipped in the wheel")
def test_unknown_names_stop_before_any_episode(tmp_path: Path) -> None:
    result = bench(tmp_path, "--task", "single_peg,tripel_peg", "-n", "4")
    assert result.returncode == 1 and result.stdout == ""
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: task 'tripel_peg': not found")
    assert "dual_peg, dual_peg_authors, dual_peg_robot, quad_peg, single_peg, triple_peg" in line
    assert "did you mean 'triple_peg'?" in line
    result = bench(tmp_path, "--task", "single_peg", "--controller", "paper_sm", "-n", "4")
    assert result.returncode == 1 and result.stdout == ""
    assert "controller table 'paper_sm'" in result.stderr and "'paper_sim'" in result.stderr
    result = bench(tmp_path, "--start", "exact")
    assert result.returncode == 2 and "--start: found 'exact'; allowed: random, robustness" in (
        result.stderr
    )


@pytest.mark.slow  # where numba's cache is cold it compiles both loops (20-30 s here)
@pytest.mark.skipif(not BENCH.is_file(), reason="bench/ is not shipped in the wheel")
def test_the_side_by_side_rows_cover_every_solve() -> None:
    """The speed rows: rigid and the compliant mount with each implementation of its solve,
    measured in alternating rounds (tiny sizes here: the figures are not checked)."""
    import importlib.util

    from mddpg.envs.compliance import SOLVERS

    spec = importlib.util.spec_from_file_location("bench_env", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    batch = mod.side_by_side_batch(n_envs=8, rounds=2, steps=2)
    assert list(batch) == ["rigid", *SOLVERS] and all(min(t) > 0 for t in batch.values())
    single = mod.side_by_side_single(rounds=1, seconds=0.01)
    assert list(single) == ["rigid", "compiled", "numpy"] and all(t > 0 for t in single.values())
    assert mod.first_compiled_step() > 0
