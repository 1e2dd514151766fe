"""``mddpg-train``: compose the config, check it, train, write the run's files, evaluate.

The roles are split: :mod:`mddpg.runs.compose` turns the config into parts (the only place that
reads the config tree), :mod:`mddpg.runs.loop` runs episodes and updates over any env,
:mod:`mddpg.runs.files` writes ``metrics.csv`` and checkpoints atomically and holds the resume
rules, :mod:`mddpg.runs.evaluation` compares the trained policy with the P controller.

Files in the run folder: ``metrics.csv``, ``curves.png``, ``checkpoint.pt``, ``config_summary.txt``,
``eval_*`` (episodes, summary, force traces), ``train.log``, ``tb/`` (TensorBoard, when
installed), Hydra's ``.hydra/`` (a resumed run adds ``.hydra/resume_<time>/``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mddpg.cli import hydra_app
from mddpg.fuzzy.errors import RuleEvaluationError
from mddpg.runs.compose import (
    Tables,
    TrainAppSchema,
    build,
    check_command_line_resume,
    check_config,
    check_seed_count,
    unreachable_goal,
)
from mddpg.runs.files import (
    CHECKPOINT,
    METRICS,
    MetricsWriter,
    ResumeError,
    checkpoint_state,
    draws_figures,
    load_checkpoint,
    restore,
    resumed_config,
    run_folder,
    save_checkpoint,
)
from mddpg.runs.loop import METRIC_COLUMNS, Schedule, train_loop
from mddpg.runs.memory import keep_freed_memory
from mddpg.schema import ConfigError, validate

log = logging.getLogger("mddpg.train")

__all__ = ["CHECKPOINT", "METRICS", "METRIC_COLUMNS", "main", "restore", "train"]


def train(
    cfg: Mapping[str, Any],
    out_dir: Path,
    sources: Mapping[str, str] | None = None,
    resume_state: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train one run into ``out_dir``; return the final evaluation summaries per policy.

    ``cfg`` is the plain composed config (see ``conf/train.yaml``); ``resume_state`` a
    checkpoint of the same run to continue from.
    """
    from tqdm import tqdm

    out_dir.mkdir(parents=True, exist_ok=True)
    keep_freed_memory()  # as a parallel run does (no number changes)
    asynchronous = bool(cfg["train"].get("async_updates"))
    from mddpg.robot.config import env_factory

    robot_env = env_factory(cfg, (sources or {}).get("app", "train config"))
    parts = build(cfg, sources, acting_copy=asynchronous, env=robot_env)
    start = restore(parts, resume_state) if resume_state is not None else 0
    if resume_state is None and cfg.get("init_from"):
        from mddpg.runs.transfer import check_transfer, init_from_run

        source = (sources or {}).get("app", "train config")
        init_from_run(parts, check_transfer(cfg, source), bool(cfg.get("init_replay")))
    wall = float(resume_state.get("wall_time", 0.0)) if resume_state is not None else 0.0
    t = cfg["train"]
    schedule = Schedule(
        episodes=int(t["episodes"]),
        updates_every=int(t["updates_every"]),
        updates=int(t["updates"]),
        warmup=int(t["warmup"]),
        checkpoint_every=int(t["checkpoint_every"]),
        seed=int(cfg["seed"]),
    )
    if start > schedule.episodes:
        raise ResumeError(
            "resume",
            "train.episodes",
            f"found {schedule.episodes}, but the run already has {start} episodes; allowed: "
            f"a number >= {start}",
        )
    from mddpg.runs.loop import ROBOT_COLUMNS

    metrics = MetricsWriter(
        out_dir / METRICS,
        METRIC_COLUMNS if robot_env is None else ROBOT_COLUMNS,
        out_dir / "tb" if t["tensorboard"] else None,
        keep_episodes=start if resume_state is not None else None,
    )
    bar = tqdm(
        total=schedule.episodes,
        initial=start,
        disable=not t["progress"],
        unit="ep",
        dynamic_ncols=True,
        desc="train",
    )

    def checkpoint(done: int, wall_time: float) -> None:
        save_checkpoint(out_dir / CHECKPOINT, checkpoint_state(parts, done, cfg, wall_time))

    began = time.perf_counter()
    try:
        if asynchronous:
            from mddpg.runs.async_loop import train_loop_async

            wall = train_loop_async(parts, schedule, metrics, start, wall, checkpoint, bar)
        else:
            wall = train_loop(parts, schedule, metrics, start, wall, checkpoint, bar)
        checkpoint(schedule.episodes, wall)
    finally:
        bar.close()
        metrics.close()
    log.info(
        "trained %d episodes in %.1f s", schedule.episodes - start, time.perf_counter() - began
    )
    figures = draws_figures(t, folder=out_dir)
    if figures:
        from mddpg.analysis.curves import load_metrics, plot_run

        plot_run(
            load_metrics(out_dir / METRICS),
            out_dir / "curves.png",
            title=f"{out_dir.name}: {parts.env.task.name}",
        )
    from mddpg.runs.evaluation import final_evaluation

    return final_evaluation(parts, cfg, out_dir, figure=figures)


