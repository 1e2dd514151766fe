"""Parallel seeds in lockstep: episode e of S seeds together, one update call for all of them.

The S seeds are S ordinary :class:`~mddpg.runs.compose.Parts` (built from the same config with
seeds ``seed .. seed+S-1``); :class:`Lockstep` adds what runs them together:

* the environments: :class:`SimGroup` (rigid tasks) steps all S through ONE
  :class:`~mddpg.envs.sim.BatchedPegInHole`, each reset by its seed's own
  :class:`~mddpg.envs.gym_env.PegInHoleEnv` (so the start pose and the noise stream are the
  single run's: the batched simulator's generator is replaced by one that serves each row from
  that environment's generator, in the order the single environment draws); the rewards are
  evaluated per environment as the one-environment path does
  (:meth:`~mddpg.rewards.base.StepReward.each`; the fuzzy table in one exact vectorised pass),
  the feedback's expert reward r_e in the same pass.
  A compliant mount's state (deflection, contact stiffness) is copied too: its compiled solve
  runs each row of the batch through the one-environment body, so the rows are the single
  environments' steps. :class:`LoopGroup` (the numpy reference solve of a compliant mount,
  whose batched path eliminates differently) steps the S single environments one by one.
  Environments that finished an episode wait, masked, until all have;
* acting: the S actors (or perturbed actors) as one :class:`~mddpg.agent.networks.StackedPolicy`
  (one product per layer per step), the OU noise and its feedback rule as
  :class:`~mddpg.exploration.batched.OUStack` (Eqs. 11-14 vectorised over the seeds), the
  perturbed actors of parameter noise stacked per episode
  (:class:`~mddpg.exploration.batched.ParamNoiseStack`: each seed's own generator, one batched
  fold, d_p of Eq. 18 batched, the sigma rules per seed);
* learning: each seed's transitions go into its own replay (added at the end of the episode, as
  one batch: nothing samples the replay during an episode) and the update rounds of all seeds
  are one :class:`~mddpg.agent.stacked.StackedDDPG` call per update.

Per seed this is :func:`mddpg.runs.loop.train_loop` with the same random streams and the same
arithmetic, so a seed's episodes, metrics, replay, explorer state and weights equal its single
run's bit for bit (``tests/parallel``: every exploration kind, the three rewards, three and two
pegs, the compliant task, seeds that start updating in different rounds, seeds resumed at
different episodes). No Hydra and no files here (:mod:`mddpg.runs.parallel` writes the runs).
"""

from __future__ import annotations

import copy
import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from mddpg.agent.fast_stacked import FastStackedDDPG
from mddpg.agent.networks import FoldedPolicy, StackedPolicy
from mddpg.agent.replay import BATCH_FIELDS, Batch
from mddpg.agent.stacked import StackedBatch, StackedDDPG
from mddpg.envs.sim import REASONS, BatchedPegInHole, StepData
from mddpg.exploration.batched import OUStack, ParamNoiseStack, param_distance_each
from mddpg.runs.compose import Parts
from mddpg.runs.loop import MetricsSink, Schedule, episode_seed

__all__ = ["EnvGroup", "LoopGroup", "Lockstep", "SimGroup", "lockstep_train_loop"]

INFO_KEYS = (
    "depth",
    "f_max",
    "m_max",
    "prev_f_max",
    "prev_m_max",
    "success",
    "failed",
    "steps",
    "reason_code",
)


