"""Wall time of one default training run against Stable-Baselines3's DDPG, in the same process.

Both train on the same gymnasium environment (``mddpg/PegInHole-v0``: dual peg, P controller
``paper_sim``, fuzzy reward ``paper``, observations normalised by the task's bounds) for the same
number of environment steps, with the same schedule (50 gradient updates of batch 64 after every
10 episodes), networks of the same widths, Table I's hyper-parameters and one torch thread.
SB3's DDPG has no batch normalisation and one learning rate for both networks (1e-3), and uses
plain OU noise; ours runs the default MDDPG (feedback exploration, batch norm).

    python bench/train.py                 # the default 1000-episode run
    python bench/train.py --episodes 200  # shorter
    python bench/train.py --no-sb3        # ours only

Needs the bench extra: ``pip install -e ".[bench]"``.
"""

from __future__ import annotations

import argparse
import csv
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import mddpg  # noqa: F401  (registers the environment)
from mddpg.config import RULES_DIR, compose_plain
from mddpg.envs import load_task
from mddpg.rewards import FuzzyReward
from mddpg.train import train


def run_ours(episodes: int, seed: int) -> dict:
    overrides = [
        f"train.episodes={episodes}",
        "train.progress=false",
        "train.tensorboard=false",
        f"seed={seed}",
        "eval.episodes=1",
    ]
    cfg = compose_plain("train", overrides)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        train(cfg, Path(tmp))
        seconds = time.perf_counter() - t0
        with (Path(tmp) / "metrics.csv").open() as fh:
            rows = list(csv.DictReader(fh))
    steps = sum(int(r["steps"]) for r in rows)
    return {
        "seconds": seconds,
        "env_steps": steps,
        "updates": sum(int(r["updates"]) for r in rows),
        "episodes": len(rows),
        "last100_steps": np.mean([int(r["steps"]) for r in rows[-100:]]),
    }


def run_sb3(env_steps: int, seed: int) -> dict:
    from stable_baselines3 import DDPG
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    task = load_task("dual_peg")
    low, high = np.asarray(task.obs_low), np.asarray(task.obs_high)
    env = gym.make(
        "mddpg/PegInHole-v0",
        task="dual_peg",
        controller="paper_sim",
        reward_fn=FuzzyReward(RULES_DIR / "reward" / "paper.yaml"),
    )
    space = gym.spaces.Box(-1.0, 1.0, (12,), np.float64)
    env = gym.wrappers.TransformObservation(
        env, lambda o: np.clip(2 * (o - low) / (high - low) - 1, -1, 1), space
    )
    noise = OrnsteinUhlenbeckActionNoise(np.zeros(6), 0.2 * np.ones(6), theta=0.15, dt=0.01)
    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=1e-3,
        buffer_size=10_000,
        learning_starts=64,
        batch_size=64,
        tau=1e-3,
        gamma=0.95,
        train_freq=(10, "episode"),
        gradient_steps=50,
        action_noise=noise,
        policy_kwargs={"net_arch": [64, 64]},
        device="cpu",
        seed=seed,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=env_steps)
    seconds = time.perf_counter() - t0
    return {
        "seconds": seconds,
        "env_steps": model.num_timesteps,
        "updates": model._n_updates,
        "episodes": model._episode_num,
    }


def warm_up() -> None:
    """Import and initialise both frameworks once, so neither run pays the other's imports."""
    import matplotlib.pyplot  # noqa: F401  (our final evaluation plots)
    from stable_baselines3 import DDPG

    from mddpg.agent import DDPG as Ours

    Ours()
    DDPG("MlpPolicy", "Pendulum-v1", device="cpu")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-sb3", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if not args.no_sb3:
        warm_up()
    ours = run_ours(args.episodes, args.seed)
    rows = [("mddpg (this project)", ours)]
    if not args.no_sb3:
        rows.append(("stable-baselines3 DDPG", run_sb3(ours["env_steps"], args.seed)))
    print(
        f"{'run':24}{'seconds':>10}{'episodes':>10}{'env steps':>11}{'updates':>9}"
        f"{'us/step':>9}{'ms/update':>11}"
    )
    for name, r in rows:
        print(
            f"{name:24}{r['seconds']:10.1f}{r['episodes']:10d}{r['env_steps']:11d}"
            f"{r['updates']:9d}{r['seconds'] / r['env_steps'] * 1e6:9.0f}"
            f"{r['seconds'] / max(r['updates'], 1) * 1e3:11.2f}"
        )
    if len(rows) == 2:
        print(
            f"ours / SB3 wall time: {ours['seconds'] / rows[1][1]['seconds']:.2f}"
            " (target <= 0.5); ours within 60 s:",
            ours["seconds"] <= 60,
        )
    print(f"ours: mean steps over the last 100 episodes {ours['last100_steps']:.2f}")


if __name__ == "__main__":
    main()
