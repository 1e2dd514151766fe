"""``mddpg-train``: the loop that wires config, environment, reward, agent and exploration.

Order of one run (the paper's simulation schedule, Section V-B)::

    for every episode:
        reset from a random start pose where contact is detected
        until success, a safety stop or K_max steps:
            a   = explorer.act(s)                    # revision of the P controller, in [-b, b]
            s'  = env.step(a)                        # a_bar = a_e * a + a_e (Eq. 7) is executed
            store (s, a, r, s', terminated)          # truncation at K_max still bootstraps
            explorer.after_step(a_e, a_bar, r, r_e)  # Eqs. 11-14 (feedback kinds)
        explorer.end_episode(rewards, r1, states)    # Eqs. 15-20 (parameter-noise kinds)
        every `train.updates_every` episodes: `train.updates` DDPG updates (Eqs. 4-5)
        metrics.csv row, TensorBoard scalars, checkpoint every `train.checkpoint_every`
    deterministic evaluation: trained policy vs the P controller alone on the same start poses

``metrics.csv`` has one row per episode; ``critic_loss``/``actor_loss`` are the means over the
updates that followed that episode (NaN where none did).

Files in the run folder: ``metrics.csv``, ``curves.png``, ``checkpoint.pt``, ``config_summary.txt``,
``eval_*`` (episodes, summary, force traces), ``tb/`` (TensorBoard), Hydra's ``.hydra/``.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import torch
from omegaconf import DictConfig

from mddpg.agent import DDPG, BoundsNormalizer, DDPGConfig, NetworkConfig, ReplayBuffer
from mddpg.agent.networks import folded_policy
from mddpg.config import CONF_DIR, group_source, register_resolvers, to_plain
from mddpg.control import load_controller
from mddpg.envs import load_task
from mddpg.evaluate import evaluate_policies, format_summary, write_results, zero_policy
from mddpg.exploration import StepFeedback, make_exploration
from mddpg.exploration.explorer import STAT_KEYS
from mddpg.fuzzy import load_rule_system
from mddpg.registration import make_env
from mddpg.rewards import make_reward

log = logging.getLogger("mddpg.train")

CHECKPOINT = "checkpoint.pt"
METRICS = "metrics.csv"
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
# keys of the composed config that a resumed run may change
RESUMABLE = (
    "train.episodes",
    "train.progress",
    "train.tensorboard",
    "train.checkpoint_every",
    "eval",
    "resume",
)


class TrainConfigError(ValueError):
    """A wrong value in the training config (names the key and what is allowed)."""


@dataclass
class Parts:
    """Everything the loop uses, built from one composed config."""

    env: Any
    reward: Any
    agent: DDPG
    replay: ReplayBuffer
    explorer: Any
    normalize: BoundsNormalizer
    sample_rng: np.random.Generator


def episode_seed(seed: int, episode: int) -> int:
    """Seed of the environment for one training episode (independent of how a run is split)."""
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def check_config(cfg: Mapping[str, Any]) -> None:
    """Fail early with the key and what is allowed; Hydra already rejects unknown keys."""
    t, a = cfg["train"], cfg["agent"]
    positive_ints = {
        "train.episodes": t["episodes"],
        "train.updates_every": t["updates_every"],
        "train.checkpoint_every": t["checkpoint_every"],
        "agent.batch_size": a["batch_size"],
        "agent.replay_size": a["replay_size"],
        "agent.critic_state_width": a["critic_state_width"],
        "agent.critic_action_width": a["critic_action_width"],
        "eval.episodes": cfg["eval"]["episodes"],
        "train.threads": t["threads"],
    }
    for key, value in positive_ints.items():
        if not _is_int(value) or value < 1:
            raise TrainConfigError(f"{key}: expected a whole number >= 1, found {value!r}")
    for key, value in (("seed", cfg["seed"]), ("eval.seed", cfg["eval"]["seed"])):
        if not _is_int(value):
            raise TrainConfigError(f"{key}: expected a whole number, found {value!r}")
    for key, value in (
        ("agent.batch_norm", a["batch_norm"]),
        ("train.progress", t["progress"]),
        ("train.tensorboard", t["tensorboard"]),
    ):
        if not isinstance(value, bool):
            raise TrainConfigError(f"{key}: expected true or false, found {value!r}")
    for key in ("actor_hidden", "critic_hidden"):
        widths = a[key]
        if not isinstance(widths, (list, tuple)) or not all(_is_int(w) and w >= 1 for w in widths):
            raise TrainConfigError(
                f"agent.{key}: expected a list of layer widths >= 1, found {widths!r}"
            )
    l2 = a["critic_l2"]
    if isinstance(l2, bool) or not isinstance(l2, (int, float)) or l2 < 0:
        raise TrainConfigError(f"agent.critic_l2: expected a number >= 0, found {l2!r}")
    needed = max(a["batch_size"], t["warmup"]) if _is_int(t["warmup"]) else a["batch_size"]
    if needed > a["replay_size"]:
        raise TrainConfigError(
            f"agent.replay_size={a['replay_size']} can never hold the "
            f"{needed} transitions that agent.batch_size / train.warmup need "
            "before the first update"
        )
    for key in ("updates", "warmup"):
        value = t[key]
        if not _is_int(value) or value < 0:
            raise TrainConfigError(f"train.{key}: expected a whole number >= 0, found {value!r}")
    for key in ("actor_lr", "critic_lr", "tau", "gamma"):
        value = a[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 1:
            raise TrainConfigError(f"agent.{key}: expected a number in (0, 1], found {value!r}")
    if cfg["eval"]["start"] not in ("random", "robustness"):
        raise TrainConfigError(
            f"eval.start: expected random or robustness, found {cfg['eval']['start']!r}"
        )


def build(cfg: Mapping[str, Any], sources: Mapping[str, str] | None = None) -> Parts:
    """Build the environment, reward, agent, replay and explorer from a plain composed config.

    ``sources`` label the config groups in error messages (e.g. ``{"task": "task/dual_peg.yaml"}``).
    """
    sources = dict(sources or {})
    check_config(cfg)
    seed = int(cfg["seed"])
    task = load_task(cfg["task"], source=sources.get("task", "task"))
    controller = load_controller(cfg["controller"], source=sources.get("controller"))
    table = None
    if cfg["reward"].get("kind") == "fuzzy":
        table = load_rule_system(cfg["reward_rules"], name=sources.get("reward_rules"))
    reward = make_reward(cfg["reward"], table=table)
    env = make_env(task=task, controller=controller, reward_fn=reward)
    a = cfg["agent"]
    net = NetworkConfig(
        obs_dim=12,
        act_dim=6,
        action_bound=controller.b,
        actor_hidden=tuple(a["actor_hidden"]),
        critic_state_width=int(a["critic_state_width"]),
        critic_action_width=int(a["critic_action_width"]),
        critic_hidden=tuple(a["critic_hidden"]),
        batch_norm=bool(a["batch_norm"]),
    )
    agent = DDPG(
        DDPGConfig(
            net=net,
            batch_size=int(a["batch_size"]),
            actor_lr=float(a["actor_lr"]),
            critic_lr=float(a["critic_lr"]),
            tau=float(a["tau"]),
            gamma=float(a["gamma"]),
            buffer_size=int(a["replay_size"]),
            critic_l2=float(a["critic_l2"]),
            num_threads=int(cfg["train"]["threads"]),
        ),
        seed=seed,
    )
    replay = ReplayBuffer(obs_dim=12, act_dim=6, capacity=int(a["replay_size"]))
    rngs = np.random.SeedSequence([seed, 7]).spawn(2)
    explorer = make_exploration(
        cfg["exploration"]["kind"],
        cfg["exploration_rules"],
        actor=agent.actor,
        action_bound=controller.b,
        gamma=float(a["gamma"]),
        rng=np.random.default_rng(rngs[0]),
        snapshot=folded_policy,
    )
    normalize = BoundsNormalizer(np.asarray(task.obs_low), np.asarray(task.obs_high))
    return Parts(env, reward, agent, replay, explorer, normalize, np.random.default_rng(rngs[1]))


# ---------------------------------------------------------------------- checkpoints
def save_checkpoint(path: Path, parts: Parts, episode: int, cfg: Mapping[str, Any]) -> None:
    """Write everything needed to continue after ``episode`` episodes, atomically."""
    state = {
        "format": 1,
        "episode": episode,
        "config": cfg,
        "agent": parts.agent.state_dict(),
        "replay": parts.replay.state_dict(),
        "explorer": parts.explorer.state_dict(),
        "sample_rng": parts.sample_rng.bit_generator.state,
    }
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint written by :func:`save_checkpoint`."""
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    return torch.load(path, map_location="cpu", weights_only=False)


