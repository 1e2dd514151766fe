"""kill -9 of a trainer on the (virtual) robot mid-episode, then resume: every episode of the
last checkpoint is kept, every episode after it is trained again, no transition is lost."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import pytest
import torch

from .conftest import FAST


def _train(port: int, run, *more: str) -> list[str]:
    fast = [f"robot.{k}={v}" for k, v in FAST.items() if k != "move_timeout"]
    return [sys.executable, "-m", "mddpg.train", "env=robot", "exp=robot_task",
            f"robot.port={port}", "robot.move_timeout=2.0", *fast, "train.progress=false",
            "train.tensorboard=false", "train.updates=5", "eval.episodes=1",
            f"hydra.run.dir={run}", *more]  # fmt: skip


def _episodes(run) -> list[int]:
    with (run / "metrics.csv").open() as fh:
        return [int(r["episode"]) for r in csv.DictReader(fh)]


@pytest.mark.slow
@pytest.mark.timeout(150)
def test_kill_9_mid_episode_then_resume_loses_nothing(make_robot, tmp_path):
    robot = make_robot("dual_peg_robot", latency=0.01)  # ~0.5 s per episode
    run = tmp_path / "run"
    proc = subprocess.Popen(_train(robot.port, run, "train.episodes=8"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    try:
        deadline = time.monotonic() + 25
        while time.monotonic() < deadline:  # a checkpoint after episode 2, then mid-episode
            if (run / "checkpoint.pt").is_file() and len(_episodes(run)) >= 3:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the trainer wrote no checkpoint in time")
        time.sleep(0.2)  # inside the next episode (~0.5 s each)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    saved = torch.load(run / "checkpoint.pt", weights_only=False)
    kept = saved["episode"]
    assert kept >= 3 and saved["replay"]["size"] > 0
    with (run / "metrics.csv").open() as fh:
        steps_before = sum(int(r["steps"]) for r in csv.DictReader(fh) if int(r["episode"]) < kept)
    assert saved["replay"]["size"] == steps_before  # every transition up to the checkpoint

    resume = [sys.executable, "-m", "mddpg.train", f"resume={run}"]  # the run's own settings
    done = subprocess.run(resume, capture_output=True, text=True, timeout=90)
    assert done.returncode == 0, done.stderr[-3000:]
    assert _episodes(run) == list(range(8))  # each episode once: the cut one trained again
    final = torch.load(run / "checkpoint.pt", weights_only=False)
    with (run / "metrics.csv").open() as fh:
        total = sum(int(r["steps"]) for r in csv.DictReader(fh))
    assert final["episode"] == 8 and final["replay"]["size"] == total
