"""``mddpg-plot-curves``: learning curves of runs and sweeps.

    mddpg-plot-curves 'runs=[outputs/train/<run folder>]'        # one run: all panels
    mddpg-plot-curves 'runs=[multirun/train/<time>]'             # a sweep: variants compared,
                                                                 # seeds pooled into mean +- std
Writes ``curves_<k>.png`` per run, ``compare.png`` and ``compare.csv`` (the final rolling means
per group) into the Hydra run folder.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig

from mddpg.analysis.curves import find_runs, load_metrics, plot_compare, plot_run, rolling_mean
from mddpg.config import CONF_DIR, register_resolvers

register_resolvers()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="plot_curves")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``mddpg-plot-curves``."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.analysis.curves import run_label

    out = Path(HydraConfig.get().runtime.output_dir)
    try:
        if not cfg.runs:
            raise ValueError("runs: give run or sweep folders, e.g. 'runs=[outputs/train/<time>]'")
        given = [cfg.runs] if isinstance(cfg.runs, str) else list(cfg.runs)
        runs = find_runs([Path(p) for p in given])
        window = cfg.window
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"window: expected a whole number of episodes >= 1, found {window!r}")
        if not isinstance(cfg.each, bool):
            raise ValueError(f"each: expected true or false, found {cfg.each!r}")
        groups: dict[str, list] = defaultdict(list)
        for k, run in enumerate(runs):
            metrics = load_metrics(run / "metrics.csv")
            groups[run_label(run, list(cfg.pool))].append(metrics)
            if cfg.each:
                plot_run(metrics, out / f"curves_{k}.png", title=str(run), window=window)
    except (ValueError, FileNotFoundError) as exc:
        raise SystemExit(f"error: {exc}") from None
    plot_compare(
        groups,
        out / "compare.png",
        window=window,
        title=f"{len(runs)} runs, rolling mean of {window} episodes",
    )
    with (out / "compare.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["group", "runs", "final_steps", "final_return", "final_success"])
        for label, ms in groups.items():
            final = {
                k: np.mean([rolling_mean(m[k], window)[-1] for m in ms])
                for k in ("steps", "return", "success")
            }
            w.writerow(
                [
                    label,
                    len(ms),
                    f"{final['steps']:.4g}",
                    f"{final['return']:.4g}",
                    f"{final['success']:.4g}",
                ]
            )
            print(
                f"{label:40} runs={len(ms)} last-{window} steps {final['steps']:.2f} "
                f"return {final['return']:.3f} success {final['success']:.2f}"
            )
    print(f"wrote {out / 'compare.png'} and compare.csv")


if __name__ == "__main__":
    main()