def restore(parts: Parts, state: Mapping[str, Any]) -> int:
    """Load a checkpoint's state into freshly built parts; return its episode counter."""
    parts.agent.load_state_dict(state["agent"])
    parts.replay.load_state_dict(state["replay"])
    parts.explorer.load_state_dict(state["explorer"])
    parts.sample_rng.bit_generator.state = state["sample_rng"]
    return int(state["episode"])


def resumed_config(
    saved: Mapping[str, Any], current: Mapping[str, Any], given: Sequence[str]
) -> dict[str, Any]:
    """The saved run's config, with the :data:`RESUMABLE` keys taken from ``current``.

    ``given`` are the keys the user set for the resumed command (its command-line overrides, e.g.
    ``["resume", "train.episodes"]``): any of them outside :data:`RESUMABLE` is an error naming
    it, since a resumed run must be the same run. Everything else comes from the run itself, so
    the original overrides need not be repeated.
    """

    def resumable(key: str) -> bool:
        return any(key == r or key.startswith(r + ".") for r in RESUMABLE)

    fixed = [k for k in given if not resumable(k)]
    if fixed:
        raise TrainConfigError(
            f"resume: {', '.join(fixed)} cannot change when a run is resumed (it keeps the "
            f"settings it was trained with); a resumed run may change only "
            f"{', '.join(RESUMABLE)}"
        )
    merged = dict(saved)
    merged["train"] = dict(saved["train"])
    for key in ("episodes", "progress", "tensorboard", "checkpoint_every"):
        merged["train"][key] = current["train"][key]
    merged["eval"] = dict(current["eval"])
    merged["resume"] = current.get("resume")
    return merged


