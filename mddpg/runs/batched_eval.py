"""The 50-test protocol of many policies at once: every (policy, test episode) pair is one row
of one batched simulator (the final evaluation of parallel seeds).

:func:`batched_test_episodes` runs, for each of P environments and their policies, the test
episodes ``seed .. seed + E - 1`` as :func:`mddpg.runs.evaluation.run_test_episode` runs them
one by one, but as P x E rows of a :class:`~mddpg.runs.lockstep.SimGroup`: each row is reset
through its policy's own environment (start pose, noise stream), the rows step together, and the
policies act through one :class:`~mddpg.agent.networks.StackedPolicy` call per step (row by row
the single policy's product). The traces are the one-by-one traces bit for bit
(``tests/runs/test_batched_eval.py``). Where the batched simulator would round differently (a
compliant mount with the numpy solve, :func:`~mddpg.runs.lockstep.batches_exactly`) the
episodes run one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mddpg.agent.networks import FoldedPolicy, StackedPolicy
from mddpg.envs.sim import REASONS
from mddpg.runs.evaluation import EpisodeTrace, Policy, run_test_episode
from mddpg.runs.lockstep import SimGroup, batches_exactly

__all__ = ["stacked_actor", "batched_test_episodes"]

RowsPolicy = Callable[[np.ndarray], np.ndarray]
"""Raw observations (rows, 12) -> actions (rows, 6), each row as its own policy acts on it."""


def stacked_actor(
    policies: Sequence[FoldedPolicy], normalize: Callable[[np.ndarray], np.ndarray], repeat: int
) -> RowsPolicy:
    """The trained actors on normalised observations, each for ``repeat`` consecutive rows:
    row ``k * repeat + i`` acts as ``policies[k](normalize(obs))``."""
    stacked = StackedPolicy()
    stacked.load(list(policies))

    def act(obs: np.ndarray) -> np.ndarray:
        return stacked.each_row(normalize(obs), repeat)

    return act


def batched_test_episodes(
    envs: Sequence[Any],
    act: RowsPolicy,
    singles: Sequence[Policy],
    episodes: int,
    seed: int,
    start: str | None = None,
    pose: Any = None,
) -> list[list[EpisodeTrace]]:
    """For each ``envs[k]`` (all of one task, action map and reward), its policy's test
    episodes ``seed .. seed + episodes - 1``; ``act`` acts for all rows (row ``k * episodes +
    i``: environment ``k``, episode ``i``), ``singles[k]`` is the same policy on one raw
    observation (used where the episodes run one by one). ``start``, ``pose`` as
    :func:`~mddpg.runs.evaluation.run_test_episode`."""
    if not batches_exactly(envs[0]):
        return [
            [run_test_episode(env, pol, seed + i, start, pose) for i in range(episodes)]
            for env, pol in zip(envs, singles, strict=True)
        ]
    rows = [env for env in envs for _ in range(episodes)]
    n = len(rows)
    group = SimGroup(rows)
    options: dict[str, Any] = {}
    if start:
        options["start"] = start
    if pose is not None:
        options["pose"] = list(pose)
    seeds = [seed + i for _ in envs for i in range(episodes)]
    active = np.ones(n, dtype=bool)
    obs, depth = group.reset(seeds, active, options or None)
    depths, forces, moments = [depth.copy()], [obs[:, 6:9].copy()], [obs[:, 9:12].copy()]
    ret = [0.0] * n
    end_steps = np.zeros(n, dtype=np.int64)
    end_success = np.zeros(n, dtype=bool)
    end_reason = np.zeros(n, dtype=np.int64)
    while active.any():
        obs, reward, terminated, truncated, info = group.step(act(obs), active)
        idx = np.flatnonzero(active).tolist()
        for k in idx:  # as run_test_episode adds float(reward) step by step
            ret[k] += float(reward[k])
        depths.append(info["depth"].copy())
        forces.append(obs[:, 6:9].copy())
        moments.append(obs[:, 9:12].copy())
        done = active & (terminated | truncated)
        end_steps[done] = info["steps"][done]
        end_success[done] = info["success"][done]
        end_reason[done] = info["reason_code"][done]
        active = active & ~done
    out: list[list[EpisodeTrace]] = []
    for k in range(len(envs)):
        traces = []
        for i in range(episodes):
            r = k * episodes + i
            t = int(end_steps[r]) + 1
            traces.append(
                EpisodeTrace(
                    seed=seed + i,
                    success=bool(end_success[r]),
                    reason=REASONS[int(end_reason[r])],
                    steps=int(end_steps[r]),
                    ret=ret[r],
                    depth=np.array([d[r] for d in depths[:t]]),
                    force=np.array([f[r] for f in forces[:t]]),
                    moment=np.array([m[r] for m in moments[:t]]),
                )
            )
        out.append(traces)
    return out
