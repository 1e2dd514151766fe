"""``mddpg-plot-episode``: forces, moments and depth over the steps of one episode (Figs. 11-12).

    mddpg-plot-episode                                        # P controller, random start
    mddpg-plot-episode start=robustness controller=authors_code task=dual_peg_authors
    mddpg-plot-episode run=outputs/train/<run folder> start=robustness   # trained vs P controller

Without ``run`` the policy is the zero revision, i.e. the P controller alone (``controller=null``:
zero pose increments). With ``run`` the trained policy of that run and the P controller are drawn
side by side from the same start pose and noise, both with the run's own task and controller
(the policy was trained to revise that controller): ``task=`` and ``controller=`` are refused
with ``run=``. The figure and a CSV of the trace(s) go to the Hydra run folder.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Literal

import pydantic
from omegaconf import DictConfig
from pydantic import model_validator

from mddpg.analysis.traces import plot_traces
from mddpg.cli import hydra_app
from mddpg.config import app_source, command_overrides, group_source, override_key, to_plain
from mddpg.schema import ConfigError, Int, Invalid, Num, Schema, describe, validate

RUN_OWN_KEYS = ("task", "controller")
"""Keys a run brings itself: given with ``run=`` they are refused."""


class PlotEpisodeAppSchema(Schema):
    """The composed config of ``mddpg-plot-episode`` (``conf/plot_episode.yaml``); ``task`` is
    checked by :func:`mddpg.envs.load_task`, ``controller`` by its loader."""

    task: dict[str, Any]
    controller: str | None
    start: Literal["random", "robustness", "exact", "search"]
    pose: list[Num] | None = None  # [Px, Py, Pz, Ox, Oy, Oz] mm, deg
    seed: Int = pydantic.Field(ge=0)
    run: str | None = None
    out: str = "episode.png"

    @model_validator(mode="after")
    def _check(self) -> PlotEpisodeAppSchema:
        if self.pose is not None and len(self.pose) != 6:
            raise Invalid(
                "pose",
                f"found {describe(self.pose)}; allowed: null or 6 numbers "
                "[Px, Py, Pz, Ox, Oy, Oz] (mm, deg)",
            )
        from mddpg.runs.compose import check_start_pose

        check_start_pose(self)  # start=exact needs a pose, a pose needs start=exact
        if Path(self.out).name != self.out or not self.out.endswith(".png"):
            raise Invalid(
                "out",
                f"found {describe(self.out)}; allowed: a file name ending in .png "
                "(it is written into the run folder)",
            )
        return self


def refuse_run_overrides(
    overrides: list[str], run: str, source: str, run_task: str | None = None
) -> None:
    """With ``run=``, overrides of ``task`` or ``controller`` are a :class:`ConfigError`: the
    run's own task and controller are used, and the message says how to plot another.
    ``task=<the run's own task>`` (``run_task``) is accepted: it changes nothing."""
    for o in overrides:
        key = override_key(o)
        top = key.split(".")[0].split("@")[0]
        if key == "task" and run_task is not None and o.split("=", 1)[-1] == run_task:
            continue
        if top in RUN_OWN_KEYS:
            raise ConfigError(
                source,
                key,
                f"found {o} with run={run}; allowed: no {top}= with run= (the trained policy "
                "and the P controller run with the task and controller the run was trained "
                f"with); to plot the P controller with another table, drop run=: "
                f"mddpg-plot-episode {o}",
            )


def write_trace_csv(traces: dict[str, Any], path: Path) -> None:
    """One row per policy and state: policy, step, depth, Fx..Fz, Mx..Mz."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["policy", "step", "depth", "fx", "fy", "fz", "mx", "my", "mz"])
        for name, t in traces.items():
            for k in range(len(t.depth)):
                w.writerow(
                    [
                        name,
                        k,
                        f"{t.depth[k]:.6g}",
                        *(f"{v:.6g}" for v in t.force[k]),
                        *(f"{v:.6g}" for v in t.moment[k]),
                    ]
                )


def _run_task(run: Path) -> str | None:
    """The name of the task a run was trained on (from its checkpoint)."""
    from mddpg.runs.files import CHECKPOINT, load_checkpoint

    return load_checkpoint(run / CHECKPOINT)["config"]["task"].get("name")


def _run_policies(run: Path) -> tuple[Any, dict[str, Any], str, str]:
    """(env, {name: (env, policy)}, label, task name) of a training run: its trained policy
    (weights restored, normalised observations) on the run's own env, and the P controller
    (on the P controller's own map when the run's action mode is direct)."""
    from mddpg.runs.compose import build
    from mddpg.runs.evaluation import p_controller_env, zero_policy
    from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore

    state = load_checkpoint(run / CHECKPOINT)
    parts = build(dict(state["config"]), {"app": f"{run / CHECKPOINT} (the run's config)"})
    restore(parts, state)
    agent, norm = parts.agent, parts.normalize

    def trained(obs: Any) -> Any:
        return agent.act(norm(obs))

    env = parts.env
    policies = {"mddpg": (env, trained), "p_controller": (p_controller_env(env), zero_policy)}
    return env, policies, run.name, env.task.name


@hydra_app("plot_episode", schema=PlotEpisodeAppSchema)
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-episode``."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.envs import load_task
    from mddpg.registration import make_env
    from mddpg.runs.evaluation import run_test_episode, zero_policy

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    c = validate(PlotEpisodeAppSchema, to_plain(cfg), app_source("plot_episode"))
    if c.run:
        given = command_overrides()
        own = _run_task(Path(c.run)) if any(override_key(o) == "task" for o in given) else None
        refuse_run_overrides(given, c.run, app_source("plot_episode"), own)
        env, policies, label, _ = _run_policies(Path(c.run))
    else:
        task = load_task(c.task, source=group_source("task"))
        env = make_env(task=task, controller=c.controller)
        name = "p_controller" if c.controller else "zero increments"
        policies = {name: (env, zero_policy)}
        label = f"{task.name}, controller={c.controller}"
    getattr(env, "unwrapped", env).task.check_pose(c.pose, app_source("plot_episode"))
    traces = {
        name: run_test_episode(e, pol, c.seed, c.start, c.pose)
        for name, (e, pol) in policies.items()
    }
    task = getattr(env, "unwrapped", env).task
    seed_text = f"seed={c.seed}" if c.pose is None else "given pose"
    if c.run:
        label = f"{label}: {task.name}"
    figure = plot_traces(
        traces,
        out_dir / c.out,
        f"{label}, start={c.start}, {seed_text}",
        goal_depth=task.goal_depth,
        max_force=task.max_force,
        max_moment=task.max_moment,
    )
    write_trace_csv(traces, figure.with_suffix(".csv"))
    for name, t in traces.items():
        outcome = "success" if t.success else t.reason
        print(f"{name}: {outcome} after {t.steps} steps, depth {t.depth[-1]:.2f} mm")
    print(f"wrote {figure} and {figure.with_suffix('.csv').name}")


if __name__ == "__main__":
    main()