def check_not_a_sweep(hc: Any) -> None:
    """Without ``-m``, a config that sweeps (an ``exp=`` of the paper's figures, or
    ``hydra.sweeper.params`` given) would train the defaults once, quietly: one ConfigError."""
    from hydra.types import RunMode

    params = dict(hc.sweeper.get("params") or {})
    if hc.mode != RunMode.MULTIRUN and params:
        exp = hc.runtime.choices.get("exp")
        what = f"exp={exp}" if exp not in (None, "null") else "hydra.sweeper.params"
        swept = "; ".join(f"{k}: {v}" for k, v in params.items())
        raise ConfigError(
            "command line",
            what,
            f"a sweep ({swept}) given without -m; allowed: mddpg-train -m {what} ... (every "
            "job of the sweep), or one job: one value of each swept key instead",
        )


# the composed config's node each error source of config_sources() labels ("": full keys)
_NODES = {"app": "", "robot": "", "task": "task", "reward": "reward", "exploration": "exploration",
          "controller": "controller", "reward_rules": "reward_rules",
          "exploration_rules": "exploration_rules"}  # fmt: skip


def blamed_on_setter(exc: ConfigError, sources: Mapping[str, str]) -> ConfigError:
    """``exc`` naming the chosen ``exp=`` / ``variant=`` file when that file set the wrong value
    (not the task or table file whose key it is, which holds another value); ``exc`` itself
    when the command line set it or no such file did."""
    from mddpg.config import (
        command_overrides,
        override_key,
        setter_of,
        stray_global_of,
        unpackaged_setter,
    )

    label = next((k for k, v in sources.items() if v == exc.source and k in _NODES), None)
    if label is None or not exc.key:
        return exc
    node = _NODES[label]
    full = f"{node}.{exc.key}" if node else exc.key
    unpackaged = unpackaged_setter(full) if label == "app" and "unknown key" in exc.detail else None
    if unpackaged is not None:  # conf/exp/mine.yaml without its header: keys under exp
        article = "an" if full == "exp" else "a"
        return ConfigError(
            unpackaged,
            full,
            f"the file's keys land under '{full}', an unknown key of the config: its first line "
            f"is not '# @package _global_'; allowed: that line first ({article} {full} file "
            "sets keys of the whole config, e.g. train.episodes)",
        )
    if any(override_key(o) in (full, *_parents(full)) for o in command_overrides()):
        return exc
    setter = setter_of(full)
    if setter is not None:
        return ConfigError(setter, full, exc.detail)
    stray = stray_global_of(full) if label == "app" and "unknown key" in exc.detail else None
    if stray is not None:  # a task or table file whose header moved its keys to the top
        where, under = stray
        return ConfigError(
            where,
            full,
            "found at the top of the config, where it is an unknown key: the file's first line "
            f"'# @package _global_' puts its keys there; allowed: the file without that line "
            f"(its keys then land under {under})",
        )
    return exc


