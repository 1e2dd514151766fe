"""``mddpg-plot-episode``: forces, moments and depth over the steps of one episode (Figs. 11-12).

    mddpg-plot-episode                                        # P controller, random start
    mddpg-plot-episode start=robustness controller=authors_code task=dual_peg_authors
    mddpg-plot-episode run=outputs/train/<run folder> start=robustness   # trained vs P controller

Without ``run`` the policy is the zero revision, i.e. the P controller alone (``controller=null``:
zero pose increments). With ``run`` the trained policy of that run and the P controller are drawn
side by side from the same start pose and noise (the run's own task and controller are used).
The figure and a CSV of the trace(s) go to the Hydra run folder.
"""

from __future__ import annotations

import csv
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from mddpg.analysis.traces import plot_traces
from mddpg.config import CONF_DIR, group_source, register_resolvers
from mddpg.envs import load_task
from mddpg.evaluate import EpisodeTrace, run_episode, zero_policy
from mddpg.registration import make_env


def write_trace_csv(traces: dict[str, EpisodeTrace], path: Path) -> None:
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


register_resolvers()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="plot_episode")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-episode``."""
    from hydra.core.hydra_config import HydraConfig

    c = OmegaConf.to_container(cfg, resolve=True)
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        out = str(c["out"])
        if Path(out).name != out or not out.endswith(".png"):
            raise ValueError(
                f"out: expected a file name ending in .png (it is written into the run folder), "
                f"found {out!r}"
            )
        if c["run"]:
            from mddpg.train import CHECKPOINT, build, load_checkpoint, restore

            state = load_checkpoint(Path(c["run"]) / CHECKPOINT)
            parts = build(state["config"])
            restore(parts, state)
            env = parts.env

            def trained(obs):
                return parts.agent.act(parts.normalize(obs))

            policies = {"mddpg": trained, "p_controller": zero_policy}
            title = f"{c['run']} / {c['start']}"
        else:
            task = load_task(c["task"], source=group_source("task"))
            env = make_env(task=task, controller=c["controller"])
            policies = {"p_controller" if c["controller"] else "zero increments": zero_policy}
            title = f"{task.name} / {c['controller']} / {c['start']}"
        traces = {
            name: run_episode(env, pol, int(c["seed"]), c["start"], c["pose"])
            for name, pol in policies.items()
        }
    except (ValueError, FileNotFoundError) as exc:
        raise SystemExit(f"error: {exc}") from None
    figure = plot_traces(traces, out_dir / out, title)
    write_trace_csv(traces, figure.with_suffix(".csv"))
    for name, t in traces.items():
        outcome = "success" if t.success else t.reason
        print(f"{name}: {outcome} after {t.steps} steps, depth {t.depth[-1]:.2f} mm")
    print(f"wrote {figure} and {figure.with_suffix('.csv').name}")


if __name__ == "__main__":
    main()
