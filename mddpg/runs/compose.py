"""The composition root: the one place that turns a composed config into the parts of a run.

:func:`check_config` validates the whole composed config (the app's own keys against
:class:`TrainAppSchema`, then every table: task, controller, reward, fuzzy rules, exploration)
before anything is printed or built; :func:`build` makes the objects the loop uses. The config
shape is ``conf/train.yaml``::

    seed, resume, agent: {...}, train: {...}, eval: {...}
    task: conf/task/<name>.yaml          controller: rules/controller/<name>.yaml
    reward: conf/reward/<name>.yaml      reward_rules: rules/reward/<name>.yaml
    exploration: {kind}                  exploration_rules: rules/exploration/<name>.yaml
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import Field, model_validator

from mddpg.schema import Bool, ConfigError, Int, Invalid, Num, Schema, Seed, validate

__all__ = [
    "AgentSchema",
    "EvalSchema",
    "ParallelConfigError",
    "Parts",
    "TrainAppSchema",
    "TrainSchema",
    "Tables",
    "build",
    "check_config",
    "check_parallel",
    "check_seed_count",
    "sync_acting_actor",
    "make_action_map",
]

OBS_DIM, ACT_DIM = 12, 6


class AgentSchema(Schema):
    """``agent``: networks (Section II-C) and the DDPG update (Table I)."""

    actor_hidden: list[Int] = Field(min_length=1)
    critic_state_width: Int = Field(ge=1)
    critic_action_width: Int = Field(ge=1)
    critic_hidden: list[Int] = Field(min_length=1)
    batch_norm: Bool
    batch_size: Int = Field(ge=1)
    actor_lr: Num = Field(gt=0, le=1)
    critic_lr: Num = Field(gt=0, le=1)
    tau: Num = Field(gt=0, le=1)
    gamma: Num = Field(gt=0, lt=1)
    critic_l2: Num = Field(ge=0)
    replay_size: Int = Field(ge=1)

    @model_validator(mode="after")
    def _widths(self) -> AgentSchema:
        for key in ("actor_hidden", "critic_hidden"):
            for i, w in enumerate(getattr(self, key)):
                if w < 1:
                    raise Invalid(f"{key}[{i}]", f"found {w}; allowed: a layer width >= 1")
        return self


class TrainSchema(Schema):
    """``train``: the schedule (Section V-B) and the run's logging."""

    episodes: Int = Field(ge=1)
    updates_every: Int = Field(ge=1)
    updates: Int = Field(ge=0)
    warmup: Int = Field(ge=0)
    checkpoint_every: Int = Field(ge=1)
    progress: Bool
    tensorboard: Bool
    threads: Int = Field(ge=1, le=256)  # torch's pool (more crash it: 100000 segfaults)
    parallel_seeds: Int = Field(ge=1, le=256)
    parallel_exact: Bool = True
    async_updates: Bool = False
    figures: Literal["all", "first", "none"] = "all"


StartName = Literal["random", "robustness", "search", "exact"]


class EvalSchema(Schema):
    """``eval``: the final deterministic comparison with the P controller; ``start`` one of the
    task's start modes, ``exact`` with ``pose`` [Px, Py, Pz, Ox, Oy, Oz] (mm, deg)."""

    episodes: Int = Field(ge=1)
    start: StartName
    seed: Seed
    pose: list[Num] | None = None
    extra_starts: list[Literal["random", "robustness", "search"]] = []

    @model_validator(mode="after")
    def _pose(self) -> EvalSchema:
        if self.start in self.extra_starts:
            raise Invalid("extra_starts", f"found {self.start!r}, which is eval.start already; "
                                          "allowed: other start modes")  # fmt: skip
        if len(set(self.extra_starts)) != len(self.extra_starts):
            raise Invalid("extra_starts", f"found {self.extra_starts}; allowed: each start once")
        return check_start_pose(self)


