"""Training on the (virtual) robot over 127.0.0.1: overlap of updates, learning quality, faults.

    python bench/robot.py overlap [--episodes 6] [--scale 0.02]   # sync vs async wall time
    python bench/robot.py quality [--episodes 200]                # robot over loopback vs sim
    python bench/robot.py faults [--episodes 6] [--p 0.03]        # each injected fault

``overlap``: the paper's 1.1 s per step scaled by ``--scale`` (the virtual robot's
``time_scale``), the robot's schedule (50 updates per episode), the same config with
``train.async_updates`` false and true; prints wall time per episode against steps x latency.
``quality``: the default robot configuration (``env=robot exp=robot_task``, latency 0) against
the same configuration in simulation (``exp=robot_task`` with the robot's schedule), same seed:
last-50 training success and steps, and the 50-test evaluation from search-phase starts.
``faults``: a short training with one fault at a time (probability ``--p`` per MOVE, or
``at`` for a disconnect): whether the run finished or stopped, its episodes, the largest force
read and whether every collected transition is in the replay. Everything runs in this process
on 127.0.0.1; run folders go to outputs/bench_robot/<time>/.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mddpg.config import REPO_ROOT, compose_plain  # noqa: E402
from mddpg.robot import VirtualRobot  # noqa: E402

FAULTS = {
    "drop_reply": {"p": None, "verbs": ["MOVE"]},
    "drop_request": {"p": None, "verbs": ["MOVE"]},
    "delay": {"p": None, "verbs": ["MOVE"], "seconds": 0.6},
    "truncate": {"p": None, "verbs": ["MOVE"]},
    "garbage": {"p": None, "verbs": ["MOVE"]},
    "nan_force": {"p": None, "verbs": ["MOVE"]},
    "spike_force": {"p": None, "verbs": ["MOVE"]},
    "disconnect": {"at": [40], "verbs": ["MOVE"]},
}
LINK = ["robot.connect_timeout=1", "robot.timeout=0.5", "robot.retries=3",
        "robot.retry_delay=0.01", "robot.heartbeat=0"]  # fmt: skip


def _cfg(port: int, *more: str, robot: bool = True, latency: float = 0.0) -> dict:
    base = ["exp=robot_task", "train.progress=false", "train.tensorboard=false"]
    if robot:
        base += ["env=robot", f"robot.port={port}", *LINK,
                 f"robot.move_timeout={max(0.5, 3 * latency)}"]  # fmt: skip
    else:  # the same schedule in simulation
        base += ["train.updates_every=1", "train.updates=50", "train.episodes=200",
                 "eval.start=search"]  # fmt: skip
    return compose_plain("train", [*base, *more])


def _rows(run: Path) -> list[dict]:
    with (run / "metrics.csv").open() as fh:
        return list(csv.DictReader(fh))


class _Rows(list):
    """A metrics sink kept in memory."""

    def write(self, row: dict) -> None:
        self.append(dict(row))


def overlap(args, out: Path) -> None:
    from mddpg.robot.config import env_factory
    from mddpg.runs.async_loop import train_loop_async
    from mddpg.runs.compose import build
    from mddpg.runs.loop import Schedule, train_loop

    latency = 1.1 * args.scale
    print(f"latency {latency * 1000:.1f} ms per motion (1.1 s x {args.scale}), "
          f"{args.updates} updates per episode")  # fmt: skip
    print(f"{'schedule':10} {'episodes':>8} {'motions':>7} {'updates s':>9} {'wall s':>8} "
          f"{'motions x lat':>13} {'ratio':>6}")  # fmt: skip
    for mode in ("sync", "async"):
        with VirtualRobot("dual_peg_robot", latency=1.1, time_scale=args.scale) as robot:
            cfg = _cfg(robot.port, latency=latency)
            parts = build(cfg, env=env_factory(cfg, "bench"), acting_copy=mode == "async")
            update, spent = parts.agent.update, [0.0]

            def timed(batch, update=update, spent=spent):
                t0 = time.perf_counter()
                out = update(batch)
                spent[0] += time.perf_counter() - t0
                return out

            parts.agent.update = timed
            sink = _Rows()
            schedule = Schedule(args.episodes, 1, args.updates, 64, 10**9, 0)
            before = dict(robot.stats.requests)
            loop = train_loop_async if mode == "async" else train_loop
            wall = loop(parts, schedule, sink)
            motions = sum(robot.stats.requests.get(v, 0) - before.get(v, 0)
                          for v in ("MOVE", "HOME"))  # fmt: skip
            parts.env.close()
        ideal = motions * latency  # every motion of the episodes and of their search phases
        print(f"{mode:10} {args.episodes:>8} {motions:>7} {spent[0]:>9.2f} {wall:>8.2f} "
              f"{ideal:>13.2f} {wall / ideal:>6.3f}")  # fmt: skip


def quality(args, out: Path) -> None:
    from mddpg.train import train

    results = {}
    for where in ("sim", "robot"):
        t0 = time.perf_counter()
        with VirtualRobot("dual_peg_robot", latency=0.0) as robot:
            cfg = _cfg(robot.port, f"train.episodes={args.episodes}", robot=where == "robot")
            summary = train(cfg, out / f"quality_{where}")
        rows = _rows(out / f"quality_{where}")[-50:]
        results[where] = (
            sum(int(r["success"]) for r in rows) / len(rows),
            sum(int(r["steps"]) for r in rows) / len(rows),
            summary["mddpg"],
            summary["p_controller"],
            time.perf_counter() - t0,
        )
    print(f"{'where':6} {'last-50 success':>15} {'steps':>6} {'eval success':>12} "
          f"{'eval steps':>10} {'P steps':>8} {'peak F':>7} {'wall s':>7}")  # fmt: skip
    for where, (succ, steps, ev, p, wall) in results.items():
        print(f"{where:6} {succ:>15.0%} {steps:>6.1f} {ev['success_rate']:>12.0%} "
              f"{ev['mean_steps']:>10.1f} {p['mean_steps']:>8.1f} {ev['peak_force']:>7.1f} "
              f"{wall:>7.0f}")  # fmt: skip


def faults(args, out: Path) -> None:
    from mddpg.train import train

    print(f"{'fault':13} {'outcome':45} {'episodes':>8} {'max |F| N':>9} {'replay = steps':>14}")
    for name, spec in FAULTS.items():
        spec = {k: (args.p if v is None else v) for k, v in spec.items()}
        with VirtualRobot("dual_peg_robot", latency=0.0, faults={name: spec}) as robot:
            cfg = _cfg(robot.port, f"train.episodes={args.episodes}", "eval.episodes=2")
            run = out / f"fault_{name}"
            try:
                train(cfg, run)
                outcome = "finished"
            except RuntimeError as exc:
                outcome = f"stopped: {type(exc).__name__}"
        rows = _rows(run)
        reasons = sorted({r["reason"] for r in rows} - {"success", "max_steps"})
        if reasons:
            outcome += f" (episodes ended by {', '.join(reasons)})"
        import torch

        state = torch.load(run / "checkpoint.pt", weights_only=False)
        kept = int(state["episode"])
        unstored = ("link_fault", "sensor_fault")  # steps without a next state
        stored = sum(int(r["steps"]) - (r["reason"] in unstored) for r in rows[:kept])
        peak = max(float(r["peak_force"]) for r in rows) if rows else math.nan
        same = state["replay"]["size"] == stored
        print(f"{name:13} {outcome:45} {len(rows):>8} {peak:>9.1f} {str(same):>14}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("what", choices=["overlap", "quality", "faults"])
    ap.add_argument("--episodes", type=int, default=None)
    ap.add_argument("--scale", type=float, default=0.02)
    ap.add_argument("--p", type=float, default=0.03)
    ap.add_argument("--updates", type=int, default=50, help="overlap: updates per episode")
    args = ap.parse_args()
    args.episodes = args.episodes or {"overlap": 6, "quality": 200, "faults": 6}[args.what]
    out = REPO_ROOT / "outputs" / "bench_robot" / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    {"overlap": overlap, "quality": quality, "faults": faults}[args.what](args, out)
    print(f"runs in {out}")


if __name__ == "__main__":
    main()
