"""Timing of the agent and the exploration hot paths: ``python bench/agent.py``.

Prints, from one process:

* ms per :meth:`DDPG.update` (batch 64, replay sampling excluded) for the hand-written passes
  with torch's internal kernels (``update``, the default on tested torch releases), with their
  public stand-ins (:data:`mddpg.agent.kernels.PUBLIC`, the fallback) and the autograd reference
  (``update_reference``) on the same batches, the ratios, and the largest difference between the
  internal and the autograd agents' parameters afterwards;
* ms per replay sample of 64;
* us per single-state action, torch module (``act_reference``) vs folded numpy (``act``);
* us per exploratory step (``Explorer.act`` + ``after_step``, kind ``feedback``, acting through
  the numpy snapshot as training does);
* the agent's share of a default run (5000 updates, ~17.5k exploratory steps).

Timings are the median of ``--rounds`` interleaved blocks, so background load hits both
variants alike.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import numpy as np
import torch
import yaml

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.kernels import PUBLIC
from mddpg.agent.networks import folded_policy
from mddpg.agent.replay import ReplayBuffer
from mddpg.exploration import StepFeedback, make_exploration

TABLE = pathlib.Path(__file__).parents[1] / "rules" / "exploration" / "paper.yaml"


def _per_call(fn, items) -> float:
    t0 = time.perf_counter()
    for x in items:
        fn(x)
    return (time.perf_counter() - t0) / len(items)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--updates", type=int, default=2000, help="per variant")
    parser.add_argument("--acts", type=int, default=10000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=17_500, help="env steps of a default run")
    args = parser.parse_args()

    manual = DDPG(DDPGConfig(num_threads=args.threads))
    public = DDPG(DDPGConfig(num_threads=args.threads), kernels=PUBLIC)
    reference = DDPG(DDPGConfig(num_threads=args.threads))
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(capacity=10_000)
    n = 10_000
    buf.add(
        rng.uniform(-1, 1, (n, 12)),
        rng.uniform(-0.2, 0.2, (n, 6)),
        rng.uniform(-1, 0, n),
        rng.uniform(-1, 1, (n, 12)),
        rng.random(n) < 0.02,
    )
    per_round = max(1, args.updates // args.rounds)
    batches = [buf.sample(64, rng) for _ in range(per_round)]
    for bt in batches[:50]:  # warm-up
        manual.update(bt)
        public.update(bt)
        reference.update_reference(bt)
    t_manual, t_public, t_ref, t_sample = [], [], [], []
    for _ in range(args.rounds):
        t_manual.append(_per_call(manual.update, batches))
        t_public.append(_per_call(public.update, batches))
        t_ref.append(_per_call(reference.update_reference, batches))
        t_sample.append(_per_call(lambda _: buf.sample(64, rng), batches))
    ms_manual, ms_ref = np.median(t_manual) * 1e3, np.median(t_ref) * 1e3
    ms_public = np.median(t_public) * 1e3
    ms_sample = np.median(t_sample) * 1e3
    diff = max(
        (p - q).abs().max().item()
        for p, q in zip(
            [*manual.actor.parameters(), *manual.critic.parameters()],
            [*reference.actor.parameters(), *reference.critic.parameters()],
            strict=True,
        )
    )

    obs = rng.uniform(-1, 1, (args.acts, 12)).astype(np.float32)
    manual.act(obs[0])
    t_fold, t_torch = [], []
    chunk = max(1, args.acts // args.rounds)
    for r in range(args.rounds):
        part = obs[r * chunk : (r + 1) * chunk]
        t_fold.append(_per_call(manual.act, part))
        t_torch.append(_per_call(manual.act_reference, part))
    us_fold, us_torch = np.median(t_fold) * 1e6, np.median(t_torch) * 1e6
    act_err = np.abs(manual.act(obs) - manual.act_reference(obs)).max()

    explorer = make_exploration(
        "feedback",
        yaml.safe_load(TABLE.read_text()),
        actor=manual.actor,
        action_bound=manual.cfg.net.action_bound,
        gamma=manual.cfg.gamma,
        rng=np.random.default_rng(1),
        snapshot=folded_policy,
    )
    a_e = np.array([0.01, -0.02, -1.0, 0.0, 0.01, 0.0])

    def explore(o: np.ndarray) -> None:
        a = explorer.act(o)
        explorer.after_step(StepFeedback(a_e, a_e * (1 + a), -0.5, -0.4))

    us_explore = _per_call(explore, obs) * 1e6

    run_s = 5000 * (ms_manual + ms_sample) / 1e3 + args.steps * us_explore / 1e6
    run_ref_s = 5000 * (ms_ref + ms_sample) / 1e3 + args.steps * us_explore / 1e6
    print(f"threads={args.threads} torch={torch.__version__} kernels={manual.kernels.name}")
    print(f"update, manual passes (batch 64):   {ms_manual:.3f} ms")
    print(f"update, manual, public kernels:     {ms_public:.3f} ms")
    print(f"update, autograd reference:         {ms_ref:.3f} ms")
    print(f"  ratio public / manual:            {ms_public / ms_manual:.2f}x")
    print(f"  ratio reference / manual:         {ms_ref / ms_manual:.2f}x")
    print(f"  max |param difference| after {len(batches) * args.rounds + 50} updates: {diff:.1e}")
    print(f"replay sample of 64:                {ms_sample:.3f} ms")
    print(f"act, one state, torch module:       {us_torch:.1f} us")
    print(f"act, one state, folded numpy:       {us_fold:.1f} us  (max diff {act_err:.1e})")
    print(f"Explorer 'feedback' act+after_step: {us_explore:.1f} us")
    print(
        f"agent share of a default run (5000 updates + samples, {args.steps} explorer steps): "
        f"{run_s:.1f} s (with the autograd update: {run_ref_s:.1f} s)"
    )


if __name__ == "__main__":
    main()