def _parents(key: str) -> list[str]:
    parts = key.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def check_new_job(job_cfg: Any) -> None:
    """The checks a new job's composed config (no ``hydra`` node) passes before it trains;
    a sweep's guard runs them on each swept value up front (:mod:`mddpg.sweep_guard`). A
    resumed job is checked by its own run (against the run's saved config)."""
    from mddpg.config import to_plain
    from mddpg.runs.transfer import check_transfer

    plain = to_plain(job_cfg)
    if plain.get("resume"):
        return
    sources = config_sources()
    try:
        check_config(plain, sources)
    except ConfigError as exc:
        raise blamed_on_setter(exc, sources) from None
    check_seed_count(plain, sources["app"])
    check_transfer(plain, sources["app"])


def task_name_mismatch(name: str, choice: str | None) -> str | None:
    """A warning when a task file's ``name`` is not its option's name (a copy of dual_peg.yaml
    that keeps ``name: dual_peg``): the report and its claims tell tasks apart by name, so the
    edited task would count as the original. None when they agree, for a path choice, or when
    ``task.name`` is set on the command line."""
    if not choice or choice.endswith((".yaml", ".yml")) or name == choice:
        return None
    from mddpg.config import command_overrides, group_source, override_key

    if any(override_key(o) == "task.name" for o in command_overrides()):
        return None
    return (
        f"{group_source('task')}: name: found '{name}' for the option task={choice}; "
        f"mddpg-report and its claims tell tasks apart by name, so this task counts as "
        f"'{name}': set name: {choice} in the file (or give task.name=<name>)"
    )


def kept_episodes(out_dir: Path) -> str:
    """Where a stopped run's finished episodes are: its ``metrics.csv``, or each seed's of a
    run of parallel seeds."""
    if (out_dir / METRICS).is_file() or not (out_dir / "parallel.yaml").is_file():
        return f"{out_dir / METRICS} has every finished episode"
    return f"{out_dir}/seed_*/{METRICS} have every finished episode"


NOTHING_KEPT = "no episode had ended, so nothing was kept"


def forget_empty_run(out_dir: Path) -> bool:
    """After a run stopped before its first episode ended (a robot not reachable, Ctrl-C at
    the start): remove the files that mark ``out_dir`` as a run (header-only ``metrics.csv``
    files, a parallel run's ``parallel.yaml``) so that the same command can use the folder
    again. Only when no checkpoint exists and no metrics file has a row; True if so."""
    if (out_dir / CHECKPOINT).is_file() or any(out_dir.glob(f"seed_*/{CHECKPOINT}")):
        return False
    metrics = [f for f in (out_dir / METRICS, *out_dir.glob(f"seed_*/{METRICS}")) if f.is_file()]
    try:
        if any(len(f.read_text().splitlines()) > 1 for f in metrics):
            return False
        for f in [*metrics, out_dir / "parallel.yaml"]:
            f.unlink(missing_ok=True)
    except OSError:
        return False
    return True


def resume_hint(out_dir: Path) -> str:
    """How to go on after a stopped run: ``resume=<out_dir>`` from its checkpoint (the fewest
    episodes over a parallel run's seeds), or, with no checkpoint yet, the command again."""
    files = [out_dir / CHECKPOINT] if (out_dir / CHECKPOINT).is_file() else []
    files = files or sorted(out_dir.glob(f"seed_*/{CHECKPOINT}"))
    if not files:
        if forget_empty_run(out_dir):
            return f"{NOTHING_KEPT}: the same command starts the run again (also into {out_dir})"
        return (
            f"no episode was checkpointed yet, so there is nothing to resume: run the command "
            f"again with another hydra.run.dir ({out_dir} keeps what was written)"
        )
    done = min(int(load_checkpoint(f)["episode"]) for f in files)
    return f"resume={out_dir} continues from the checkpoint at episode {done}"


def config_sources(config_name: str = "train") -> dict[str, str]:
    """Labels naming the file each part of the config came from (for error messages)."""
    from mddpg.config import app_source, group_source

    label = app_source(
        config_name,
        (
            "seed",
            "seeds",
            "resume",
            "init_from",
            "init_replay",
            "objective",
            "agent",
            "train",
            "eval",
        ),
    )
    return {
        "app": label,
        "task": group_source("task"),
        "reward": group_source("reward"),
        "exploration": group_source("exploration"),
        "controller": group_source("rules/controller", "controller"),
        "reward_rules": group_source("rules/reward", "reward_rules"),
        "exploration_rules": group_source("rules/exploration", "exploration_rules"),
        "robot": group_source("env", "robot"),
    }