def check_start_pose(cfg: Any) -> Any:
    """``start: exact`` needs ``pose`` (6 numbers); a ``pose`` needs ``start: exact``."""
    if cfg.start == "exact" and (cfg.pose is None or len(cfg.pose) != 6):
        raise Invalid("pose", f"found {cfg.pose!r}; allowed: 6 numbers [Px, Py, Pz, Ox, Oy, Oz] "
                              "(mm, deg) when start is 'exact'")  # fmt: skip
    if cfg.pose is not None and cfg.start != "exact":
        raise Invalid("pose", f"found {cfg.pose!r} with start '{cfg.start}'; allowed: null, or "
                              "start=exact to start from this pose")  # fmt: skip
    return cfg


class ExplorationKindSchema(Schema):
    """``exploration``: which strategy (conf/exploration/<name>.yaml)."""

    kind: str


class TrainAppSchema(Schema):
    """The composed ``conf/train.yaml``; the tables are checked by their own loaders."""

    seed: Seed
    seeds: Int = Field(default=1, ge=1, le=256)
    resume: str | None = None
    init_from: str | None = None
    init_replay: Bool = False
    objective: Literal["steps"] | None = None
    agent: AgentSchema
    train: TrainSchema
    eval: EvalSchema
    task: dict[str, Any]
    controller: dict[str, Any]
    reward: dict[str, Any]
    reward_rules: dict[str, Any]
    exploration: ExplorationKindSchema
    exploration_rules: dict[str, Any]
    env: dict[str, Any] = {"kind": "sim"}
    robot: dict[str, Any] | None = None

    @model_validator(mode="after")
    def _replay_holds_a_batch(self) -> TrainAppSchema:
        needed = max(self.agent.batch_size, self.train.warmup)
        if needed > self.agent.replay_size:
            raise Invalid(
                "agent.replay_size",
                f"found {self.agent.replay_size}; allowed: at least the {needed} transitions "
                "that agent.batch_size and train.warmup need before the first update",
            )
        if self.init_replay and not self.init_from:
            raise Invalid(
                "init_replay",
                "found true without init_from; allowed: false, or init_from=<run folder> to "
                "start from its replay",
            )
        return self


def check_command_line_resume(cfg: Mapping[str, Any], source: str) -> None:
    """``resume=`` given with ``init_from=`` on one command line: a ConfigError (a resumed
    run continues from its own checkpoint). Checked on the command's config, before the run's
    saved one is merged in: a resumed transfer run's saved config keeps its ``init_from``, the
    record of where it started."""
    if cfg.get("resume") and cfg.get("init_from"):
        raise ConfigError(
            source,
            "init_from",
            f"found '{cfg['init_from']}' with resume; allowed: one of them (a resumed run "
            "continues from its own checkpoint)",
        )


@dataclass(frozen=True)
class Tables:
    """The checked tables of a run (what :func:`check_config` returns)."""

    app: TrainAppSchema
    task: Any  # mddpg.envs.TaskConfig
    controller: Any  # mddpg.control.ControllerTable
    reward_table: Any  # mddpg.fuzzy.RuleSystem or None
    exploration: Any  # mddpg.exploration.ExplorationBounds


@dataclass
class Parts:
    """Everything the loop uses, built from one composed config."""

    env: Any
    reward: Any
    agent: Any  # mddpg.agent.DDPG
    replay: Any  # mddpg.agent.ReplayBuffer
    explorer: Any  # mddpg.exploration.Explorer
    normalize: Any  # mddpg.agent.BoundsNormalizer
    sample_rng: Any  # numpy Generator for replay sampling
    acting_actor: Any = None  # the explorer's own copy of the actor (asynchronous loop), or None


def _label(sources: Mapping[str, str], key: str, default: str) -> str:
    return sources.get(key) or default


def check_env_values() -> None:
    """The project's environment variables that choose an implementation, checked before a run
    builds anything (a RuntimeError naming the variable and its allowed values), also where
    this run would not read them (``MDDPG_MOUNT_SOLVER`` on a rigid task)."""
    from mddpg.agent.kernels import default_kernels
    from mddpg.envs.compliance import mount_solver_kind

    default_kernels()
    mount_solver_kind()


