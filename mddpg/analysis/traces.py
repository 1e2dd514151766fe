"""Force, moment and depth over the steps of episodes (the paper's Figs. 11 and 12)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_traces(traces: Mapping[str, Any], path: Path, title: str = "") -> Path:
    """One column per episode (e.g. "P controller" and "MDDPG"): F, M and depth over steps.

    Each trace needs ``force`` (T + 1, 3) N, ``moment`` (T + 1, 3) Nm, ``depth`` (T + 1,) mm
    (row 0 the start state), ``success``, ``reason`` and ``steps``.
    """
    names = list(traces)
    fig, axes = plt.subplots(
        3, max(len(names), 1), figsize=(4.6 * max(len(names), 1), 7.5), sharex=True, squeeze=False
    )
    for col, name in enumerate(names):
        t = traces[name]
        steps = np.arange(len(t.depth))  # 0 = the start state
        for k, axis in enumerate("xyz"):
            axes[0, col].plot(steps, t.force[:, k], label=f"F{axis}")
            axes[1, col].plot(steps, t.moment[:, k], label=f"M{axis}")
        axes[2, col].plot(steps, t.depth, color="k")
        outcome = "success" if t.success else f"failure ({t.reason})"
        axes[0, col].set_title(f"{name}: {outcome} in {t.steps} steps", fontsize=10)
        axes[0, col].set_ylabel("force [N]")
        axes[1, col].set_ylabel("moment [Nm]")
        axes[2, col].set_ylabel("depth [mm]")
        axes[2, col].set_xlabel("step")
        for row in range(3):
            axes[row, col].grid(alpha=0.3)
        axes[0, col].legend(fontsize=8)
        axes[1, col].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
