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


def test_a_seed_resumed_alone_with_other_settings_is_not_overridden_silently(tmp_path):
    """seed_6 resumed alone to 8 episodes, then the whole run resumed with no episodes given:
    refused naming the key (before: seed 5's config, 4 episodes, applied to both, and seed 6
    said to resume at episode 4). Given on the command line, it holds for every seed."""
    run = tmp_path / "run"

    def cli(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "mddpg.train", *args], capture_output=True,
                              text=True, timeout=180)  # fmt: skip

    assert (
        cli("seeds=2", "seed=5", "train.episodes=4", *TINY, f"hydra.run.dir={run}").returncode == 0
    )
    alone = cli(f"resume={run}/seed_6", "train.episodes=8")
    assert alone.returncode == 0, alone.stderr[-2000:]
    whole = cli(f"resume={run}")
    assert whole.returncode == 1
    assert whole.stderr.strip() == (
        f"error: {run}/seed_6/checkpoint.pt: train.episodes: found 8, seed 5's is 4 (a seed "
        f"resumed alone with other settings); allowed: the same for every seed: give "
        f"train.episodes=<value> with resume={run} to set it for all of them"
    )
    both = cli(f"resume={run}", "train.episodes=10")
    assert both.returncode == 0, both.stderr[-2000:]
    assert f"resuming {run} at episodes 4-8 (seeds)" in both.stdout
    for seed in (5, 6):
        assert _rows(run / f"seed_{seed}" / "metrics.csv") == list(range(10))


BOOM = """
import sys
import mddpg.runs.lockstep as lockstep
def boom(*args, **kwargs):
    raise AttributeError("'NoneType' object has no attribute '_invalidate_flags_cache'")
lockstep.Lockstep.__init__ = boom
sys.argv = ["mddpg-train", *sys.argv[1:]]
from mddpg.train import main
main()
"""


def test_an_error_before_the_first_episode_leaves_the_folder_usable(tmp_path):
    """An error after parallel.yaml is written, before any episode (as an interrupt that
    OmegaConf turned into another error): the folder is not left marked as a run (before:
    the same command was refused, 'holds a run already (parallel.yaml)', and resume= found
    no checkpoint)."""
    run = tmp_path / "run"
    args = ["seeds=2", "train.episodes=2", *TINY, f"hydra.run.dir={run}"]
    failed = subprocess.run([sys.executable, "-c", BOOM, *args], capture_output=True, text=True,
                            timeout=180)  # fmt: skip
    assert failed.returncode != 0 and "_invalidate_flags_cache" in failed.stderr
    assert not (run / "parallel.yaml").exists()
    again = subprocess.run([sys.executable, "-m", "mddpg.train", *args], capture_output=True,
                           text=True, timeout=180)  # fmt: skip
    assert again.returncode == 0, again.stderr[-2000:]
    assert _rows(run / "seed_1" / "metrics.csv") == [0, 1]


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