GROUP_NODES = {  # the composed config's group nodes: the group each is chosen from
    "task": "task",
    "reward": "reward",
    "exploration": "exploration",
    "controller": "rules/controller",
    "reward_rules": "rules/reward",
    "exploration_rules": "rules/exploration",
}


def check_group_nodes(cfg: Mapping[str, Any], sources: Mapping[str, str]) -> None:
    """A group node that is not a mapping is one :class:`ConfigError`: a group file holding a
    list names that file (not the app's schema, which would see ``task: [...]``); a table's
    node set to a value on the command line (``controller=authors_code``, which replaces the
    table by a string) names the override that chooses a table instead."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.resources import list_names

    task_overrides = HydraConfig.get().overrides.task if HydraConfig.initialized() else []
    given = {o.split("=", 1)[0].lstrip("+~") for o in task_overrides}
    for key, group in GROUP_NODES.items():
        node = cfg.get(key)
        if node is None or isinstance(node, Mapping):
            continue
        if key in given and group != key:
            options = ", ".join(list_names(group)[:40])
            raise ConfigError(
                "command line",
                key,
                f"found {node!r}, a value in place of the {group} table; allowed: "
                f"{group}@{key}=<name> to choose a table ({options}), or {key}.<field>=<value>",
            )
        what = f"a list of {len(node)}" if isinstance(node, list) else f"a single {node!r}"
        raise ConfigError(
            _label(sources, key, key),
            "",
            f"holds {what}, not a mapping; allowed: a YAML mapping (key: value)",
        )


def unreachable_goal(task: Any, controller: Any, sources: Mapping[str, str]) -> str | None:
    """A warning when the controller's per-step clamp times the task's K_max cannot reach the
    goal from the deepest start (``start.depth``'s upper end, or the robustness start's):
    every episode then fails (a smoke test may mean it; a study would not). None otherwise."""
    deepest = max(float(task.start_depth[1]), float(task.robust_depth))
    needed = float(task.goal_depth) - deepest  # mm
    step = float(controller.step_translation)  # mm per step, at most
    if step * task.k_max >= needed:
        return None
    return (
        f"no episode can succeed: K_max = {task.k_max} steps ({_label(sources, 'task', 'task')}) "
        f"of at most step_limit.translation = {step:g} mm "
        f"({_label(sources, 'controller', 'controller')}) reach {step * task.k_max:g} mm, short "
        f"of the {needed:g} mm from the deepest start ({deepest:g} mm) to episode.goal_depth "
        f"({float(task.goal_depth):g} mm); a step_limit.translation >= {needed / task.k_max:.3g} "
        f"mm or an episode.k_max >= {math.ceil(needed / step)} reaches it"
    )


def check_config(cfg: Mapping[str, Any], sources: Mapping[str, str] | None = None) -> Tables:
    """Validate the whole composed config; raise one :class:`ConfigError` naming file and key.

    ``sources`` label the groups (e.g. ``{"task": "conf/task/dual_peg.yaml", "app":
    "conf/train.yaml with overrides ..."}``).
    """
    from mddpg.control import load_controller
    from mddpg.envs import load_task
    from mddpg.exploration import KINDS, parse_bounds
    from mddpg.schema import did_you_mean

    sources = dict(sources or {})
    check_env_values()
    check_group_nodes(cfg, sources)
    app = validate(TrainAppSchema, dict(cfg), _label(sources, "app", "train config"))
    kind = app.exploration.kind
    if kind not in KINDS:
        raise ConfigError(
            _label(sources, "exploration", "exploration"),
            "kind",
            f"found '{kind}'; allowed: {' | '.join(KINDS)}{did_you_mean(kind, KINDS)}",
        )
    from mddpg.rewards.factory import parse_reward_group

    parse_reward_group(cfg["reward"], _label(sources, "reward", "reward"))
    task = load_task(cfg["task"], source=_label(sources, "task", "task"))
    if cfg["reward"].get("kind") == "time_force":
        from mddpg.rewards.accurate import limits_out_of_range

        wrong = limits_out_of_range(task.max_force, task.max_moment)
        if wrong is not None:
            raise ConfigError(_label(sources, "task", "task"), *wrong)
    task.check_pose(app.eval.pose, _label(sources, "app", "train config"), "eval.pose")
    try:
        controller = load_controller(cfg["controller"], source=sources.get("controller"))
    except ConfigError as exc:  # a saved run's config (resume=, mddpg-eval): named as its node
        if "controller" in sources or "app" not in sources:
            raise
        raise type(exc)(sources["app"], f"controller.{exc.key}", exc.detail) from None
    table = None
    if cfg["reward"].get("kind") == "fuzzy":
        from mddpg.fuzzy import load_rule_system
        from mddpg.rewards.fuzzy import check_reward_inputs

        table = load_rule_system(cfg["reward_rules"], name=sources.get("reward_rules"))
        check_reward_inputs(table)
    bounds = parse_bounds(
        cfg["exploration_rules"], source=_label(sources, "exploration_rules", "exploration_rules")
    )
    check_parallel(cfg, _label(sources, "app", "train config"))
    if (cfg.get("env") or {}).get("kind", "sim") != "sim":
        from mddpg.robot.config import check_robot, check_step_limits, safety_config

        robot_source = _label(sources, "robot", _label(sources, "app", "train config"))
        robot = check_robot(cfg, robot_source)
        if robot is not None:
            safety = safety_config(robot, task, robot_source)
            check_step_limits(safety, controller, robot_source, sources.get("controller"))
    return Tables(app, task, controller, table, bounds)


class ParallelConfigError(ConfigError):
    """``train.parallel_seeds`` > 1 with a setting that cannot run seeds in lockstep."""


def check_seed_count(cfg: Mapping[str, Any], source: str = "train config") -> None:
    """A new run's ``seeds=N`` with another ``train.parallel_seeds`` (which would train that
    many seeds, not N) is one :class:`ConfigError`. Only for new runs: a saved config of an
    earlier version may hold both (its run trained ``train.parallel_seeds`` seeds) and stays
    loadable for resumes and evaluations."""
    seeds, n = int(cfg.get("seeds", 1)), int(cfg["train"].get("parallel_seeds", 1))
    if seeds != 1 and n != seeds:
        raise ConfigError(
            source,
            "seeds",
            f"found {seeds} with train.parallel_seeds {n}; allowed: one count, seeds=N alone "
            "(train.parallel_seeds follows it)",
        )


def check_parallel(cfg: Mapping[str, Any], source: str = "train config") -> None:
    """Refuse, as one :class:`ParallelConfigError` line, what lockstep seeds cannot do: a real
    robot (``env.kind`` other than ``sim``: one robot, one seed at a time) and
    ``train.async_updates`` (its learner thread is a single agent's). No-op for one seed."""
    n = int(cfg["train"].get("parallel_seeds", 1))
    if n <= 1:
        return
    kind = (cfg.get("env") or {}).get("kind", "sim")
    if kind != "sim":
        raise ParallelConfigError(
            source,
            "train.parallel_seeds",
            f"found {n} with env.kind '{kind}'; allowed: 1 on a robot (seeds=1: it runs one "
            "episode at a time; sweep the seeds instead), or env.kind sim",
        )
    if cfg["train"].get("async_updates"):
        raise ParallelConfigError(
            source,
            "train.parallel_seeds",
            f"found {n} with train.async_updates true; allowed: 1 with async_updates (seeds=1), or "
            "async_updates false (lockstep seeds update all agents in one call)",
        )


def make_action_map(controller: Any = "paper_sim") -> Any:
    """How the policy's output is executed: ``None`` -> direct pose increments; a controller
    table name, path, mapping or ``ControllerTable`` -> the P controller it revises (Eq. 7); an
    :class:`mddpg.envs.ActionMap` as given. Anything else is an ``EnvArgumentError``."""
    from pathlib import Path

    from mddpg.control import ControllerTable, DirectActionMap, PForceController
    from mddpg.envs import ActionMap, EnvArgumentError
    from mddpg.schema import describe

    if controller is None:
        return DirectActionMap()
    if isinstance(controller, str | Path | Mapping | ControllerTable):
        return PForceController(controller)
    if isinstance(controller, ActionMap):
        return controller
    raise EnvArgumentError(
        "controller",
        "",
        f"found {describe(controller)}; allowed: None, a controller table name, path or "
        "mapping, a ControllerTable, or an ActionMap",
    )


def build(
    cfg: Mapping[str, Any],
    sources: Mapping[str, str] | None = None,
    acting_copy: bool = False,
    env: Any = None,
) -> Parts:
    """Check ``cfg`` (:func:`check_config`), then build environment, reward, agent, replay,
    explorer and normaliser. Seeds derive from ``cfg["seed"]`` only.

    ``acting_copy``: the explorer acts with a copy of the actor (``Parts.acting_actor``) that
    follows the agent's actor only when :func:`sync_acting_actor` says so (the asynchronous
    loop: the learner thread updates the agent while the collector acts). ``env``: a callable
    ``(task, action_map, reward) -> env`` used instead of the simulator (the robot)."""
    import numpy as np

    from mddpg.agent import DDPG, BoundsNormalizer, DDPGConfig, NetworkConfig, ReplayBuffer
    from mddpg.agent.networks import folded_policy
    from mddpg.envs.gym_env import PegInHoleEnv
    from mddpg.exploration import make_exploration
    from mddpg.rewards import make_reward

    sources = dict(sources or {})
    t = check_config(cfg, sources)
    a, seed = t.app.agent, t.app.seed
    reward = make_reward(
        cfg["reward"],
        table=t.reward_table,
        source=_label(sources, "reward", "reward"),
        gamma=a.gamma,
        max_force=t.task.max_force,
        max_moment=t.task.max_moment,
    )
    env = (env or PegInHoleEnv)(t.task, make_action_map(t.controller), reward)
    net = NetworkConfig(
        obs_dim=OBS_DIM,
        act_dim=ACT_DIM,
        action_bound=t.controller.b,
        actor_hidden=tuple(a.actor_hidden),
        critic_state_width=a.critic_state_width,
        critic_action_width=a.critic_action_width,
        critic_hidden=tuple(a.critic_hidden),
        batch_norm=a.batch_norm,
    )
    agent = DDPG(
        DDPGConfig(
            net=net,
            batch_size=a.batch_size,
            actor_lr=a.actor_lr,
            critic_lr=a.critic_lr,
            tau=a.tau,
            gamma=a.gamma,
            buffer_size=a.replay_size,
            critic_l2=a.critic_l2,
            num_threads=t.app.train.threads,
        ),
        seed=seed,
    )
    replay = ReplayBuffer(obs_dim=OBS_DIM, act_dim=ACT_DIM, capacity=a.replay_size)
    rngs = np.random.SeedSequence([seed, 7]).spawn(2)
    acting = copy.deepcopy(agent.actor) if acting_copy else None
    explorer = make_exploration(
        t.app.exploration.kind,
        t.exploration,
        actor=agent.actor if acting is None else acting,
        action_bound=t.controller.b,
        gamma=a.gamma,
        rng=np.random.default_rng(rngs[0]),
        snapshot=folded_policy,
    )
    normalize = BoundsNormalizer(np.asarray(t.task.obs_low), np.asarray(t.task.obs_high))
    sample_rng = np.random.default_rng(rngs[1])
    return Parts(env, reward, agent, replay, explorer, normalize, sample_rng, acting)


def sync_acting_actor(parts: Parts) -> None:
    """Copy the agent's actor (weights and batch-norm statistics) into ``parts.acting_actor``
    (in place: the explorer's fast policy and perturbed copy follow); a no-op without one."""
    if parts.acting_actor is not None:
        parts.acting_actor.load_state_dict(parts.agent.actor.state_dict())
