"""``mddpg-train seeds=S`` and ``resume=<parallel run>`` from the command line."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest

TINY = ["train.updates_every=2", "train.updates=2", "train.warmup=16", "agent.batch_size=16",
        "eval.episodes=1", "train.progress=false", "train.tensorboard=false"]  # fmt: skip


def _rows(path) -> list[int]:
    with path.open() as fh:
        return [int(r["episode"]) for r in csv.DictReader(fh)]


def test_seeds_then_resume_from_the_command_line(tmp_path):
    run = tmp_path / "run"
    first = [sys.executable, "-m", "mddpg.train", "seeds=2", "seed=5", "train.episodes=4",
             *TINY, f"hydra.run.dir={run}"]  # fmt: skip
    done = subprocess.run(first, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    assert sorted(p.name for p in run.glob("seed_*")) == ["seed_5", "seed_6"]
    again = [sys.executable, "-m", "mddpg.train", f"resume={run}", "train.episodes=6"]
    done = subprocess.run(again, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "resuming" in done.stdout
    for seed in (5, 6):
        assert _rows(run / f"seed_{seed}" / "metrics.csv") == list(range(6))


def test_lockstep_refuses_the_robot_and_async_before_anything_runs():
    cmd = [sys.executable, "-m", "mddpg.train", "seeds=2", "env=robot"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert "train.parallel_seeds: found 2 with env.kind 'robot'" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_seeds_and_a_different_parallel_count_are_refused():
    """``seeds=3 train.parallel_seeds=2`` would train two seeds of the three asked for: refused
    for a new run, from the command line too; a saved config holding both (a run of an earlier
    version) still checks, so it can be resumed and evaluated."""
    from mddpg.config import compose_plain
    from mddpg.runs.compose import check_config, check_seed_count
    from mddpg.schema import ConfigError

    for given in (["seeds=3", "train.parallel_seeds=2"], ["seeds=20", "train.parallel_seeds=1"]):
        cfg = compose_plain("train", given)
        with pytest.raises(ConfigError, match=r"seeds: found \d+ with train.parallel_seeds \d+"):
            check_seed_count(cfg, "conf/train.yaml")
        check_config(cfg, {"app": "conf/train.yaml"})  # a saved config: loadable
    for fine in (["seeds=3"], ["train.parallel_seeds=4"], ["seeds=2", "train.parallel_seeds=2"]):
        check_seed_count(compose_plain("train", fine), "conf/train.yaml")
    cmd = [sys.executable, "-m", "mddpg.train", "seeds=3", "train.parallel_seeds=2"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert "seeds: found 3 with train.parallel_seeds 2; allowed: one count" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