def config_summary(tables: Tables, choices: Mapping[str, str] | None = None) -> str:
    """A short description of the run, printed at start and saved as config_summary.txt."""
    choices = dict(choices or {})
    app, c = tables.app, tables.controller
    t, a = app.train, app.agent
    return "\n".join(
        [
            f"task={choices.get('task', tables.task.name)} reward={app.reward.get('kind')}"
            f" exploration={app.exploration.kind} seed={app.seed}",
            f"rules: reward={choices.get('rules/reward@reward_rules', '?')}"
            f" controller={choices.get('rules/controller@controller', '?')}"
            f" exploration={choices.get('rules/exploration@exploration_rules', '?')}",
            f"controller: mode={c.mode} kp={list(c.kp)} f_ref={list(c.f_ref)} b={c.b}",
            f"schedule: {t.episodes} episodes, {t.updates} updates every {t.updates_every}"
            f" episode(s), batch {a.batch_size}, replay {a.replay_size}",
            f"agent: actor {list(a.actor_hidden)}, critic state {a.critic_state_width} +"
            f" action {a.critic_action_width} -> {list(a.critic_hidden)}, lr"
            f" {a.actor_lr}/{a.critic_lr}, tau {a.tau}, gamma {a.gamma}",
        ]
    )


def check_resume(cfg: Mapping[str, Any], out_dir: Path, states: list[dict[str, Any]]) -> None:
    """The checks of a resumed run that read its files, before anything is printed or written
    (the summary, ``config_summary.txt``): ``train.episodes`` reaches each seed's checkpoint,
    and each ``metrics.csv`` can be continued without losing a row or a column
    (:func:`mddpg.runs.files.check_resumed_metrics`). ``states``: one checkpoint per seed (a
    parallel run's in seed order), else the run's own."""
    from mddpg.runs.files import ResumeError, check_resumed_metrics
    from mddpg.runs.loop import ROBOT_COLUMNS
    from mddpg.runs.parallel import seed_folder

    robot = (cfg.get("env") or {}).get("kind") == "robot"
    columns = ROBOT_COLUMNS if robot else METRIC_COLUMNS
    episodes = int(cfg["train"]["episodes"])
    parallel = int(cfg["train"].get("parallel_seeds", 1)) > 1
    for k, state in enumerate(states):
        start = int(state["episode"])
        seed = int(cfg["seed"]) + k
        folder = seed_folder(out_dir, seed) if parallel else out_dir
        if start > episodes:
            who = f"seed {seed}" if parallel else "the run"
            raise ResumeError(
                "resume",
                "train.episodes",
                f"found {episodes}, but {who} already has {start} episodes; allowed: a number "
                f">= {start}",
            )
        check_resumed_metrics(folder / METRICS, columns, start)