# ---------------------------------------------------------------------- metrics
class MetricsWriter:
    """Appends one row per episode to ``metrics.csv`` and, optionally, TensorBoard."""

    def __init__(self, path: Path, tensorboard_dir: Path | None, keep_episodes: int | None):
        self.path = path
        if keep_episodes is not None and path.is_file():  # resume: drop rows past the checkpoint
            with path.open() as fh:
                every = list(csv.DictReader(fh))
            rows = [r for r in every if int(r["episode"]) < keep_episodes]
            if len(rows) < len(every):  # episodes after the checkpoint are run again
                print(
                    f"{path}: {len(every) - len(rows)} episode row(s) after the checkpoint "
                    f"(episode {keep_episodes}) are dropped and will be trained again"
                )
            self._rewrite(rows)
        elif path.exists():
            raise FileExistsError(f"{path} exists; refusing to overwrite a run (use resume=)")
        else:
            self._rewrite([])
        self.fh = path.open("a", newline="")
        self.writer = csv.DictWriter(self.fh, fieldnames=METRIC_COLUMNS)
        self.tb = None
        if tensorboard_dir is not None:
            try:
                from torch.utils.tensorboard import SummaryWriter

                self.tb = SummaryWriter(str(tensorboard_dir))
            except ImportError:
                log.info("tensorboard is not installed: no TensorBoard logs (metrics.csv only)")

    def _rewrite(self, rows: list[dict]) -> None:
        with self.path.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=METRIC_COLUMNS)
            w.writeheader()
            w.writerows(rows)

    def write(self, row: Mapping[str, Any]) -> None:
        self.writer.writerow({k: _fmt(row.get(k, math.nan)) for k in METRIC_COLUMNS})
        self.fh.flush()
        if self.tb is not None:
            ep = int(row["episode"])
            for k in METRIC_COLUMNS[1:]:
                v = row.get(k)
                numeric = isinstance(v, (int, float, bool, np.floating)) and k != "wall_time"
                if numeric and not math.isnan(float(v)):
                    self.tb.add_scalar(f"train/{k}", float(v), ep)

    def close(self) -> None:
        self.fh.close()
        if self.tb is not None:
            self.tb.close()


def _fmt(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.7g}"
    return v


