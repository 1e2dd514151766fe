"""Fixed start-up cost of the commands, broken down by phase (each in a fresh process).

    python bench/startup.py                      # this checkout
    python bench/startup.py --against 965431c    # and an older commit, side by side (ratios)

Phases (median of ``--repeat`` runs each, wall seconds):
  python       an empty interpreter
  import       ``import mddpg`` (the package and the gymnasium registration)
  import_train ``import mddpg.train``
  compose      ``mddpg-train --cfg job`` (imports, Hydra composition, no run)
  train_1ep    ``mddpg-train train.episodes=1 eval.episodes=1`` (one episode, curves, one
               evaluation episode per policy: the fixed cost of a run)
  train_1ep_eval50  the same with the paper's 50 evaluation episodes
An older commit is checked out into a temporary git worktree and run with ``PYTHONPATH``
pointing at it (its own ``conf/``), so both are measured in one run on the same machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def phases(out: Path) -> dict[str, list[str]]:
    train = [sys.executable, "-c", "from mddpg.train import main; main()"]
    common = ["train.progress=false", "train.tensorboard=false"]
    return {
        "python": [sys.executable, "-c", "pass"],
        "import": [sys.executable, "-c", "import mddpg"],
        "import_train": [sys.executable, "-c", "import mddpg.train"],
        "compose": [*train, "--cfg", "job"],
        "train_1ep": [
            *train,
            "train.episodes=1",
            "eval.episodes=1",
            *common,
            f"hydra.run.dir={out}/a_${{now:%H%M%S%f}}",
        ],  # fmt: skip
        "train_1ep_eval50": [
            *train,
            "train.episodes=1",
            *common,
            f"hydra.run.dir={out}/b_${{now:%H%M%S%f}}",
        ],  # fmt: skip
    }


def timed(cmd: list[str], env: dict[str, str], cwd: Path) -> float:
    t = time.perf_counter()
    res = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=600)
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd[:4])} failed:\n{res.stderr[-2000:]}")
    return time.perf_counter() - t


def measure(source: Path, repeat: int, out: Path) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(source))
    sys.argv[0] = "startup"
    result = {}
    for name, cmd in phases(out).items():
        result[name] = statistics.median(timed(cmd, env, source) for _ in range(repeat))
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--against", help="a git revision to measure side by side")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sources = {"this": ROOT}
    tmp = Path(tempfile.mkdtemp(prefix="mddpg-startup-"))
    if args.against:
        tree = tmp / "against"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                        args.against], check=True, capture_output=True)  # fmt: skip
        sources[args.against] = tree
    try:
        results = {}
        for label, src in sources.items():  # interleaving would be fairer; runs are short
            results[label] = measure(src, args.repeat, tmp / label)
    finally:
        if args.against:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(sources[args.against])], capture_output=True)  # fmt: skip
    labels = list(results)
    print(
        f"{'phase':18}"
        + "".join(f"{lab:>14}" for lab in labels)
        + ("   ratio" if len(labels) == 2 else "")
    )
    for name in results[labels[0]]:
        vals = [results[lab][name] for lab in labels]
        ratio = f"   {vals[0] / vals[1]:.2f}" if len(vals) == 2 else ""
        print(f"{name:18}" + "".join(f"{v:13.2f}s" for v in vals) + ratio)


if __name__ == "__main__":
    main()
