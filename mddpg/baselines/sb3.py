"""``mddpg-train-sb3``: Stable-Baselines3 TD3 or SAC on exactly what ``mddpg-train`` trains on.

The same composed config (``conf/train_sb3.yaml`` includes ``conf/train.yaml``), the same
objects and the same run folder:

* env, reward, action composition: :func:`mddpg.runs.compose.build`'s env (task, P controller
  with ``controller.mode``, reward with its failure penalty), its observations normalised by
  ``Parts.normalize``; the action is the revision ``a`` in [-b, b]^6 (SB3 rescales its
  [-1, 1] outputs to that box);
* seeds: episode ``k`` starts from ``reset(seed=episode_seed(seed, k))`` as in mddpg-train;
  SB3 (networks, noise, warm-up actions) is seeded with ``seed``;
* budget and schedule: ``train.episodes`` episodes; ``train.updates`` gradient steps after every
  ``train.updates_every`` episodes (``train_freq=(updates_every, "episode")``,
  ``gradient_steps=updates``) once replay holds ``max(train.warmup, sb3.batch_size)``
  transitions; before that SB3 acts uniformly at random (its warm-up), mddpg-train with its
  exploration;
* files: ``metrics.csv`` (:data:`mddpg.runs.loop.METRIC_COLUMNS`; the exploration columns NaN,
  the losses those SB3 logs for the round after the episode), ``curves.png``,
  ``config_summary.txt``, ``train.log``, ``.hydra/``, the final comparison with the P controller
  (``eval_*`` for ``eval.start`` and ``eval_<start>_*`` for each of ``eval.extra_starts``, the
  trained policy named ``td3`` or ``sac``) and ``sb3_model.zip`` (SB3's ``model.save``, without
  the replay).

Not resumable (``resume``, ``seeds`` > 1 and ``init_from`` are refused).
"""

from __future__ import annotations

import logging
import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mddpg.baselines.config import (
    GROUP_KEYS,
    Sb3Schema,
    TrainSb3AppSchema,
    check_sb3_config,
    critic_widths,
    without_sb3,
)
from mddpg.baselines.env import EpisodeRecorder, training_env
from mddpg.cli import hydra_app
from mddpg.runs.compose import Parts, Tables
from mddpg.runs.files import draws_figures
from mddpg.runs.loop import METRIC_COLUMNS, MetricsSink

log = logging.getLogger("mddpg.train")

__all__ = [
    "MODEL_FILE",
    "Fit",
    "final_evaluation",
    "fit",
    "main",
    "make_model",
    "rows_callback",
    "train_sb3",
]

MODEL_FILE = "sb3_model.zip"
METRICS = "metrics.csv"


