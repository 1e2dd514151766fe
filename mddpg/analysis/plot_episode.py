"""Plot forces, moments and depth over the steps of one episode (paper Figs. 11 and 12).

``python -m mddpg.analysis.plot_episode start=robustness controller=authors_code`` (Hydra
primary config ``conf/plot_episode.yaml``); the figure goes to the Hydra run directory. The
policy is the zero revision, i.e. the P controller alone.
"""

from __future__ import annotations

from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from mddpg.registration import make_env

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def run_episode(task="dual_peg", controller="paper_sim", start="random", pose=None, seed=0):
    """Returns (obs (T+1, 12), depth (T+1,), reason)."""
    env = make_env(task=task, controller=controller, start=start if pose is None else None)
    opts = {"pose": list(pose)} if pose is not None else {}
    obs, info = env.reset(seed=seed, options=opts)
    traj, depth = [obs], [info["depth"]]
    while True:
        obs, _, term, trunc, info = env.step(np.zeros(6))
        traj.append(obs)
        depth.append(info["depth"])
        if term or trunc:
            return np.array(traj), np.array(depth), info["reason"]


def plot(traj, depth, reason, title, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = np.arange(len(depth))
    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for i, n in enumerate("xyz"):
        ax[0].plot(k, traj[:, 6 + i], label=f"F{n}")
        ax[1].plot(k, traj[:, 9 + i], label=f"M{n}")
    ax[2].plot(k, depth, "k")
    ax[0].set_ylabel("force on pegs (N)")
    ax[1].set_ylabel("moment about O' (Nm)")
    ax[2].set_ylabel("depth (mm)")
    ax[2].set_xlabel("step")
    ax[0].legend(ncol=3)
    ax[1].legend(ncol=3)
    ax[0].set_title(f"{title}: {reason}")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


@hydra.main(version_base="1.3", config_path=CONF, config_name="plot_episode")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    c = OmegaConf.to_container(cfg, resolve=True)
    traj, depth, reason = run_episode(c["task"], c["controller"], c["start"], c["pose"], c["seed"])
    out = Path(HydraConfig.get().runtime.output_dir) / c["out"]
    plot(traj, depth, reason, f"{c['task']} / {c['controller']} / {c['start']}", out)
    print(f"{reason} after {len(depth) - 1} steps, depth {depth[-1]:.2f} mm -> {out}")


if __name__ == "__main__":
    main()