class EnvGroup(Protocol):
    """S environments stepped together; arrays have leading dimension S."""

    def reset(
        self, seeds: Sequence[int], members: np.ndarray, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Reset the ``members`` (bool (S,)) from ``reset(seed=seeds[k], options=options)``;
        returns raw observations (S, 12) and depths (S,) (rows of the others: anything)."""
        ...

    def step(
        self, actions: np.ndarray, active: np.ndarray, depth: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Step the ``active`` environments with ``actions`` (S, 6): raw observations (S, 12),
        rewards, terminated, truncated (S,) and the info arrays :data:`INFO_KEYS` plus
        ``executed_action`` and ``expert_action`` (S, 6). Rows of the others: anything.

        With ``depth`` (S,), the depths before the step, also ``info["expert_reward"]``: r_e of
        Eq. 12, the reward's per-step term ``at(depth + dz_e, dz_e, prev_f_max, prev_m_max)``
        with ``dz_e = -expert_action[:, 2]`` (as :func:`mddpg.runs.loop.run_episode`)."""
        ...


class _RowNormals:
    """Stands in for :class:`BatchedPegInHole`'s generator during steps: each
    ``standard_normal((S, 6))`` call returns, per row, the next 6 normals of that row's own
    environment generator (pre-drawn at the reset), which is what the single environment draws
    for the same call (:mod:`mddpg.envs.sim`: per step one draw for the action noise, then one
    for the sensor noise)."""

    def __init__(self, n: int, size: int = 6) -> None:
        self.n, self.size = n, size
        self.block = np.zeros((0, n, size))
        self.i = 0

    def refill(self, rngs: Sequence[np.random.Generator | None], calls: int) -> None:
        """Pre-draw ``calls`` draws per row (None: a row that does not step; zeros)."""
        block = np.zeros((calls, self.n, self.size))
        for k, rng in enumerate(rngs):
            if rng is not None:
                block[:, k, :] = rng.standard_normal((calls, self.size))
        self.block, self.i = block, 0

    def standard_normal(self, shape: Any = None) -> np.ndarray:
        if tuple(np.atleast_1d(shape)) != (self.n, self.size) or self.i >= len(self.block):
            raise RuntimeError(
                f"lockstep: unexpected draw standard_normal({shape}) (call {self.i} of "
                f"{len(self.block)}): the simulator draws differently than mddpg.envs.sim says"
            )
        out = self.block[self.i]
        self.i += 1
        return out


def batches_exactly(env: Any) -> bool:
    """Whether :class:`BatchedPegInHole` steps ``env``'s task with the single environment's
    arithmetic: rigid tasks, and compliant ones with a compiled mount solve (its batched call
    runs each row through the one-environment body); not the numpy reference solve, whose
    batched and one-environment paths eliminate differently."""
    solver = getattr(env, "solver", None)
    return getattr(env, "mount", None) is None or (solver is not None and solver.kind != "numpy")


class SimGroup:
    """S environments in one :class:`BatchedPegInHole` (see the module docstring).

    ``envs`` are the seeds' own single environments (same task, action map and reward): each
    reset goes through them, then their state (with a compliant mount also its deflection and
    contact stiffness) is copied into the batched simulator's row. One environment may serve
    several rows (the test episodes of a policy): its generator is then copied per row.
    """

    def __init__(self, envs: Sequence[Any]) -> None:
        env0 = envs[0]
        if not batches_exactly(env0):
            raise ValueError("SimGroup: a compliant mount with the numpy solve (use LoopGroup)")
        self.envs = list(envs)
        self.n = len(self.envs)
        self.reward = env0.reward_fn
        self._mask = np.ones(self.n, dtype=bool)
        self._probe: tuple[np.ndarray, ...] | None = None
        self._probed = np.zeros(self.n)
        fn = None if self.reward is None else self._rewards
        solver = getattr(env0, "solver", None)
        kind = None if solver is None else solver.kind
        self.sim = BatchedPegInHole(env0.task, env0.action_map, self.n, fn, mount_solver=kind)
        self._compliant = self.sim.mount is not None
        self._shared = len({id(e) for e in self.envs}) < self.n
        self._normals = _RowNormals(self.n)
        self.sim.rng = self._normals  # type: ignore[assignment]
        self._calls = 2 * int(env0.task.k_max)  # at most two draws per step

    def _rewards(self, data: StepData) -> np.ndarray:
        """The step's rewards; with r_e points pending, both in one :meth:`at_each` pass."""
        if self._probe is None:
            return self.reward.each(data, self._mask)
        d, z, f, m = self._probe
        n = self.n
        values = self.reward.at_each(
            np.concatenate((data.depth, d)),
            np.concatenate((data.dz, z)),
            np.concatenate((data.f_max, f)),
            np.concatenate((data.m_max, m)),
            data.goal_depth,
            np.concatenate((self._mask, self._mask)),
        )
        self._probed = values[n:]
        return self.reward.finish_each(values[:n], data, self._mask)

    def reset(
        self, seeds: Sequence[int], members: np.ndarray, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        sim = self.sim
        obs = np.zeros((self.n, 12))
        depth = np.zeros(self.n)
        rngs: list[np.random.Generator | None] = [None] * self.n
        for k in np.flatnonzero(members).tolist():
            env = self.envs[k]
            o, info = env.reset(seed=int(seeds[k]), options=options)
            obs[k], depth[k] = o, info["depth"]
            sim.pose[k], sim.fm[k], sim.in_hole[k] = env.pose, env.fm, env.in_hole
            sim.steps[k], sim.f_max[k], sim.m_max[k] = 0, env.f_max, env.m_max
            if self._compliant:  # no stiffness (None) is what the batched solve takes as 0
                sim.defl[k] = env.defl
                sim._stiff[:, :, k] = 0.0 if env._stiff is None else env._stiff
            rngs[k] = copy.deepcopy(env.np_random) if self._shared else env.np_random
        self._normals.refill(rngs, self._calls)
        return obs, depth

    def step(self, actions: np.ndarray, active: np.ndarray, depth: np.ndarray | None = None):
        sim = self.sim
        self._mask = active
        if depth is not None and self.reward is not None:
            # the expert's action depends on the measured F, M only (what the zero action
            # executes): known before the step, so r_e is evaluated with the step's rewards
            expert = sim.action_map.map(np.zeros_like(actions), sim.fm)[1]
            dz_e = -expert[:, 2]
            self._probe = (depth + dz_e, dz_e, sim.f_max.copy(), sim.m_max.copy())
        try:
            obs, reward, terminated, truncated, info = sim.step(actions)
        finally:
            self._probe = None
        if depth is not None:
            info["expert_reward"] = self._probed
        return obs, reward, terminated, truncated, info


class LoopGroup:
    """S single environments stepped one after another (any task; used for compliant mounts,
    whose batched equilibrium solve is not the single environment's arithmetic)."""

    def __init__(self, envs: Sequence[Any]) -> None:
        self.envs = list(envs)
        self.n = len(self.envs)

    def reset(
        self, seeds: Sequence[int], members: np.ndarray, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        obs, depth = np.zeros((self.n, 12)), np.zeros(self.n)
        for k in np.flatnonzero(members).tolist():
            o, info = self.envs[k].reset(seed=int(seeds[k]), options=options)
            obs[k], depth[k] = o, info["depth"]
        return obs, depth

    def step(self, actions: np.ndarray, active: np.ndarray, depth: np.ndarray | None = None):
        n = self.n
        obs, reward = np.zeros((n, 12)), np.zeros(n)
        term, trunc = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        info = {key: np.zeros(n) for key in INFO_KEYS}
        info["executed_action"], info["expert_action"] = np.zeros((n, 6)), np.zeros((n, 6))
        for k in np.flatnonzero(active).tolist():
            o, r, te, tr, inf = self.envs[k].step(actions[k])
            obs[k], reward[k], term[k], trunc[k] = o, r, te, tr
            for key in (*INFO_KEYS, "executed_action", "expert_action"):
                info[key][k] = inf[key]
        for key in ("success", "failed"):
            info[key] = info[key].astype(bool)
        for key in ("steps", "reason_code"):
            info[key] = info[key].astype(np.int64)
        if depth is not None:
            dz_e = -info["expert_action"][:, 2]
            reward_fn = self.envs[0].reward_fn
            info["expert_reward"] = reward_fn.at_each(
                depth + dz_e,
                dz_e,
                info["prev_f_max"],
                info["prev_m_max"],
                self.envs[0].task.goal_depth,
                active,
            )
        return obs, reward, term, trunc, info


def env_group(envs: Sequence[Any]) -> EnvGroup:
    """:class:`SimGroup` where it steps with the single environments' arithmetic
    (:func:`batches_exactly`), else :class:`LoopGroup`."""
    if batches_exactly(envs[0]):
        return SimGroup(envs)
    return LoopGroup(envs)


class Lockstep:
    """S seeds' parts run together (see the module docstring).

    Args:
        parts: one :class:`Parts` per seed, built from the same config (seed ``seeds[k]``).
        seeds: the seeds (their episode seeds are :func:`~mddpg.runs.loop.episode_seed`).
        group: the environments; default :func:`env_group` of the parts' envs.
        exact: update the agents with :class:`~mddpg.agent.stacked.StackedDDPG` (each seed's
            numbers bit for bit its single run's) or, False, with the faster
            :class:`~mddpg.agent.fast_stacked.FastStackedDDPG` (``train.parallel_exact``).
    """

    def __init__(
        self,
        parts: Sequence[Parts],
        seeds: Sequence[int],
        group: EnvGroup | None = None,
        exact: bool = True,
    ) -> None:
        if len(parts) != len(seeds) or not parts:
            raise ValueError(f"{len(parts)} parts for {len(seeds)} seeds")
        self.parts, self.seeds, self.n = list(parts), [int(s) for s in seeds], len(parts)
        self.group = group if group is not None else env_group([p.env for p in self.parts])
        self.explorers = [p.explorer for p in self.parts]
        self.agents = [p.agent for p in self.parts]
        self.stacked = (StackedDDPG if exact else FastStackedDDPG).from_agents(self.agents)
        self.params = ParamNoiseStack(self.explorers) if self.explorers[0].perturbed else None
        if self.params is None:
            policies = [e.acting_policy() for e in self.explorers]
        else:  # acting: the batched fold of the perturbed actors; d_p: the actors' snapshots
            policies = [e.perturbed.actor_snapshot for e in self.explorers]  # type: ignore[union-attr]
        if not all(isinstance(p, FoldedPolicy) for p in policies):
            raise TypeError("lockstep acting needs explorers built with folded_policy snapshots")
        self._policies: list[FoldedPolicy] = policies  # type: ignore[assignment]
        self.policy = StackedPolicy()
        self._actor_policy = StackedPolicy()
        has_noise = self.explorers[0].noise is not None
        self.ou = OUStack(self.explorers) if has_noise else None
        self.feedback = self.explorers[0].noise_rule is not None
        env = self.parts[0].env
        self.reward, self.task = self.parts[0].reward, env.task
        self.bound = float(self.explorers[0].action_bound)
        self.batch_size = int(self.agents[0].cfg.batch_size)

    def export(self) -> None:
        """The stacked agents' full state into the seeds' DDPG objects, the perturbed actors
        into the explorers (before checkpoints)."""
        self.stacked.export(self.agents)
        if self.params is not None:
            self.params.write_back()

    # ------------------------------------------------------------------ one episode
    def episode(self, episode: int, members: np.ndarray | None = None) -> list[dict | None]:
        """Episode ``episode`` of every member seed (default all); one row (as
        :func:`mddpg.runs.loop.run_episode` returns it) per seed, None for non-members."""
        n, task = self.n, self.task
        members = np.ones(n, dtype=bool) if members is None else np.asarray(members, bool)
        idx = np.flatnonzero(members).tolist()
        seeds = [episode_seed(s, episode) for s in self.seeds]
        obs, depth = self.group.reset(seeds, members)
        norm = self.parts[0].normalize
        s = norm(obs)
        for k in idx:
            self.explorers[k].reset_noise()
        if self.params is None:
            self.policy.load(self._policies)
        else:  # Explorer.reset_episode: pi_tilde from the current actors
            self.params.perturb(members)
            self.policy.set(self.params.fold(), self.params.bounds())
        k_max = task.k_max
        if self.ou is not None:
            self.ou.load(members, int(k_max))
        t_max = int(k_max)
        o_buf = np.zeros((t_max, n, s.shape[1]), np.float32)
        a_buf = np.zeros((t_max, n, 6), np.float32)
        r_buf = np.zeros((t_max, n))
        n_buf = np.zeros((t_max, n, s.shape[1]), np.float32)
        d_buf = np.zeros((t_max, n), dtype=bool)
        peak_f, peak_m = np.zeros(n), np.zeros(n)
        length = np.zeros(n, dtype=np.int64)
        end: dict[str, np.ndarray] = {}
        active = members.copy()
        t = 0
        while True:
            a = self.policy(s)
            if self.ou is not None:
                a = np.clip(a + self.ou.sample(active), -self.bound, self.bound).astype(np.float32)
            obs, r, terminated, truncated, info = self.group.step(
                a, active, depth if self.feedback else None
            )
            s_next = norm(obs)
            o_buf[t], a_buf[t], r_buf[t], n_buf[t], d_buf[t] = s, a, r, s_next, terminated
            if self.feedback:  # Eq. 12: r_t against the expert's reward estimated from step t-1
                r_t = self.reward.step_part_each(
                    r, info["success"], info["steps"], k_max, info["failed"]
                )
                self.ou.feedback(  # type: ignore[union-attr]
                    info["expert_action"],
                    info["executed_action"],
                    r_t,
                    info["expert_reward"],
                    active,
                )
            peak_f = np.where(active, np.maximum(peak_f, info["f_max"]), peak_f)
            peak_m = np.where(active, np.maximum(peak_m, info["m_max"]), peak_m)
            depth = np.where(active, info["depth"], depth)
            s = s_next
            t += 1
            done = active & (terminated | truncated)
            if done.any():
                for key in ("steps", "success", "reason_code"):
                    end.setdefault(key, np.zeros(n, dtype=np.asarray(info[key]).dtype))
                    end[key][done] = info[key][done]
                length[done] = t
                active = active & ~done
                if not active.any():
                    break
        if self.ou is not None:
            self.ou.store(members)
        rows: list[dict | None] = [None] * n
        returns, batches, thresholds = {}, {}, {}
        for k in idx:  # run_episode's end: replay, then the explorer's end of episode
            p, explorer, t_k = self.parts[k], self.explorers[k], int(length[k])
            p.replay.add(
                o_buf[:t_k, k], a_buf[:t_k, k], r_buf[:t_k, k], n_buf[:t_k, k], d_buf[:t_k, k]
            )
            rewards = r_buf[:t_k, k].tolist()
            returns[k] = float(sum(rewards))
            steps, success = int(end["steps"][k]), bool(end["success"][k])
            r1 = 1.0 - steps / self.task.k_max if success else 0.0
            batch = self.batch_size
            if len(p.replay) >= batch:
                batches[k] = p.replay.sample(batch, p.sample_rng).obs
            if self.params is None:
                explorer.end_episode(rewards, r1, batches.get(k))
            else:  # Explorer.end_episode for all seeds at once (below)
                thresholds[k] = explorer.param_rule.threshold(rewards, r1)  # type: ignore[union-attr]
                if k not in batches:
                    explorer.d_p = math.nan
        if self.params is not None and batches:
            self._param_feedback(batches, thresholds)
        for k in idx:
            rows[k] = {
                "steps": int(end["steps"][k]),
                "success": bool(end["success"][k]),
                "reason": REASONS[int(end["reason_code"][k])],
                "return": returns[k],
                "peak_force": float(peak_f[k]),
                "peak_moment": float(peak_m[k]),
                "final_depth": float(depth[k]),
                **self.explorers[k].stats(),
            }
        return rows

    def _param_feedback(self, batches: dict[int, np.ndarray], thresholds: dict[int, float]) -> None:
        """The rest of :meth:`Explorer.end_episode` for the seeds with a replay batch: a fresh
        perturbation, its distance d_p to the actor on the batch (Eq. 18), the sigma rule."""
        assert self.params is not None
        has = np.zeros(self.n, dtype=bool)
        has[list(batches)] = True
        self.params.perturb(has)
        obs = np.zeros((self.n, *next(iter(batches.values())).shape), np.float32)
        for k, b in batches.items():
            obs[k] = b
        self.policy.set(self.params.fold(), self.params.bounds())
        self._actor_policy.load(self._policies)
        d_p = param_distance_each(self._actor_policy(obs), self.policy(obs))
        for k in batches:
            explorer = self.explorers[k]
            explorer.d_p = float(d_p[k])
            explorer.param_rule.update(explorer.d_p, thresholds[k])  # type: ignore[union-attr]

    # ------------------------------------------------------------------ one update round
    def update_round(
        self, updates: int, warmup: int, members: np.ndarray | None = None
    ) -> list[tuple[int, dict[str, float]]]:
        """:func:`mddpg.runs.loop.update_round` for every member seed at once: ``updates``
        stacked updates of the seeds whose replay holds ``max(warmup, batch)``; (count, mean
        losses) per seed. Non-finite losses raise ``FloatingPointError`` naming the seed."""
        n, batch = self.n, self.batch_size
        members = np.ones(n, dtype=bool) if members is None else np.asarray(members, bool)
        need = max(warmup, batch)
        ready = members & np.array([len(p.replay) >= need for p in self.parts])
        if updates == 0 or not ready.any():
            return [(0, {}) for _ in range(n)]
        cfg = self.agents[0].cfg.net
        # seed-major (S, batch, ...) arrays, each seed's replay sampled into its rows (the
        # rows of seeds that are not ready stay zero); the update reads them as (batch, S, ...)
        rows = Batch(
            np.zeros((n, batch, cfg.obs_dim), np.float32),
            np.zeros((n, batch, cfg.act_dim), np.float32),
            np.zeros((n, batch), np.float32),
            np.zeros((n, batch, cfg.obs_dim), np.float32),
            np.zeros((n, batch), np.float32),
        )
        stacked = StackedBatch(*(np.swapaxes(getattr(rows, f), 0, 1) for f in BATCH_FIELDS))
        samplers = [
            (p.replay, p.sample_rng, Batch(*(getattr(rows, f)[k] for f in BATCH_FIELDS)))
            for k, p in enumerate(self.parts)
            if ready[k]
        ]
        history = np.zeros((updates, n, 3))
        for u in range(updates):
            for replay, rng, out in samplers:
                replay.sample_into(batch, rng, out)
            history[u] = self.stacked.update(stacked, ready)
        self.stacked.export_actors(self.agents)
        out: list[tuple[int, dict[str, float]]] = []
        for k in range(n):
            if not ready[k]:
                out.append((0, {}))
                continue
            losses = {
                key: float(np.mean(history[:, k, j].tolist()))
                for j, key in enumerate(("critic_loss", "actor_loss", "q_mean"))
            }
            if not all(math.isfinite(v) for v in losses.values()):
                raise FloatingPointError(
                    f"seed {self.seeds[k]}: the losses are not finite ({losses}); lower the "
                    "learning rates"
                )
            out.append((updates, losses))
        return out


def lockstep_train_loop(
    ls: Lockstep,
    schedule: Schedule,
    sinks: Sequence[MetricsSink],
    starts: Sequence[int],
    wall_offsets: Sequence[float],
    on_checkpoint: Callable[[int, float, np.ndarray], None] | None = None,
    progress: Any = None,
) -> list[float]:
    """:func:`mddpg.runs.loop.train_loop` for S seeds in lockstep; returns each seed's wall
    time (s).

    Seed ``k`` trains episodes ``starts[k] .. schedule.episodes - 1`` (seeds resumed from
    checkpoints at different episodes first catch up: an episode runs the seeds that have not
    done it yet), writing its rows to ``sinks[k]``; ``wall_offsets[k]`` is its clock before.
    ``on_checkpoint(episodes_done, elapsed, members)`` (``elapsed``: seconds since this call
    began) is called every ``checkpoint_every`` episodes, not at the end; ``members`` (bool
    (S,)) are the seeds that trained that episode. ``progress`` is a
    tqdm-like bar over episodes, its postfix the mean over seeds of the last 100 episodes.
    """
    n = ls.n
    starts_arr = np.asarray(starts, dtype=np.int64)
    recent: list[deque[dict[str, Any]]] = [deque(maxlen=100) for _ in range(n)]
    began = time.perf_counter()
    offsets = np.asarray(wall_offsets, dtype=float)
    for ep in range(int(starts_arr.min(initial=schedule.episodes)), schedule.episodes):
        members = starts_arr <= ep
        rows = ls.episode(ep, members)
        rounds: list[tuple[int, dict[str, float]]] = [(0, {}) for _ in range(n)]
        if (ep + 1) % schedule.updates_every == 0:
            try:
                rounds = ls.update_round(schedule.updates, schedule.warmup, members)
            except FloatingPointError as exc:
                raise FloatingPointError(f"episode {ep}: {exc}") from None
        elapsed = time.perf_counter() - began
        for k in np.flatnonzero(members).tolist():
            row = rows[k]
            assert row is not None
            n_updates, losses = rounds[k]
            row.update(
                episode=ep,
                updates=n_updates,
                wall_time=offsets[k] + elapsed,
                critic_loss=losses.get("critic_loss", math.nan),
                actor_loss=losses.get("actor_loss", math.nan),
            )
            sinks[k].write(row)
            recent[k].append(row)
        if progress is not None:
            _show(progress, recent, members)
        done = ep + 1
        final = done == schedule.episodes
        if on_checkpoint is not None and done % schedule.checkpoint_every == 0 and not final:
            on_checkpoint(done, float(elapsed), members)
    elapsed = time.perf_counter() - began
    return [float(o + elapsed) for o in offsets]


def _show(progress: Any, recent: list[deque[dict[str, Any]]], members: np.ndarray) -> None:
    rows = [r for q in recent for r in q]
    last = [q[-1] for q in recent if q]
    sigmas = [r["ou_sigma"] if not math.isnan(r["ou_sigma"]) else r["param_sigma"] for r in last]
    progress.set_postfix(
        success=f"{np.mean([r['success'] for r in rows]):.0%}",
        steps=f"{np.mean([r['steps'] for r in rows]):.1f}",
        sigma=f"{np.mean(sigmas):.3g}",
        seeds=int(members.sum()),
        refresh=False,
    )
    progress.update(1)