# ---------------------------------------------------------------------- the loop
def run_episode(parts: Parts, seed: int, wants_feedback: bool) -> dict[str, Any]:
    """One training episode; returns its metrics (without losses)."""
    env, reward, explorer, norm = parts.env, parts.reward, parts.explorer, parts.normalize
    obs, info = env.reset(seed=seed)
    s = norm(obs)
    explorer.reset_episode()
    rewards: list[float] = []
    peak_f, peak_m, depth = 0.0, 0.0, info["depth"]  # peaks over the states after each step
    goal, k_max = env.task.goal_depth, env.task.k_max
    while True:
        a = explorer.act(s)
        obs, r, terminated, truncated, info = env.step(a)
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
        "reason": info["reason"],
        "return": float(sum(rewards)),
        "peak_force": peak_f,
        "peak_moment": peak_m,
        "final_depth": depth,
        **explorer.stats(),
    }


def train(
    cfg: Mapping[str, Any],
    out_dir: Path,
    sources: Mapping[str, str] | None = None,
    resume_state: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train one run into ``out_dir``; return the final evaluation summaries.

    ``cfg`` is the plain composed config (see ``conf/train.yaml``); ``resume_state`` a
    checkpoint of the same run to continue from.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    parts = build(cfg, sources)
    start = restore(parts, resume_state) if resume_state is not None else 0
    t = cfg["train"]
    episodes = int(t["episodes"])
    if start > episodes:
        raise TrainConfigError(f"train.episodes={episodes}, but the run already has {start}")
    tb_dir = out_dir / "tb" if t["tensorboard"] else None
    metrics = MetricsWriter(out_dir / METRICS, tb_dir, start if resume_state is not None else None)
    wants_feedback = parts.explorer.noise_rule is not None
    recent = deque(maxlen=100)
    from tqdm import tqdm

    bar = tqdm(
        total=episodes,
        initial=start,
        disable=not t["progress"],
        unit="ep",
        dynamic_ncols=True,
        desc="train",
    )
    began = time.perf_counter()
    try:
        for ep in range(start, episodes):
            row = run_episode(parts, episode_seed(int(cfg["seed"]), ep), wants_feedback)
            n_updates, losses = 0, {}
            if (ep + 1) % int(t["updates_every"]) == 0 and len(parts.replay) >= max(
                int(t["warmup"]), parts.agent.cfg.batch_size
            ):
                history = [
                    parts.agent.update(
                        parts.replay.sample(parts.agent.cfg.batch_size, parts.sample_rng)
                    )
                    for _ in range(int(t["updates"]))
                ]
                n_updates = len(history)
                losses = (
                    {k: float(np.mean([h[k] for h in history])) for k in history[0]}
                    if history
                    else {}
                )
                if history and not (
                    math.isfinite(losses["critic_loss"]) and math.isfinite(losses["actor_loss"])
                ):
                    raise FloatingPointError(
                        f"episode {ep}: the losses are not finite "
                        f"({losses}); lower the learning rates"
                    )
            row.update(
                episode=ep,
                updates=n_updates,
                wall_time=time.perf_counter() - began,
                critic_loss=losses.get("critic_loss", math.nan),
                actor_loss=losses.get("actor_loss", math.nan),
            )
            metrics.write(row)
            recent.append(row)
            sigma = row["ou_sigma"] if not math.isnan(row["ou_sigma"]) else row["param_sigma"]
            bar.set_postfix(
                success=f"{np.mean([r['success'] for r in recent]):.0%}",
                steps=f"{np.mean([r['steps'] for r in recent]):.1f}",
                sigma=f"{sigma:.3g}",
                refresh=False,
            )
            bar.update(1)
            if (ep + 1) % int(t["checkpoint_every"]) == 0 and ep + 1 < episodes:
                save_checkpoint(out_dir / CHECKPOINT, parts, ep + 1, cfg)
        save_checkpoint(out_dir / CHECKPOINT, parts, episodes, cfg)
    finally:
        bar.close()
        metrics.close()
    log.info("trained %d episodes in %.1f s", episodes - start, time.perf_counter() - began)
    from mddpg.analysis.curves import load_metrics, plot_run

    plot_run(load_metrics(out_dir / METRICS), out_dir / "curves.png", title=str(out_dir))
    return final_evaluation(parts, cfg, out_dir)


def final_evaluation(
    parts: Parts, cfg: Mapping[str, Any], out_dir: Path, prefix: str = "eval"
) -> dict[str, Any]:
    """Trained policy (no noise) vs the P controller alone, on the same start poses."""
    ev = cfg["eval"]
    agent, norm = parts.agent, parts.normalize

    def policy(obs: np.ndarray) -> np.ndarray:
        return agent.act(norm(obs))

    results = evaluate_policies(
        parts.env,
        {"mddpg": policy, "p_controller": zero_policy},
        int(ev["episodes"]),
        int(ev["seed"]),
        ev["start"],
    )
    write_results(out_dir, results, prefix=prefix)
    text = format_summary(results, f"evaluation: {ev['episodes']} episodes, start={ev['start']}")
    (out_dir / f"{prefix}_summary.txt").write_text(text + "\n")
    print(text)
    from mddpg.evaluate import summarise

    return {name: summarise(traces) for name, traces in results.items()}


def config_sources() -> dict[str, str]:
    """Labels naming the file each config group came from (for error messages)."""
    return {
        "task": group_source("task"),
        "controller": group_source("rules/controller", "controller"),
        "reward_rules": group_source("rules/reward", "reward_rules"),
        "exploration_rules": group_source("rules/exploration", "exploration_rules"),
    }


def config_summary(cfg: Mapping[str, Any]) -> str:
    """A short description of the run, printed at start and saved as config_summary.txt."""
    from hydra.core.hydra_config import HydraConfig

    choices = HydraConfig.get().runtime.choices if HydraConfig.initialized() else {}
    t, a = cfg["train"], cfg["agent"]
    lines = [
        f"task={choices.get('task', cfg['task'].get('name'))} reward={cfg['reward']['kind']}"
        f" exploration={cfg['exploration']['kind']} seed={cfg['seed']}",
        f"rules: reward={choices.get('rules/reward@reward_rules', '?')}"
        f" controller={choices.get('rules/controller@controller', '?')}"
        f" exploration={choices.get('rules/exploration@exploration_rules', '?')}",
        f"controller: kp={list(cfg['controller']['kp'].values())}"
        f" f_ref={list(cfg['controller']['f_ref'].values())} b={cfg['controller']['b']}",
        f"schedule: {t['episodes']} episodes, {t['updates']} updates every {t['updates_every']}"
        f" episode(s), batch {a['batch_size']}, replay {a['replay_size']}",
        f"agent: actor {list(a['actor_hidden'])}, critic state {a['critic_state_width']} +"
        f" action {a['critic_action_width']} -> {list(a['critic_hidden'])}, lr"
        f" {a['actor_lr']}/{a['critic_lr']}, tau {a['tau']}, gamma {a['gamma']}",
    ]
    return "\n".join(lines)


register_resolvers()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="train")
def main(cfg: DictConfig) -> dict[str, Any] | None:
    """Hydra entry point of ``mddpg-train``."""
    from hydra.core.hydra_config import HydraConfig

    plain = to_plain(cfg)
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    resume_state = None
    try:
        if plain.get("resume"):
            run_dir = Path(plain["resume"])
            resume_state = load_checkpoint(run_dir / CHECKPOINT)
            given = [o.lstrip("+~").split("=", 1)[0] for o in HydraConfig.get().overrides.task]
            plain = resumed_config(resume_state["config"], plain, given)
            print(
                f"resuming {run_dir} at episode {resume_state['episode']}"
                f" (this command's config and log: {out_dir})"
            )
            out_dir = run_dir
        summary = config_summary(plain)
        print(summary)
        (out_dir / "config_summary.txt").write_text(summary + "\n")
        return train(plain, out_dir, config_sources(), resume_state)
    except KeyboardInterrupt:
        state = out_dir / CHECKPOINT
        done = load_checkpoint(state)["episode"] if state.is_file() else 0
        raise SystemExit(
            f"interrupted; {out_dir / METRICS} has every finished episode, and "
            f"resume={out_dir} continues from the checkpoint at episode {done}"
        ) from None
    except (ValueError, FileNotFoundError, FileExistsError, FloatingPointError) as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
