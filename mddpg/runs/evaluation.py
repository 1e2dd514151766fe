"""Deterministic tests of policies on the same start poses (the paper's 50-test protocol).

A *policy* maps a raw observation ``[P, O, F, M]`` (12,) to the revision ``a`` in [-b, b]^6; the
zero policy is the P force controller alone ("the agent before training equals the P controller").
Every policy in a comparison runs episode ``i`` from ``reset(seed=seed + i)``, so all see the same
start pose and the same noise draws. No Hydra here: :mod:`mddpg.evaluate` is the app.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]

SUMMARY_KEYS = (
    "success_rate",
    "mean_steps",
    "mean_return",
    "mean_force",
    "peak_force",
    "mean_moment",
    "peak_moment",
)


@dataclass
class EpisodeTrace:
    """One test episode: arrays of ``steps + 1`` rows (start state, then after each step)."""

    seed: int
    success: bool
    reason: str
    steps: int
    ret: float
    depth: np.ndarray = field(repr=False)  # (T,) mm
    force: np.ndarray = field(repr=False)  # (T, 3) N
    moment: np.ndarray = field(repr=False)  # (T, 3) Nm

    @property
    def f_max(self) -> np.ndarray:
        """(T + 1,) max |F| per state, N."""
        return np.abs(self.force).max(axis=1) if len(self.force) else np.zeros(0)

    @property
    def m_max(self) -> np.ndarray:
        """(T + 1,) max |M| per state, Nm."""
        return np.abs(self.moment).max(axis=1) if len(self.moment) else np.zeros(0)


def zero_policy(obs: np.ndarray) -> np.ndarray:
    """The P controller alone: no revision."""
    return np.zeros(6, dtype=np.float32)


def run_test_episode(
    env: Any, policy: Policy, seed: int, start: str | None = None, pose: Any = None
) -> EpisodeTrace:
    """Run one episode of ``policy`` from ``env.reset(seed=seed)`` until it ends.

    ``start`` overrides the task's start condition, ``pose`` gives an exact start pose. The
    trace's arrays have ``steps + 1`` rows: the start state, then the state after each step.
    """
    options: dict[str, Any] = {}
    if start:
        options["start"] = start
    if pose is not None:
        options["pose"] = list(pose)
    obs, info = env.reset(seed=seed, options=options or None)
    depth, force, moment, ret = [info["depth"]], [obs[6:9]], [obs[9:12]], 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ret += float(reward)
        depth.append(info["depth"])
        force.append(obs[6:9])
        moment.append(obs[9:12])
        if terminated or truncated:
            break
    return EpisodeTrace(
        seed=seed,
        success=bool(info["success"]),
        reason=str(info["reason"]),
        steps=int(info["steps"]),
        ret=ret,
        depth=np.array(depth),
        force=np.array(force),
        moment=np.array(moment),
    )


def evaluate_policies(
    env: Any,
    policies: Mapping[str, Policy],
    episodes: int,
    seed: int,
    start: str | None = None,
    pose: Any = None,
) -> dict[str, list[EpisodeTrace]]:
    """Each policy on the same ``episodes`` start poses (seeds ``seed .. seed + episodes - 1``)."""
    return {
        name: [run_test_episode(env, pol, seed + i, start, pose) for i in range(episodes)]
        for name, pol in policies.items()
    }


def summarise(traces: list[EpisodeTrace]) -> dict[str, float]:
    """Success rate, mean steps and return, mean and peak of max |F| and max |M| over the states
    after each step of all episodes (the start states, the same for every policy, left out)."""
    f = np.concatenate([t.f_max[1:] for t in traces]) if traces else np.zeros(0)
    m = np.concatenate([t.m_max[1:] for t in traces]) if traces else np.zeros(0)
    nan = math.nan
    return {
        "success_rate": float(np.mean([t.success for t in traces])) if traces else nan,
        "mean_steps": float(np.mean([t.steps for t in traces])) if traces else nan,
        "mean_return": float(np.mean([t.ret for t in traces])) if traces else nan,
        "mean_force": float(f.mean()) if f.size else nan,
        "peak_force": float(f.max()) if f.size else nan,
        "mean_moment": float(m.mean()) if m.size else nan,
        "peak_moment": float(m.max()) if m.size else nan,
    }


def format_summary(results: Mapping[str, list[EpisodeTrace]], title: str) -> str:
    """A side-by-side table of :func:`summarise` for every policy."""
    names = list(results)
    rows = [title, f"{'':16}" + "".join(f"{n:>16}" for n in names)]
    sums = {n: summarise(results[n]) for n in names}
    for key in SUMMARY_KEYS:
        rows.append(f"{key:16}" + "".join(f"{sums[n][key]:16.4g}" for n in names))
    return "\n".join(rows)


def write_results(
    out_dir: Path,
    results: Mapping[str, list[EpisodeTrace]],
    prefix: str = "eval",
    plot: Mapping[str, Any] | None = None,
    figure: bool = True,
) -> list[Path]:
    """``<prefix>_episodes.csv`` (one row per policy and episode), ``<prefix>_summary.csv``
    and, with ``figure``, ``<prefix>_forces.png`` (the first episode's traces of every policy,
    like Figs. 11-12; ``plot`` are keyword arguments of
    :func:`mddpg.analysis.traces.plot_traces`)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    episodes = out_dir / f"{prefix}_episodes.csv"
    with episodes.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "policy",
                "episode",
                "seed",
                "success",
                "reason",
                "steps",
                "return",
                "peak_force",
                "peak_moment",
                "final_depth",
            ]
        )
        for name, traces in results.items():
            for i, t in enumerate(traces):
                w.writerow(
                    [
                        name,
                        i,
                        t.seed,
                        int(t.success),
                        t.reason,
                        t.steps,
                        f"{t.ret:.6g}",
                        f"{t.f_max[1:].max(initial=0):.6g}",
                        f"{t.m_max[1:].max(initial=0):.6g}",
                        f"{t.depth[-1] if len(t.depth) else math.nan:.6g}",
                    ]
                )
    summary = out_dir / f"{prefix}_summary.csv"
    with summary.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["policy", *SUMMARY_KEYS])
        for name, traces in results.items():
            s = summarise(traces)
            w.writerow([name, *(f"{s[k]:.6g}" for k in SUMMARY_KEYS)])
    if not figure:
        return [episodes, summary]
    png = out_dir / f"{prefix}_forces.png"
    from mddpg.analysis.traces import plot_traces

    first = {name: traces[0] for name, traces in results.items() if traces}
    plot_traces(first, png, **dict(plot or {}))
    return [episodes, summary, png]


