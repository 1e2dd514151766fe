"""Episodes and update rounds over any gymnasium-style environment; no Hydra, no files.

One training episode (the paper's simulation schedule, Section V-B)::

    reset from a start pose where contact is detected
    until success, a safety stop or K_max steps:
        a   = explorer.act(s)                    # revision of the P controller, in [-b, b]
        s'  = env.step(a)                        # a_bar = a_e * a + a_e (Eq. 7) is executed
        store (s, a, r, s', terminated)          # truncation at K_max still bootstraps
        explorer.after_step(a_e, a_bar, r, r_e)  # Eqs. 11-14 (feedback kinds)
    explorer.end_episode(rewards, r1, states)    # Eqs. 15-20 (parameter-noise kinds)

:func:`train_loop` runs episodes and, every ``updates_every`` episodes, ``updates`` DDPG updates
(Eqs. 4-5), handing each episode's row to a sink and calling back at checkpoints. The env must
give ``info`` keys ``depth, steps, success, failed, f_max, m_max, prev_f_max, prev_m_max,
expert_action, executed_action, reason`` and have ``task.goal_depth``/``task.k_max`` (as
:class:`mddpg.envs.gym_env.PegInHoleEnv` does).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from mddpg.exploration import StepFeedback
from mddpg.exploration.explorer import STAT_KEYS
from mddpg.runs.compose import Parts

__all__ = [
    "MetricsSink",
    "Schedule",
    "episode_seed",
    "run_episode",
    "show_progress",
    "train_loop",
    "update_round",
]

METRIC_COLUMNS = (
    "episode",
    "steps",
    "success",
    "reason",
    "return",
    "peak_force",
    "peak_moment",
    "final_depth",
    *STAT_KEYS,
    "critic_loss",
    "actor_loss",
    "updates",
    "wall_time",
)
ROBOT_COLUMNS = (*METRIC_COLUMNS, "link_latency")
"""Columns of a run on a robot: plus the episode's mean round trip of a step (s)."""


class MetricsSink(Protocol):
    """Where the loop puts one row per episode (``metrics.csv``, a list in tests, ...)."""

    def write(self, row: Mapping[str, Any]) -> None: ...


@dataclass(frozen=True)
class Schedule:
    """When to update and checkpoint; counts of episodes, updates and transitions."""

    episodes: int
    updates_every: int
    updates: int
    warmup: int
    checkpoint_every: int
    seed: int


def episode_seed(seed: int, episode: int) -> int:
    """Seed of the environment for one training episode (independent of how a run is split)."""
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


def run_episode(parts: Parts, seed: int) -> dict[str, Any]:
    """One training episode from ``env.reset(seed=seed)``; returns its metrics (no losses)."""
    env, reward, explorer, norm = parts.env, parts.reward, parts.explorer, parts.normalize
    wants_feedback = explorer.noise_rule is not None
    obs, info = env.reset(seed=seed)
    s = norm(obs)
    explorer.reset_episode()
    rewards: list[float] = []
    latencies: list[float] = []  # a robot's round trips per step (s)
    peak_f, peak_m, depth = 0.0, 0.0, info["depth"]  # peaks over the states after each step
    goal, k_max = env.task.goal_depth, env.task.k_max
    while True:
        a = explorer.act(s)
        obs, r, terminated, truncated, info = env.step(a)
        if "link_latency" in info:
            latencies.append(float(info["link_latency"]))
        if info.get("discard"):  # a robot step without a next state (a link fault): not stored
            break
        s_next = norm(obs)
        parts.replay.add(s, a, r, s_next, terminated)
        if wants_feedback:  # Eq. 12: r_t against the expert's reward estimated from step t-1
            a_e, a_bar = info["expert_action"], info["executed_action"]  # (6,) mm, deg
            dz_e = -float(a_e[2])
            r_t = reward.step_part(r, info["success"], info["steps"], k_max, info["failed"])
            r_e = float(reward.at(depth + dz_e, dz_e, info["prev_f_max"], info["prev_m_max"], goal))
            explorer.after_step(StepFeedback(a_e, a_bar, r_t, r_e))
        rewards.append(float(r))
        peak_f, peak_m, depth = (
            max(peak_f, info["f_max"]),
            max(peak_m, info["m_max"]),
            info["depth"],
        )
        s = s_next
        if terminated or truncated:
            break
    r1 = 1.0 - info["steps"] / k_max if info["success"] else 0.0
    batch = parts.agent.cfg.batch_size
    obs_batch = (
        parts.replay.sample(batch, parts.sample_rng).obs if len(parts.replay) >= batch else None
    )
    explorer.end_episode(rewards, r1, obs_batch)
    return {
        "steps": info["steps"],
        "success": bool(info["success"]),
        "reason": str(info["reason"]),
        "return": float(sum(rewards)),
        "peak_force": peak_f,
        "peak_moment": peak_m,
        "final_depth": depth,
        **explorer.stats(),
        **({"link_latency": _finite_mean(latencies)} if latencies else {}),
    }


