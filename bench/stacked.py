"""Time of one stacked update of S agents, exact (``StackedDDPG``) against the feature-major
layout (``FastStackedDDPG``, ``train.parallel_exact=false``), in one process:

    python bench/stacked.py                 # S = 1, 4, 16, 20
    python bench/stacked.py --seeds 16 --rounds 9

Both start from the same S agents and update on the same random batches (batch 64, the default
networks); each round times ``--updates`` updates of one, then of the other (alternating, so
background load hits both alike), and the median round is printed, with the ratio. Replay
sampling is left out (the training loop's round adds ~0.03 ms per seed).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.fast_stacked import FastStackedDDPG
from mddpg.agent.stacked import StackedBatch, StackedDDPG


def _batches(s: int, n: int, count: int, rng: np.random.Generator) -> list[StackedBatch]:
    return [
        StackedBatch(
            rng.uniform(-1, 1, (n, s, 12)).astype(np.float32),
            rng.uniform(-0.2, 0.2, (n, s, 6)).astype(np.float32),
            rng.uniform(-1, 0, (n, s)).astype(np.float32),
            rng.uniform(-1, 1, (n, s, 12)).astype(np.float32),
            (rng.random((n, s)) < 0.05).astype(np.float32),
        )
        for _ in range(count)
    ]


def time_seeds(s: int, updates: int, rounds: int) -> tuple[float, float]:
    """Median ms per update (exact, fast) for ``s`` agents."""
    cfg = DDPGConfig(num_threads=1)
    agents = [DDPG(cfg, seed=k) for k in range(s)]
    exact, fast = StackedDDPG.from_agents(agents), FastStackedDDPG.from_agents(agents)
    batches = _batches(s, cfg.batch_size, updates, np.random.default_rng(0))
    for st in (exact, fast):  # warm-up (the exact update probes its products once)
        for b in batches[:5]:
            st.update(b)
    times: dict[str, list[float]] = {"exact": [], "fast": []}
    for _ in range(rounds):
        for name, st in (("exact", exact), ("fast", fast)):
            t0 = time.perf_counter()
            for b in batches:
                st.update(b)
            times[name].append((time.perf_counter() - t0) / len(batches) * 1e3)
    return float(np.median(times["exact"])), float(np.median(times["fast"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[1, 4, 16, 20])
    parser.add_argument("--updates", type=int, default=50, help="updates per timed round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print("seeds | exact ms/update | fast ms/update | exact / fast")
    for s in args.seeds:
        e, f = time_seeds(s, args.updates, args.rounds)
        print(f"{s} | {e:.2f} | {f:.2f} | {e / f:.2f}")


if __name__ == "__main__":
    main()
