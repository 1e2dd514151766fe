"""The exploration of S explorers as arrays and stacked tensors (parallel seeds in lockstep).

:class:`OUStack` holds the OU processes of S :class:`~mddpg.exploration.explorer.Explorer` s
for one episode and :meth:`OUStack.feedback` applies Eqs. 11-14 to all of them; both give each
seed exactly the numbers its own :class:`~mddpg.exploration.ou.OUNoise` and
:class:`~mddpg.exploration.feedback.ActionNoiseFeedback` would (each seed draws from its own
generator, the arithmetic is the same elementwise, and the transcendental functions (the
sigmoid of Eq. 13, the tanh of Eq. 14) are evaluated per seed with :mod:`math`, as the single
rule does, because numpy's vectorised ``exp``/``tanh`` may round differently).

Use: :meth:`OUStack.load` after every explorer's ``reset_episode()``, :meth:`OUStack.sample`
per step, :meth:`OUStack.feedback` after the step, :meth:`OUStack.store` at the end of the
episode (before ``end_episode`` and ``stats``).

:class:`ParamNoiseStack` does the per-episode work of parameter noise for S explorers: the
perturbation of Eq. 15 (each seed's own torch generator, the same ``add_`` per tensor), the
folded snapshot of the S perturbed actors for acting (one batched fold instead of S), the
distance d_p of Eq. 18 and the sigma rule (Eqs. 16-20), with the numbers of
:meth:`Explorer.reset_episode` and :meth:`Explorer.end_episode`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

from mddpg.exploration.bounds import ActionNoiseBounds
from mddpg.exploration.explorer import Explorer
from mddpg.exploration.feedback import DZ, _sigmoid
from mddpg.exploration.param_noise import _perturbable

__all__ = ["OUStack", "ParamNoiseStack", "distance_each", "param_distance_each"]


def distance_each(expert: np.ndarray, executed: np.ndarray) -> np.ndarray:
    """d_s of Eq. 11 for S rows ``(S, N)`` -> ``(S,)``: the components' squares added left to
    right (the order of :func:`~mddpg.exploration.feedback.action_distance`), then the root of
    their mean."""
    d = np.asarray(expert, np.float64) - np.asarray(executed, np.float64)
    sq = d * d
    total = sq[:, 0].copy()
    for i in range(1, sq.shape[1]):
        total += sq[:, i]
    return np.sqrt(total / sq.shape[1])


def param_distance_each(actor: np.ndarray, perturbed: np.ndarray) -> np.ndarray:
    """d_p of Eq. 18 per seed: ``actor`` and ``perturbed`` actions (S, n, act_dim) float32 of
    the same states; entry ``k`` as :meth:`PerturbedActor.distance` computes it (the mean of
    each seed's contiguous (n, act_dim) block)."""
    diff = actor.astype(np.float64) - perturbed
    sq = diff * diff
    return np.array([math.sqrt(float(np.mean(sq[k]))) for k in range(len(sq))])


class OUStack:
    """The OU noise (and its feedback rule, if any) of S explorers as ``(S, size)`` arrays.

    All explorers must have OU noise; their feedback rules (Eqs. 11-14) are all present or all
    absent, with equal bounds.
    """

    def __init__(self, explorers: Sequence[Explorer]) -> None:
        noises = [e.noise for e in explorers]
        if any(n is None for n in noises):
            raise ValueError("OUStack needs explorers with OU noise")
        rules = [e.noise_rule for e in explorers]
        if len({r is None for r in rules}) != 1:
            raise ValueError("OUStack needs the feedback rule in all explorers or in none")
        self.explorers = list(explorers)
        self.noises = noises
        self.rules = rules
        self.bounds: ActionNoiseBounds | None = None if rules[0] is None else rules[0].bounds
        if self.bounds is not None and any(r.bounds != self.bounds for r in rules):
            raise ValueError("OUStack needs equal feedback bounds in all explorers")
        n0 = noises[0]
        if any((n.size, n.theta, n.dt) != (n0.size, n0.theta, n0.dt) for n in noises):
            raise ValueError("OUStack needs OU noises of equal size, theta and dt")
        s = len(noises)
        self.x = np.zeros((s, n0.size))
        self.mu = np.zeros((s, n0.size))
        self.sigma = np.zeros(s)
        self.d_s = np.full(s, math.nan)
        self.dr = np.full(s, math.nan)
        self._z = np.zeros((s, 0, n0.size))
        self._used = np.zeros(s, dtype=np.int64)
        self._saved: dict[int, dict] = {}
        self._coef = -n0.theta * n0.dt  # as OUNoise.__call__ groups it
        self._sqrt_dt = math.sqrt(n0.dt)

    def load(self, members: np.ndarray | None = None, steps: int = 0) -> None:
        """Gather the OU states (after the explorers' ``reset_episode``). With ``steps`` > 0,
        each member's normals for up to ``steps`` calls are drawn now in one call (the same
        numbers as one ``standard_normal(size)`` per call); :meth:`store` then rewinds its
        generator to where exactly the used calls leave it."""
        size = self.x.shape[1]
        self._z = np.zeros((len(self.noises), max(steps, 0), size))
        self._used = np.zeros(len(self.noises), dtype=np.int64)
        self._saved: dict[int, dict] = {}
        for k in self._rows(members):
            n = self.noises[k]
            self.x[k], self.mu[k], self.sigma[k] = n._x, n.mu, n.sigma
            rule = self.rules[k]
            if rule is not None:
                self.d_s[k], self.dr[k] = rule.d_s, rule.dr
            if steps > 0:
                self._saved[k] = n.rng.bit_generator.state
                self._z[k] = n.rng.standard_normal((steps, size))

    def store(self, members: np.ndarray | None = None) -> None:
        """Write the states back into the explorers' noises and rules."""
        for k in self._rows(members):
            n = self.noises[k]
            n._x[:] = self.x[k]
            n.mu[:] = self.mu[k]
            n.sigma = float(self.sigma[k])
            rule = self.rules[k]
            if rule is not None:
                rule.d_s, rule.dr = float(self.d_s[k]), float(self.dr[k])
            if k in self._saved:  # as if only the used calls had drawn
                n.rng.bit_generator.state = self._saved[k]
                n.rng.standard_normal((int(self._used[k]), n.size))
        self._saved = {}

    def _rows(self, mask: np.ndarray | None) -> list[int]:
        return list(range(len(self.noises))) if mask is None else np.flatnonzero(mask).tolist()

    def sample(self, active: np.ndarray) -> np.ndarray:
        """One OU step of the ``active`` seeds: ``mu + x`` (S, size); rows of the others 0.

        Each seed draws ``standard_normal(size)`` from its own noise's generator, as
        :meth:`OUNoise.__call__` does.
        """
        out = np.zeros_like(self.x)
        rows = np.flatnonzero(active)
        if rows.size == 0:
            return out
        used = self._used[rows]
        if self._saved and np.all(used < self._z.shape[1]):  # pre-drawn (load with steps)
            z = self._z[rows, used]
            self._used[rows] += 1
        else:
            if self._saved:
                raise RuntimeError("OUStack: more steps than load(steps=...) drew normals for")
            z = np.stack([self.noises[k].rng.standard_normal(self.noises[k].size) for k in rows])
        scale = (self.sigma[rows] * self._sqrt_dt)[:, None]
        x = self.x[rows]
        x += self._coef * x + scale * z
        self.x[rows] = x
        out[rows] = self.mu[rows] + x
        return out

    def feedback(
        self,
        expert: np.ndarray,
        executed: np.ndarray,
        reward: np.ndarray,
        expert_reward: np.ndarray,
        active: np.ndarray,
    ) -> None:
        """Eqs. 11-14 for the ``active`` seeds (as :meth:`ActionNoiseFeedback.update`):
        ``expert`` a_e and ``executed`` a_tilde (S, 6) (mm, deg), ``reward`` r_t and
        ``expert_reward`` r_e (S,)."""
        b = self.bounds
        if b is None:
            return
        rows = np.flatnonzero(active)
        if rows.size == 0:
            return
        e, x = expert[rows], executed[rows]
        d_s = distance_each(e, x)
        dr = np.asarray(reward, np.float64)[rows] - np.asarray(expert_reward, np.float64)[rows]
        s = np.array([_sigmoid(v) for v in (dr / (d_s + 1.0)).tolist()])
        if b.sigma_rule == "centred":
            sigma = self.sigma[rows] - b.b_sigma * (s - 0.5)
        else:
            sigma = self.sigma[rows] - b.b_sigma * s
        self.sigma[rows] = np.minimum(np.maximum(sigma, b.sigma_min), b.sigma_max)
        dz_e, dz_t = e[:, DZ].tolist(), x[:, DZ].tolist()
        mu = np.zeros((rows.size, self.mu.shape[1]))
        mu[:, DZ] = [
            b.b_mu * float(np.sign(ze)) * math.tanh(ze - zt)
            for ze, zt in zip(dz_e, dz_t, strict=True)
        ]
        self.mu[rows] = mu
        self.d_s[rows], self.dr[rows] = d_s, dr


class ParamNoiseStack:
    """The perturbed actors of S explorers with parameter noise as stacked tensors.

    Holds, per parameter and buffer of the actor, a ``(S, *shape)`` tensor (row ``k``: seed
    ``k``'s perturbed actor). :meth:`perturb` is :meth:`PerturbedActor.perturb` for the given
    seeds, :meth:`fold` the batch-norm folding of :class:`mddpg.agent.networks.FoldedPolicy`
    for all S at once (the same elementwise float64 operations, so the same layers),
    :meth:`end_episode` the second half of :meth:`Explorer.end_episode`. :meth:`write_back`
    copies a seed's perturbed actor into its :class:`PerturbedActor` module (what its
    checkpoint holds).
    """

    def __init__(self, explorers: Sequence[Explorer]) -> None:
        if any(e.perturbed is None or e.param_rule is None for e in explorers):
            raise ValueError("ParamNoiseStack needs explorers with parameter noise")
        self.explorers = list(explorers)
        self.actors = [e.perturbed for e in explorers]  # PerturbedActor
        module = self.actors[0].perturbed
        s = len(explorers)
        self.names = [n for n, _ in module.named_parameters()] + [
            n for n, _ in module.named_buffers()
        ]
        shapes = [t.shape for t in (*module.parameters(), *module.buffers())]
        dtypes = [t.dtype for t in (*module.parameters(), *module.buffers())]
        self.tensors = {
            name: torch.zeros((s, *shape), dtype=dt)
            for name, shape, dt in zip(self.names, shapes, dtypes, strict=True)
        }
        noisy = {id(p) for p in _perturbable(module)}
        self.noisy = [n for n, p in module.named_parameters() if id(p) in noisy]
        self._noisy_rows = [[self.tensors[n][k] for n in self.noisy] for k in range(s)]
        self._valid = np.zeros(s, dtype=bool)  # rows perturbed at least once
        self.blocks = [
            (
                f"body.{i}.0",
                f"body.{i}.1" if len(block) == 3 else None,
                float(block[1].eps) if len(block) == 3 else 0.0,
            )
            for i, block in enumerate(module.body)
        ]

    @torch.no_grad()
    def perturb(self, members: np.ndarray) -> None:
        """Eq. 15 for the ``members``: row ``k`` <- seed ``k``'s actor, then N(0, sigma_k^2) on
        its non-normalisation parameters from its generator (sigma_k its rule's sigma)."""
        idx = np.flatnonzero(members).tolist()
        if not idx:
            return
        self._valid[idx] = True
        everyone = len(idx) == len(self.actors)
        for i, name in enumerate(self.names):  # pi_tilde <- pi (copies, one op per tensor)
            sources = [self.actors[k]._sources[i] for k in idx]
            if everyone:
                torch.stack(sources, out=self.tensors[name])
            else:
                self.tensors[name][idx] = torch.stack(sources)
        for k in idx:
            generator = self.actors[k].generator
            sigma = self.explorers[k].param_rule.sigma  # type: ignore[union-attr]
            for p in self._noisy_rows[k]:  # as PerturbedActor.perturb: same draws, same add_
                p.add_(torch.randn(p.shape, generator=generator), alpha=sigma)

    @torch.no_grad()
    def fold(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The folded float64 layers of the S perturbed actors: ``[(W (S, in, out), b (S, 1,
        out)), ...]`` (row ``k`` equals ``FoldedPolicy(actor_k).layers`` bit for bit)."""
        t = self.tensors
        layers = []
        for lin, bn, eps in self.blocks:
            w = t[f"{lin}.weight"].double()
            b = t[f"{lin}.bias"].double()
            if bn is not None:
                scale = t[f"{bn}.weight"].double() / torch.sqrt(
                    t[f"{bn}.running_var"].double() + eps
                )
                w = w * scale[:, :, None]
                b = (b - t[f"{bn}.running_mean"].double()) * scale + t[f"{bn}.bias"].double()
            layers.append((w.transpose(1, 2).numpy().copy(), b.numpy()[:, None, :].copy()))
        w_out, b_out = t["out.weight"].double(), t["out.bias"].double()
        layers.append((w_out.transpose(1, 2).numpy().copy(), b_out.numpy()[:, None, :].copy()))
        return layers

    def bounds(self) -> np.ndarray:
        """The actors' action bounds b, (S, 1, 1) float64."""
        return self.tensors["action_bound"].double().numpy()[:, None, None].copy()

    def write_back(self, members: np.ndarray | None = None) -> None:
        """Copy rows into the seeds' :class:`PerturbedActor` modules (default: every row
        :meth:`perturb` has filled)."""
        with torch.no_grad():
            mask = self._valid if members is None else np.asarray(members, bool) & self._valid
            rows = np.flatnonzero(mask).tolist()
            for k in rows:
                targets = [
                    *self.actors[k].perturbed.parameters(),
                    *self.actors[k].perturbed.buffers(),
                ]
                for target, name in zip(targets, self.names, strict=True):
                    target.copy_(self.tensors[name][k])
