"""Helpers of the sweep tests: a real ``mddpg-train -m`` in a subprocess, bounded in time.

Each sweep trains seeds 0 and 1 for 3 episodes and evaluates 2 episodes, in a fresh working
directory, and logs the id of the process that ran each job into the job's ``train.log`` (a
job run by a launcher's worker has another process id than ``mddpg-train`` itself).
"""

from __future__ import annotations

import csv
import importlib.util
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

# the same 2-seed sweep under every launcher
TINY = [
    "seed=0,1",
    "train.episodes=3",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=2",
    "hydra.job_logging.formatters.simple.format='pid=%(process)d %(message)s'",
]
SEEDS = (0, 1)


def mddpg_train() -> str:
    """The ``mddpg-train`` console script of the running environment."""
    script = Path(sys.executable).with_name("mddpg-train")
    if not script.is_file():
        pytest.fail(f"{script}: missing; install the package (pip install -e .)")
    return str(script)


def need(module: str, what: str) -> None:
    """Skip the test, saying why, when the plugin ``module`` of the cluster extra is missing."""
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{what} is not installed: pip install -e '.[cluster]' (or '.[dev]')")


@dataclass
class Sweep:
    """A finished ``mddpg-train -m``: its exit code, output, process id and sweep folder."""

    returncode: int
    stdout: str
    stderr: str
    pid: int
    cwd: Path

    def folder(self) -> Path:
        """The one sweep folder under ``multirun/train/`` of the working directory."""
        found = sorted((self.cwd / "multirun" / "train").glob("*"))
        assert len(found) == 1, f"expected one sweep folder, found {found}\n{self.tail()}"
        return found[0]

    def tail(self, n: int = 3000) -> str:
        return f"stdout:\n{self.stdout[-n:]}\nstderr:\n{self.stderr[-n:]}"


def run_sweep(
    cwd: Path, *overrides: str, timeout: float, env: dict[str, str] | None = None
) -> Sweep:
    """``mddpg-train -m <TINY> <overrides>`` in ``cwd``; killed (its whole process group) and
    failed after ``timeout`` seconds."""
    proc = subprocess.Popen(
        [mddpg_train(), "-m", *TINY, *overrides],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, **(env or {})},
        start_new_session=True,  # its own process group: a timeout kills the workers too
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"mddpg-train -m did not finish in {timeout} s\n{out[-3000:]}\n{err[-3000:]}")
    return Sweep(proc.returncode, out, err, proc.pid, cwd)


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def job_pid(run: Path) -> int:
    """The process that ran a job, from its ``train.log`` (``pid=<n> ...`` lines)."""
    lines = (run / "train.log").read_text().splitlines()
    pids = {int(line.split()[0].removeprefix("pid=")) for line in lines if line.startswith("pid=")}
    assert len(pids) == 1, f"{run / 'train.log'}: expected one process id, found {pids}"
    return pids.pop()


def check_runs(sweep: Sweep) -> dict[int, Path]:
    """Assert the sweep's run folders ``<sweep>/0`` and ``<sweep>/1`` hold a full run of seeds
    0 and 1, each run by a process other than ``mddpg-train``; return them by seed."""
    assert sweep.returncode == 0, sweep.tail()
    folder = sweep.folder()
    assert (folder / "multirun.yaml").is_file()
    runs = {}
    for num, seed in enumerate(SEEDS):
        run = folder / str(num)
        assert f"- seed={seed}" in (run / ".hydra" / "overrides.yaml").read_text()
        metrics = read_csv(run / "metrics.csv")
        assert [int(r["episode"]) for r in metrics] == [0, 1, 2]
        summary = {r["policy"]: r for r in read_csv(run / "eval_summary.csv")}
        assert set(summary) == {"mddpg", "p_controller"}
        episodes = read_csv(run / "eval_episodes.csv")
        assert sorted((r["policy"], int(r["episode"])) for r in episodes) == [
            ("mddpg", 0),
            ("mddpg", 1),
            ("p_controller", 0),
            ("p_controller", 1),
        ]
        assert (run / "checkpoint.pt").is_file()
        assert job_pid(run) != sweep.pid, f"{run}: the job ran inside mddpg-train itself"
        runs[seed] = run
    return runs


def numbers(run: Path) -> list[dict[str, str]]:
    """A run's ``metrics.csv`` without its wall times (the numbers a launcher must not change)."""
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in read_csv(run / "metrics.csv")]


@pytest.fixture(scope="session")
def joblib_sweep(tmp_path_factory: pytest.TempPathFactory) -> tuple[Sweep, dict[int, Path]]:
    """The 2-seed sweep through the default launcher (joblib), and its runs by seed."""
    cwd = tmp_path_factory.mktemp("joblib")
    sweep = run_sweep(cwd, timeout=240)
    return sweep, check_runs(sweep)
