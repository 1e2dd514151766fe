"""The header's training wall time: a parallel run's seeds share one clock."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

from mddpg.report.build import PARALLEL_MARKER, training_time
from mddpg.runs.parallel import MARKER


def test_parallel_seeds_count_once_with_their_longest(tmp_path: Path) -> None:
    """Catches: the 20 seeds of a lockstep run summed (20 times the job's time), and runs of
    separate jobs (a sweep of single runs) counted once."""
    par = tmp_path / "sweep" / "0"
    par.mkdir(parents=True)
    (par / MARKER).write_text("seeds: [0, 1, 2]\n")
    runs = [SimpleNamespace(path=par / f"seed_{k}", wall_time=w) for k, w in enumerate((9, 10, 8))]
    runs += [
        SimpleNamespace(path=tmp_path / "sweep" / "1", wall_time=5.0),  # single runs: each a job
        SimpleNamespace(path=tmp_path / "sweep" / "2", wall_time=7.0),
        SimpleNamespace(path=tmp_path / "sweep" / "3", wall_time=math.nan),  # no wall time
    ]
    assert training_time(runs) == (10.0 + 5.0 + 7.0, 3)
    assert training_time([]) == (0.0, 0)
    assert PARALLEL_MARKER == MARKER