@hydra_app("train", schema=TrainAppSchema)
def main(cfg: Any) -> dict[str, Any] | None:
    """Hydra entry point of ``mddpg-train``."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.config import to_plain
    from mddpg.runs.parallel import (
        check_seeds_agree,
        is_parallel_run,
        load_parallel,
        seed_folder,
        train_parallel,
    )

    plain = to_plain(cfg)
    hc = HydraConfig.get()
    check_not_a_sweep(hc)
    out_dir = Path(hc.runtime.output_dir)
    resume_state = resume_states = None
    sources = config_sources()
    if plain.get("resume"):
        given = [o.lstrip("+~").split("=", 1)[0] for o in hc.overrides.task]
        if is_parallel_run(Path(str(plain["resume"]))):  # seeds in lockstep: seed_<k>/ each
            run_dir = Path(str(plain["resume"]))
            saved, resume_states = load_parallel(run_dir)
            check_seeds_agree(run_dir, resume_states, given)
            resume_state = resume_states[0]
        else:
            run_dir = run_folder(plain["resume"], "resume", "")
            resume_state = load_checkpoint(run_dir / CHECKPOINT)
            saved = resume_state["config"]
        # this command's own keys first (a misspelt key is "unknown", not "cannot change"; a
        # bad value names the command line, not the run's saved config)
        validate(TrainAppSchema, plain, sources["app"])
        check_command_line_resume(plain, sources["app"])
        if out_dir.resolve() != run_dir.resolve():
            raise ConfigError(
                sources["app"],
                "hydra.run.dir",
                f"found {out_dir} with resume={run_dir}; allowed: no hydra.run.dir (a resumed "
                "run writes into its own folder)",
            )
        plain = resumed_config(saved, plain, given)
        # the config resumed is the one its checkpoint saved (the run was trained with it;
        # .hydra/config.yaml is Hydra's record of the command line, not read back)
        first = run_dir if resume_states is None else seed_folder(run_dir, int(saved["seed"]))
        sources = {"app": f"{first / CHECKPOINT} (the resumed run's config)"}
        out_dir = run_dir
    try:
        tables = check_config(plain, sources)  # every check before anything is printed or built
    except ConfigError as exc:
        raise blamed_on_setter(exc, sources) from None
    from mddpg.runs.transfer import check_transfer, transfer_note

    if resume_state is None:
        check_seed_count(plain, sources["app"])
        check_transfer(plain, sources["app"])
    else:  # a resumed transfer run continues from its own checkpoint (init_from: its record)
        check_resume(plain, out_dir, resume_states or [resume_state])
    summary = config_summary(tables, hc.runtime.choices)
    if resume_state is None and transfer_note(plain):
        summary += "\n" + transfer_note(plain)
    if resume_state is not None:
        done = sorted({int(st["episode"]) for st in (resume_states or [resume_state])})
        at = f"episode {done[0]}" if len(done) == 1 else f"episodes {done[0]}-{done[-1]} (seeds)"
        print(f"resuming {out_dir} at {at}")
    print(summary)
    (out_dir / "config_summary.txt").write_text(summary + "\n")
    for warning in (
        unreachable_goal(tables.task, tables.controller, sources),
        task_name_mismatch(tables.task.name, hc.runtime.choices.get("task")),
    ):
        if warning is not None:
            log.warning("%s", warning)
    parallel = int(plain["train"].get("parallel_seeds", 1)) > 1
    try:
        try:
            if parallel:
                summary = train_parallel(plain, out_dir, sources, resume_states)
            else:
                summary = train(plain, out_dir, sources, resume_state)
        except KeyboardInterrupt:
            kept = kept_episodes(out_dir)
            raise SystemExit(f"interrupted; {kept}; {resume_hint(out_dir)}") from None
        except FloatingPointError as exc:
            raise SystemExit(f"error: {exc}") from None
        except RuleEvaluationError as exc:  # a rule table that does not cover what training met
            raise SystemExit(
                f"error: {exc}\nfound while training: {kept_episodes(out_dir)}; fix the table (a "
                "copy in ./rules/, see mddpg-init) and start a new run"
            ) from None
        except RuntimeError as exc:  # the robot: a link that could not recover, a failed search
            from mddpg.robot.env import SearchFailed
            from mddpg.robot.errors import LinkError
            from mddpg.runs.async_loop import LearnerFailed

            if not isinstance(exc, LinkError | SearchFailed | LearnerFailed):
                raise
            hint = resume_hint(out_dir)
            if not hint.startswith(NOTHING_KEPT):
                hint = f"the robot was stopped where it failed; {kept_episodes(out_dir)}; {hint}"
            raise SystemExit(f"error: {type(exc).__name__}: {exc}\n{hint}") from None
    except Exception:  # stopped before its first episode ended (an error at the start): the
        if resume_state is None:  # folder is not left marked as a run the command refuses
            forget_empty_run(out_dir)
        raise
    if plain.get("objective") == "steps":  # what a sweeper minimises
        from mddpg.runs.objective import steps_objective

        files = sorted(out_dir.glob("seed_*/" + METRICS)) if parallel else [out_dir / METRICS]
        value = steps_objective(files, tables.task.k_max)
        log.info("objective steps = %.4g (%d seed(s))", value, len(files))
        return value
    return summary


if __name__ == "__main__":
    main()