def require_sb3() -> None:
    """Exit with one line when stable-baselines3 is not installed."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        raise SystemExit(
            'error: mddpg-train-sb3 needs stable-baselines3: pip install "mddpg[bench]"'
        ) from None


def make_model(sb3: Sb3Schema, tables: Tables, env: Any, seed: int) -> Any:
    """The SB3 TD3 or SAC model on ``env`` with ``sb3``'s settings and mddpg-train's schedule
    (``tables.app.train``); ``learning_starts`` makes the first round the one mddpg-train's
    ``max(warmup, batch)`` rule gives (SB3 trains once ``num_timesteps > learning_starts``)."""
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise

    t = tables.app.train
    common: dict[str, Any] = {
        "policy": "MlpPolicy",
        "env": env,
        "learning_rate": sb3.learning_rate,
        "buffer_size": sb3.buffer_size,
        "learning_starts": max(t.warmup, sb3.batch_size) - 1,
        "batch_size": sb3.batch_size,
        "tau": sb3.tau,
        "gamma": sb3.gamma,
        "train_freq": (t.updates_every, "episode"),
        "gradient_steps": t.updates,
        "policy_kwargs": {
            "net_arch": {"pi": list(sb3.actor_hidden), "qf": critic_widths(sb3, tables.app)}
        },
        "seed": seed,
        "device": "cpu",
        "verbose": 0,
    }
    if sb3.algo == "td3":
        n = env.action_space.shape[0]
        sigma = sb3.td3.action_noise
        noise = NormalActionNoise(np.zeros(n), np.full(n, sigma)) if sigma > 0 else None
        return TD3(
            **common,
            action_noise=noise,
            policy_delay=sb3.td3.policy_delay,
            target_policy_noise=sb3.td3.target_policy_noise,
            target_noise_clip=sb3.td3.target_noise_clip,
        )
    return SAC(**common, ent_coef=sb3.sac.ent_coef, target_entropy=sb3.sac.target_entropy)


def rows_callback(recorder: EpisodeRecorder, sink: MetricsSink, episodes: int, progress: Any):
    """An SB3 callback that stops after ``episodes`` episodes and writes their rows to ``sink``,
    each update round's count and mean losses on the row of the episode before it."""
    from stable_baselines3.common.callbacks import BaseCallback

    class RowsCallback(BaseCallback):
        def __init__(self) -> None:
            super().__init__(verbose=0)
            self.written = 0
            self.updates_seen = 0
            self.stop = False
            self.began = time.perf_counter()
            self.ended: list[float] = []  # s since the start, per finished episode
            self.recent: deque[dict[str, Any]] = deque(maxlen=100)

        def _on_training_start(self) -> None:
            self.began = time.perf_counter()  # wall_time counts from here, as mddpg-train's

        def _on_step(self) -> bool:
            # the step that ends the last episode is stored and its round trained; the step
            # after it (the next episode's first) is refused, so it is never stored
            if self.stop:
                return False
            while len(self.ended) < len(recorder.rows):  # wall time at each episode's end
                self.ended.append(time.perf_counter() - self.began)
            self.stop = len(recorder.rows) >= episodes
            return True

        def _on_rollout_start(self) -> None:  # after the previous round's updates
            self.flush()

        def _on_training_end(self) -> None:
            self.flush()

        def flush(self) -> None:
            rows = recorder.rows[self.written : episodes]
            if not rows:
                return
            n_updates = int(self.model._n_updates) - self.updates_seen
            self.updates_seen += n_updates
            logged = self.model.logger.name_to_value  # the last round's means (never dumped)
            found = {  # popped: a later round that logs no actor loss (TD3's delay) gives NaN
                k: float(logged.pop(f"train/{k}"))
                for k in ("critic_loss", "actor_loss")
                if n_updates and f"train/{k}" in logged
            }
            losses = {"critic_loss": math.nan, "actor_loss": math.nan, **found}
            if not all(math.isfinite(v) for v in found.values()):
                raise FloatingPointError(
                    f"episode {rows[-1]['episode']}: the losses are not finite ({losses}); "
                    "lower sb3.learning_rate"
                )
            now = time.perf_counter() - self.began
            for i, row in enumerate(rows):
                last = i == len(rows) - 1
                out = {
                    **row,
                    "updates": n_updates if last else 0,
                    "critic_loss": losses["critic_loss"] if last else math.nan,
                    "actor_loss": losses["actor_loss"] if last else math.nan,
                    "wall_time": now if last else self.ended[self.written + i],
                }
                sink.write(out)
                self.recent.append(out)
                if progress is not None:
                    progress.set_postfix(
                        success=f"{np.mean([r['success'] for r in self.recent]):.0%}",
                        steps=f"{np.mean([r['steps'] for r in self.recent]):.1f}",
                        refresh=False,
                    )
                    progress.update(1)
            self.written += len(rows)

    return RowsCallback()


@dataclass
class Fit:
    """A finished SB3 training: the model, the recorder of its episodes, the wall time (s)."""

    model: Any
    recorder: EpisodeRecorder
    seconds: float


def fit(
    sb3: Sb3Schema, tables: Tables, parts: Parts, sink: MetricsSink, progress: Any = None
) -> Fit:
    """Train SB3 on ``parts.env`` for ``train.episodes`` episodes, one row per episode to
    ``sink`` (:data:`METRIC_COLUMNS`, the exploration columns left out: NaN in metrics.csv)."""
    import torch

    app = tables.app
    torch.set_num_threads(app.train.threads)
    env = training_env(parts.env, parts.normalize, app.seed)
    model = make_model(sb3, tables, env, app.seed)
    episodes = app.train.episodes
    callback = rows_callback(env, sink, episodes, progress)
    if progress is not None and hasattr(progress, "reset"):
        progress.reset(total=episodes)  # the bar's clock starts with the training
    began = time.perf_counter()
    # SB3 counts steps: at most k_max per episode, and one more step (refused by the callback)
    model.learn(
        total_timesteps=episodes * parts.env.task.k_max + 1, callback=callback, log_interval=None
    )
    if len(env.rows) < episodes:  # a bug, not a config mistake: the callback must see them all
        raise RuntimeError(f"SB3 stopped after {len(env.rows)} of {episodes} episodes")
    return Fit(model, env, time.perf_counter() - began)


def final_evaluation(
    name: str, model: Any, parts: Parts, cfg: Mapping[str, Any], out_dir: Path
) -> dict[str, dict[str, float]]:
    """The trained policy (deterministic, named ``name``) and the P controller alone from the
    same ``eval.episodes`` start poses, for ``eval.start`` (files ``eval_*``) and each of
    ``eval.extra_starts`` (``eval_<start>_*``), as mddpg-train's final evaluation; returns the
    summaries of ``eval.start``."""
    from mddpg.runs import evaluation

    norm = parts.normalize

    def trained(obs: np.ndarray) -> np.ndarray:
        return model.predict(norm(obs), deterministic=True)[0]

    figure = draws_figures(cfg["train"], folder=out_dir)
    return evaluation.final_evaluation(parts, cfg, out_dir, policy=(name, trained), figure=figure)