def p_controller_env(env: Any) -> Any:
    """``env`` itself where its zero action is the P controller alone (Eq. 7 and the residual
    mode); for a ``direct`` action map, the same task and reward with the P controller's map."""
    amap = env.action_map
    if getattr(amap, "mode", "multiplicative") != "direct":
        return env
    return env.with_action_map(amap.p_controller())


def p_cache_key(start: str, episodes: int, seed: int, pose: Any = None) -> tuple:
    """The key of a P controller's test episodes in a ``p_cache``."""
    return (start, int(episodes), int(seed), None if pose is None else tuple(pose))


def compare_with_p_controller(
    parts: Any,
    episodes: int,
    seed: int,
    start: str,
    out_dir: Path,
    prefix: str = "eval",
    run_name: str = "",
    pose: Any = None,
    policy: tuple[str, Callable[[np.ndarray], np.ndarray]] | None = None,
    figure: bool = True,
    p_cache: dict[tuple, list[EpisodeTrace]] | None = None,
    traces: list[EpisodeTrace] | None = None,
) -> dict[str, dict[str, float]]:
    """The trained policy (deterministic, on normalised observations) and the P controller
    alone (the zero revision) from the same start poses (``start`` a start mode; ``exact`` with
    ``pose``); writes :func:`write_results` files (the PNG with ``figure``) and
    ``<prefix>_summary.txt``, prints the table, returns :func:`summarise` per policy.
    ``policy``: ``(name, act(raw obs) -> action)`` of another learner (e.g. ``("td3", ...)``);
    default ``("mddpg", parts.agent on the normalised observation)``.

    ``p_cache``: the P controller's traces by ``(start, episodes, seed, pose)``, reused when
    present and stored when not. Pass one dict only for runs whose task, controller and reward
    are equal (the seeds of a parallel run): the P controller's episodes depend on nothing else.
    ``traces``: the policy's episodes, already run (:mod:`mddpg.runs.batched_eval`).
    """
    agent, norm, task = parts.agent, parts.normalize, parts.env.task

    def trained(obs: np.ndarray) -> np.ndarray:
        return agent.act(norm(obs))

    name, act = policy or ("mddpg", trained)
    if traces is None:
        results = evaluate_policies(parts.env, {name: act}, episodes, seed, start, pose)
    else:
        results = {name: traces}
    key = p_cache_key(start, episodes, seed, pose)
    if p_cache is not None and key in p_cache:
        results["p_controller"] = p_cache[key]
    else:
        p_env = p_controller_env(parts.env)
        results.update(
            evaluate_policies(p_env, {"p_controller": zero_policy}, episodes, seed, start, pose)
        )
        if p_cache is not None:
            p_cache[key] = results["p_controller"]
    title = f"{run_name or out_dir.name}: {task.name}, start={start}"
    plot = {
        "goal_depth": task.goal_depth,
        "max_force": task.max_force,
        "max_moment": task.max_moment,
        "title": title,
    }
    write_results(out_dir, results, prefix=prefix, plot=plot, figure=figure)
    text = format_summary(results, f"evaluation: {episodes} episodes, start={start}")
    (out_dir / f"{prefix}_summary.txt").write_text(text + "\n")
    print(text)
    return {name: summarise(traces) for name, traces in results.items()}


