"""Timing of the agent and the exploration hot paths: ``python bench/agent.py``.

Prints ms per update (replay sample + :meth:`DDPG.update`, batch 64), us per single-state
``DDPG.act`` and per exploratory step (``Explorer.act`` + ``after_step``, kind ``feedback``), and
the cost of the agent's share of a default run (1000 episodes: 5000 updates, ~25k steps).
"""

from __future__ import annotations

import argparse
import pathlib
import time

import numpy as np
import yaml

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.replay import ReplayBuffer
from mddpg.exploration import StepFeedback, make_exploration

TABLE = pathlib.Path(__file__).parents[1] / "rules" / "exploration" / "paper.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--updates", type=int, default=2000)
    parser.add_argument("--acts", type=int, default=10000)
    args = parser.parse_args()

    agent = DDPG(DDPGConfig(num_threads=args.threads))
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(capacity=10_000)
    n = 10_000
    buf.add(
        rng.uniform(-1, 1, (n, 12)),
        rng.uniform(-0.2, 0.2, (n, 6)),
        rng.uniform(-1, 0, n),
        rng.uniform(-1, 1, (n, 12)),
        rng.random(n) < 0.02,
    )
    for _ in range(50):  # warm-up
        agent.update(buf.sample(64, rng))
    t0 = time.perf_counter()
    for _ in range(args.updates):
        agent.update(buf.sample(64, rng))
    ms_update = (time.perf_counter() - t0) / args.updates * 1e3

    obs = rng.uniform(-1, 1, (args.acts, 12)).astype(np.float32)
    t0 = time.perf_counter()
    for o in obs:
        agent.act(o)
    us_act = (time.perf_counter() - t0) / args.acts * 1e6

    explorer = make_exploration(
        "feedback",
        yaml.safe_load(TABLE.read_text()),
        actor=agent.actor,
        action_bound=agent.cfg.net.action_bound,
        gamma=agent.cfg.gamma,
        rng=np.random.default_rng(1),
    )
    a_e = np.array([0.01, -0.02, -1.0, 0.0, 0.01, 0.0])
    t0 = time.perf_counter()
    for o in obs:
        a = explorer.act(o)
        explorer.after_step(StepFeedback(a_e, a_e * (1 + a), -0.5, -0.4))
    us_explore = (time.perf_counter() - t0) / args.acts * 1e6

    run_s = 5000 * ms_update / 1e3 + 25_000 * us_explore / 1e6
    print(f"threads={args.threads}")
    print(f"update (sample + step, batch 64): {ms_update:.2f} ms")
    print(f"DDPG.act, one state:              {us_act:.1f} us")
    print(f"Explorer 'feedback' act+after_step: {us_explore:.1f} us")
    print(f"agent share of a 1000-episode run (5000 updates, 25k steps): {run_s:.1f} s")


if __name__ == "__main__":
    main()