def train_sb3(
    cfg: Mapping[str, Any], out_dir: Path, sources: Mapping[str, str] | None = None
) -> dict[str, dict[str, float]]:
    """Train one SB3 run of the plain composed ``conf/train_sb3.yaml`` into ``out_dir``; return
    the final evaluation's summaries per policy (``td3`` or ``sac``, and ``p_controller``)."""
    from tqdm import tqdm

    from mddpg.runs.compose import build
    from mddpg.runs.files import MetricsWriter

    require_sb3()
    sb3, tables = check_sb3_config(cfg, sources)
    out_dir.mkdir(parents=True, exist_ok=True)
    parts = build(without_sb3(cfg), sources)
    t = tables.app.train
    metrics = MetricsWriter(
        out_dir / METRICS, METRIC_COLUMNS, out_dir / "tb" if t.tensorboard else None
    )
    bar = tqdm(total=t.episodes, disable=not t.progress, unit="ep", dynamic_ncols=True)
    bar.set_description(f"train {sb3.algo}")
    try:
        done = fit(sb3, tables, parts, metrics, bar)
    finally:
        bar.close()
        metrics.close()
    log.info("trained %d episodes of %s in %.1f s", t.episodes, sb3.algo, done.seconds)
    done.model.save(out_dir / MODEL_FILE)
    if draws_figures(cfg["train"], folder=out_dir):
        from mddpg.analysis.curves import load_metrics, plot_run

        plot_run(
            load_metrics(out_dir / METRICS),
            out_dir / "curves.png",
            title=f"{out_dir.name}: {parts.env.task.name}, SB3 {sb3.algo}",
        )
    return final_evaluation(sb3.algo, done.model, parts, cfg, out_dir)


def config_summary(sb3: Sb3Schema, tables: Tables, choices: Mapping[str, str] | None = None) -> str:
    """A short description of the run, printed at start and saved as config_summary.txt."""
    choices = dict(choices or {})
    app, c = tables.app, tables.controller
    t = app.train
    algo = (
        f"td3: noise {sb3.td3.action_noise} b, policy delay {sb3.td3.policy_delay}, target"
        f" noise {sb3.td3.target_policy_noise} (clip {sb3.td3.target_noise_clip})"
        if sb3.algo == "td3"
        else f"sac: ent_coef {sb3.sac.ent_coef}, target entropy {sb3.sac.target_entropy}"
    )
    return "\n".join(
        [
            f"sb3 {sb3.algo}: task={choices.get('task', tables.task.name)}"
            f" reward={app.reward.get('kind')} seed={app.seed} (exploration: SB3's own)",
            f"rules: reward={choices.get('rules/reward@reward_rules', '?')}"
            f" controller={choices.get('rules/controller@controller', '?')}",
            f"controller: mode={c.mode} kp={list(c.kp)} f_ref={list(c.f_ref)} b={c.b}",
            f"schedule: {t.episodes} episodes, {t.updates} updates every {t.updates_every}"
            f" episode(s), batch {sb3.batch_size}, replay {sb3.buffer_size}",
            f"networks: actor {list(sb3.actor_hidden)}, critic {critic_widths(sb3, app)}, lr"
            f" {sb3.learning_rate}, tau {sb3.tau}, gamma {sb3.gamma}; {algo}",
        ]
    )


def config_sources() -> dict[str, str]:
    """Labels naming the file each part of the config came from (for error messages): the
    groups' own files, and ``conf/train_sb3.yaml`` with its overrides for the app's keys."""
    from mddpg.config import app_source
    from mddpg.train import config_sources as train_sources

    sources = train_sources("train_sb3")
    keys = [k for k in TrainSb3AppSchema.model_fields if k not in GROUP_KEYS]
    sources["app"] = app_source("train_sb3", keys)
    return sources


def check_new_sb3_job(job_cfg: Any) -> None:
    """The checks a job's composed config (no ``hydra`` node) passes before it trains; a
    sweep's guard runs them on each swept value up front (:mod:`mddpg.sweep_guard`)."""
    from mddpg.config import to_plain

    check_sb3_config(to_plain(job_cfg), config_sources())


@hydra_app("train_sb3", schema=TrainSb3AppSchema)
def main(cfg: Any) -> dict[str, Any] | None:
    """Hydra entry point of ``mddpg-train-sb3``."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.config import to_plain

    plain = to_plain(cfg)
    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    sources = config_sources()
    sb3, tables = check_sb3_config(plain, sources)  # every check before anything is printed
    require_sb3()
    summary = config_summary(sb3, tables, hc.runtime.choices)
    print(summary)
    (out_dir / "config_summary.txt").write_text(summary + "\n")
    try:
        return train_sb3(plain, out_dir, sources)
    except KeyboardInterrupt:
        raise SystemExit(
            f"interrupted; {out_dir / METRICS} has every episode written so far (SB3 runs are "
            "not resumable)"
        ) from None
    except FloatingPointError as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