def final_evaluation(
    parts: Any,
    cfg: Mapping[str, Any],
    out_dir: Path,
    run_name: str = "",
    policy: tuple[str, Callable[[np.ndarray], np.ndarray]] | None = None,
    figure: bool = True,
    p_cache: dict[tuple, list[EpisodeTrace]] | None = None,
    traces: Mapping[str, list[EpisodeTrace]] | None = None,
):
    """The end of a training run: :func:`compare_with_p_controller` from ``eval.start``
    (files ``eval_*``) and from each of ``eval.extra_starts`` (files ``eval_<start>_*``), the
    same ``eval.episodes`` and ``eval.seed``. Returns the summaries of ``eval.start``; those of
    the extra starts are in their files. ``figure`` and ``p_cache`` as there; ``traces``: the
    policy's episodes by start, already run."""
    ev = cfg["eval"]
    done = traces or {}
    out = compare_with_p_controller(
        parts, ev["episodes"], ev["seed"], ev["start"], out_dir, "eval", run_name, ev.get("pose"),
        policy, figure, p_cache, done.get(ev["start"]),
    )  # fmt: skip
    for start in eval_starts(cfg)[1:]:
        compare_with_p_controller(
            parts, ev["episodes"], ev["seed"], start, out_dir, f"eval_{start}", run_name,
            policy=policy, figure=figure, p_cache=p_cache, traces=done.get(start),
        )  # fmt: skip
    return out


def eval_starts(cfg: Mapping[str, Any]) -> list[str]:
    """``eval.start``, then each of ``eval.extra_starts``: the final evaluation's starts."""
    ev = cfg["eval"]
    return [ev["start"], *(ev.get("extra_starts") or ())]
