"""The batched pieces of the lockstep loop against their one-seed counterparts, bit for bit:
rewards of N points, the stacked policy, the OU noise and its feedback, parameter noise."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.networks import StackedPolicy, folded_policy
from mddpg.config import RULES_DIR
from mddpg.envs import StepData
from mddpg.exploration import StepFeedback, make_exploration, parse_bounds
from mddpg.exploration.batched import (
    OUStack,
    ParamNoiseStack,
    distance_each,
    param_distance_each,
)
from mddpg.fuzzy import load_rule_system
from mddpg.rewards import FuzzyReward, TimeForceReward, TimeReward
from mddpg.rewards.fuzzy import PointwiseBatch

BOUNDS = RULES_DIR / "exploration" / "paper.yaml"


def _points(n: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    depth = rng.uniform(-5, 45, n)
    dz = rng.uniform(-0.5, 3.0, n)
    force = rng.uniform(-1, 130, n)
    moment = rng.uniform(-0.2, 7.0, n)
    depth[:10] = [0, 10, 20, 30, 40, 0, 10, 20, 30, 40]  # on breakpoints
    dz[:5] = [0.0, 0.6, 1.2, 1.8, 2.4]
    force[:3] = [25.0, 50.0, 100.0]
    return depth, dz, force, moment


@pytest.mark.parametrize("table", ["paper", "authors_code"])
def test_fuzzy_points_equal_the_one_point_path(table: str) -> None:
    reward = FuzzyReward(RULES_DIR / "reward" / f"{table}.yaml")
    assert reward._points is not None
    d, z, f, m = _points(3000)
    got = reward.at_each(d, z, f, m, 40.0)
    expected = [
        reward.at(float(a), float(b), float(c), float(e), 40.0)
        for a, b, c, e in zip(d, z, f, m, strict=True)
    ]
    np.testing.assert_array_equal(got, expected)
    batched = reward.at(d, z, f, m, 40.0)  # the library's batched path rounds differently
    assert np.abs(batched - got).max() < 1e-12
    mask = np.arange(3000) % 3 == 0
    masked = reward.at_each(d, z, f, m, 40.0, mask)
    np.testing.assert_array_equal(masked[mask], got[mask])
    assert not masked[~mask].any()


def test_fuzzy_points_fall_back_for_curves_and_raise_mode() -> None:
    """Tables the vectorised pass does not cover are evaluated point by point (same numbers)."""
    from dataclasses import replace

    import yaml

    raw = load_rule_system(RULES_DIR / "reward" / "paper.yaml")
    assert PointwiseBatch.build(replace(raw, out_of_range="raise")) is None
    table = yaml.safe_load((RULES_DIR / "reward" / "paper.yaml").read_text())
    table["variables"]["depth"]["terms"]["N"] = {"gauss": [20.0, 5.0]}
    reward = FuzzyReward(load_rule_system(table))
    assert reward._points is None
    d, z, f, m = _points(100, 5)
    expected = [
        reward.at(float(a), float(b), float(c), float(e), 40.0)
        for a, b, c, e in zip(d, z, f, m, strict=True)
    ]
    np.testing.assert_array_equal(reward.at_each(d, z, f, m, 40.0), expected)


@pytest.mark.parametrize("reward", [TimeReward(), TimeForceReward(failure_penalty=5.0)])
def test_each_and_step_part_each_equal_single_env_calls(reward) -> None:
    d, z, f, m = _points(200, 1)
    n = len(d)
    rng = np.random.default_rng(2)
    success, failed = rng.random(n) < 0.3, rng.random(n) < 0.2
    steps = rng.integers(1, 51, n)
    step = StepData(
        d,
        z,
        f,
        m,
        success,
        failed,
        steps,
        50,
        40.0,
        np.zeros((n, 6)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
    )
    got = reward.each(step)
    for k in range(n):
        one = StepData(
            *(np.array([x[k]]) for x in step[:7]),
            50,
            40.0,
            np.zeros((1, 6)),
            np.zeros((1, 3)),
            np.zeros((1, 3)),
        )
        assert got[k] == float(reward(one)[0])
        assert reward.step_part_each(got, success, steps, 50, failed)[k] == reward.step_part(
            got[k], bool(success[k]), int(steps[k]), 50, bool(failed[k])
        )
    mask = rng.random(n) < 0.5
    np.testing.assert_array_equal(reward.each(step, mask)[mask], got[mask])
    assert not reward.each(step, mask)[~mask].any()


def test_stacked_policy_equals_each_folded_policy() -> None:
    agents = [DDPG(DDPGConfig(), seed=k) for k in range(5)]
    policies = [folded_policy(a.actor) for a in agents]
    stacked = StackedPolicy()
    stacked.load(policies)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, (5, 12)).astype(np.float32)
    got = stacked(obs)
    assert got.dtype == np.float32 and got.shape == (5, 6)
    for k in range(5):
        np.testing.assert_array_equal(got[k], policies[k](obs[k]))
    batch = rng.uniform(-1, 1, (5, 64, 12)).astype(np.float32)
    got = stacked(batch)
    for k in range(5):
        np.testing.assert_array_equal(got[k], policies[k](batch[k]))


def _explorers(kind: str, n: int) -> tuple[list, list]:
    """Two identical sets of explorers (one for the batched code, one for the reference)."""
    out = []
    for _ in range(2):
        agents = [DDPG(DDPGConfig(), seed=k) for k in range(n)]
        out.append(
            [
                make_exploration(
                    kind,
                    BOUNDS_TABLE,
                    actor=a.actor,
                    action_bound=0.2,
                    gamma=0.95,
                    rng=np.random.default_rng(10 + k),
                    snapshot=folded_policy,
                )
                for k, a in enumerate(agents)
            ]
        )
    return out[0], out[1]


BOUNDS_TABLE = parse_bounds(__import__("yaml").safe_load(BOUNDS.read_text()))


def test_ou_stack_and_feedback_equal_each_explorer() -> None:
    n = 4
    batched, reference = _explorers("feedback_ou", n)
    stack = OUStack(batched)
    rng = np.random.default_rng(3)
    for e in reference + batched:
        e.reset_episode()
    stack.load(None, steps=6)
    active = np.ones(n, dtype=bool)
    for t in range(5):
        if t == 3:
            active[1] = False  # seed 1's episode ended
        noise = stack.sample(active)
        expert, executed = rng.normal(0, 0.3, (n, 6)), rng.normal(0, 0.3, (n, 6))
        r, r_e = rng.uniform(-1, 0, n), rng.uniform(-1, 0, n)
        stack.feedback(expert, executed, r, r_e, active)
        for k in np.flatnonzero(active):
            np.testing.assert_array_equal(noise[k], reference[k].noise())
            fb = StepFeedback(expert[k].tolist(), executed[k].tolist(), float(r[k]), float(r_e[k]))
            reference[k].after_step(fb)
    stack.store()
    for a, b in zip(reference, batched, strict=True):
        sa, sb = a.state_dict(), b.state_dict()
        np.testing.assert_array_equal(sa["noise"]["x"], sb["noise"]["x"])
        np.testing.assert_array_equal(sa["noise"]["mu"], sb["noise"]["mu"])
        assert sa["noise"]["sigma"] == sb["noise"]["sigma"]
        assert sa["noise"]["rng"] == sb["noise"]["rng"]  # rewound to the used draws
        assert sa["noise_rule"] == sb["noise_rule"]


def test_distances_equal_the_single_formulas() -> None:
    from mddpg.exploration import action_distance

    rng = np.random.default_rng(4)
    e, x = rng.normal(size=(50, 6)), rng.normal(size=(50, 6))
    got = distance_each(e, x)
    for k in range(50):
        assert got[k] == action_distance(e[k].tolist(), x[k].tolist())
    a = rng.normal(size=(3, 64, 6)).astype(np.float32)
    p = rng.normal(size=(3, 64, 6)).astype(np.float32)
    d = param_distance_each(a, p)
    for k in range(3):
        diff = a[k].astype(np.float64) - p[k]
        assert d[k] == float(np.sqrt(np.mean(diff * diff)))


def test_param_noise_stack_equals_each_perturbed_actor() -> None:
    n = 3
    batched, reference = _explorers("feedback_param", n)
    stack = ParamNoiseStack(batched)
    members = np.array([True, False, True])
    stack.perturb(members)
    for k in np.flatnonzero(members):
        reference[k].perturbed.perturb(reference[k].param_rule.sigma)
    layers = stack.fold()
    for k in np.flatnonzero(members):
        expected = reference[k].perturbed.snapshot.current()
        for (w, b), (we, be) in zip(layers, expected, strict=True):
            np.testing.assert_array_equal(w[k], we)
            np.testing.assert_array_equal(b[k, 0], be)
        assert (
            reference[k]
            .perturbed.generator.get_state()
            .equal(batched[k].perturbed.generator.get_state())
        )
    stack.write_back(members)
    for k in np.flatnonzero(members):
        a = reference[k].perturbed.perturbed.state_dict()
        b = batched[k].perturbed.perturbed.state_dict()
        assert all(torch.equal(a[key], b[key]) for key in a)
    bounds = [reference[k].perturbed.snapshot.bound for k in np.flatnonzero(members)]
    np.testing.assert_array_equal(stack.bounds()[members, 0, 0], bounds)