def _finite_mean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def update_round(parts: Parts, updates: int, warmup: int) -> tuple[int, dict[str, float]]:
    """``updates`` DDPG updates on replay batches once replay holds ``max(warmup, batch)``;
    returns (count, mean losses). Non-finite losses raise ``FloatingPointError``."""
    agent = parts.agent
    if len(parts.replay) < max(warmup, agent.cfg.batch_size) or updates == 0:
        return 0, {}
    history = [
        agent.update(parts.replay.sample(agent.cfg.batch_size, parts.sample_rng))
        for _ in range(updates)
    ]
    losses = {k: float(np.mean([h[k] for h in history])) for k in history[0]}
    if not all(math.isfinite(v) for v in losses.values()):
        raise FloatingPointError(f"the losses are not finite ({losses}); lower the learning rates")
    return len(history), losses


def show_progress(progress: Any, recent: deque[dict[str, Any]]) -> None:
    """One episode more on a tqdm-like bar (None: nothing), with the success rate, mean steps
    and noise scale of the ``recent`` rows (the last one just written)."""
    if progress is None:
        return
    row = recent[-1]
    sigma = row["ou_sigma"] if not math.isnan(row["ou_sigma"]) else row["param_sigma"]
    progress.set_postfix(
        success=f"{np.mean([r['success'] for r in recent]):.0%}",
        steps=f"{np.mean([r['steps'] for r in recent]):.1f}",
        sigma=f"{sigma:.3g}",
        refresh=False,
    )
    progress.update(1)


def train_loop(
    parts: Parts,
    schedule: Schedule,
    sink: MetricsSink,
    start: int = 0,
    wall_offset: float = 0.0,
    on_checkpoint: Callable[[int, float], None] | None = None,
    progress: Any = None,
) -> float:
    """Train episodes ``start .. schedule.episodes - 1``; return the run's wall time (s).

    ``on_checkpoint(episodes_done, wall_time)`` is called every ``checkpoint_every`` episodes
    (not at the end: the caller writes the final checkpoint). ``progress`` is a tqdm-like bar
    (``update``, ``set_postfix``) or None. ``wall_offset`` is the wall time already spent by
    the run before ``start`` (a resumed run continues its clock).
    """
    recent: deque[dict[str, Any]] = deque(maxlen=100)
    began = time.perf_counter() - wall_offset
    for ep in range(start, schedule.episodes):
        row = run_episode(parts, episode_seed(schedule.seed, ep))
        n_updates, losses = 0, {}
        if (ep + 1) % schedule.updates_every == 0:
            try:
                n_updates, losses = update_round(parts, schedule.updates, schedule.warmup)
            except FloatingPointError as exc:
                raise FloatingPointError(f"episode {ep}: {exc}") from None
        row.update(
            episode=ep,
            updates=n_updates,
            wall_time=time.perf_counter() - began,
            critic_loss=losses.get("critic_loss", math.nan),
            actor_loss=losses.get("actor_loss", math.nan),
        )
        sink.write(row)
        recent.append(row)
        show_progress(progress, recent)
        done = ep + 1
        final = done == schedule.episodes
        if on_checkpoint is not None and done % schedule.checkpoint_every == 0 and not final:
            on_checkpoint(done, time.perf_counter() - began)
    return time.perf_counter() - began
