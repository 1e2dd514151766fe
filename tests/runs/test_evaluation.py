"""The test protocol's wiring: restored weights, normalised observations, the P controller row
from the zero revision, and the same start poses for every policy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mddpg.evaluate import evaluate_run
from mddpg.runs.compose import build
from mddpg.runs.evaluation import compare_with_p_controller, evaluate_policies, zero_policy
from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore
from mddpg.train import train

from .conftest import TINY, composed


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("run") / "run"
    train(composed([*TINY, "train.episodes=20", "train.updates=40"]), run)
    return run


class SpyAgent:
    """Records what the policy is given; acts like the wrapped agent."""

    def __init__(self, agent) -> None:
        self.agent, self.cfg, self.inputs = agent, agent.cfg, []

    def act(self, obs):
        self.inputs.append(np.array(obs))
        return self.agent.act(obs)


def test_mddpg_eval_restores_the_trained_weights(trained_run: Path, tmp_path: Path) -> None:
    """Catches: mddpg-eval building the parts but not loading the checkpoint (an untrained
    agent evaluated)."""
    got = evaluate_run(trained_run, 3, "random", 11, tmp_path / "a")
    state = load_checkpoint(trained_run / CHECKPOINT)
    parts = build(state["config"])
    untrained = compare_with_p_controller(parts, 3, 11, "random", tmp_path / "b")
    restore(parts, state)
    expected = compare_with_p_controller(parts, 3, 11, "random", tmp_path / "c")
    assert got == expected
    assert got["mddpg"]["mean_return"] != untrained["mddpg"]["mean_return"]
    assert (tmp_path / "a" / "eval_random_summary.csv").is_file()
    assert (tmp_path / "a" / "eval_random_forces.png").is_file()


def test_the_policy_gets_normalised_observations_and_p_controller_the_zero_revision(
    trained_run: Path, tmp_path: Path
) -> None:
    """Catches: raw instead of normalised observations given to the policy; the "P controller"
    row produced by the trained policy; policies given different start poses."""
    state = load_checkpoint(trained_run / CHECKPOINT)
    parts = build(state["config"])
    restore(parts, state)
    spy = SpyAgent(parts.agent)
    parts.agent = spy
    compare_with_p_controller(parts, 3, 7, "random", tmp_path)
    raw = evaluate_policies(parts.env, {"p": zero_policy}, 3, 7)["p"]
    n_mddpg_steps = sum(
        int(r.split(",")[5])
        for r in (tmp_path / "eval_episodes.csv").read_text().splitlines()[1:]
        if r.startswith("mddpg,")
    )
    assert len(spy.inputs) == n_mddpg_steps  # the P controller row never asked the policy
    assert all(np.abs(x).max() <= 1.0 for x in spy.inputs)
    first_raw = parts.env.reset(seed=7)[0]
    np.testing.assert_allclose(spy.inputs[0], parts.normalize(first_raw), rtol=1e-12)
    rows = (tmp_path / "eval_episodes.csv").read_text().splitlines()[1:]
    p_rows = [r.split(",") for r in rows if r.startswith("p_controller,")]
    assert [int(r[5]) for r in p_rows] == [t.steps for t in raw]
    assert [float(r[6]) for r in p_rows] == pytest.approx([t.ret for t in raw], rel=1e-5)


def test_every_policy_starts_from_the_same_poses(trained_run: Path) -> None:
    state = load_checkpoint(trained_run / CHECKPOINT)
    parts = build(state["config"])
    restore(parts, state)

    def trained(obs):
        return parts.agent.act(parts.normalize(obs))

    results = evaluate_policies(parts.env, {"a": trained, "b": zero_policy}, 4, 3)
    for ta, tb in zip(results["a"], results["b"], strict=True):
        assert ta.seed == tb.seed
        np.testing.assert_array_equal(ta.force[0], tb.force[0])
        assert ta.depth[0] == tb.depth[0]
    assert len({float(t.depth[0]) for t in results["a"]}) == 4  # different poses per episode


def test_evaluation_accepts_every_start_mode_and_an_exact_pose(
    trained_run: Path, tmp_path: Path
) -> None:
    pose = [0.0, 0.0, 159.0, 0.0, 0.0, 0.0]  # coaxial, tips 1 mm in
    exact = evaluate_run(trained_run, 2, "exact", 1, tmp_path / "x", pose)
    assert exact["p_controller"]["success_rate"] == 1.0
    rows = (tmp_path / "x" / "eval_exact_episodes.csv").read_text().splitlines()[1:]
    assert len(rows) == 4
    search = evaluate_run(trained_run, 2, "search", 1, tmp_path / "s")
    # rigid dual_peg: a search leaves tips on the faces, the P controller presses past the limit
    assert search["p_controller"]["success_rate"] == 0.0
    assert search["p_controller"]["peak_force"] > 150.0
    assert (tmp_path / "s" / "eval_search_forces.png").is_file()


def test_p_cache_reuses_the_p_controller_episodes_and_writes_the_same_files(
    trained_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Catches: a cached P controller row that differs from a computed one; the cache keyed
    without the start, count or seed (a wrong row reused); the PNG drawn with figure=False."""
    import mddpg.runs.evaluation as evaluation

    state = load_checkpoint(trained_run / CHECKPOINT)
    parts = build(state["config"])
    restore(parts, state)
    cache: dict = {}
    fresh = compare_with_p_controller(parts, 3, 11, "random", tmp_path / "a", p_cache=cache)
    assert list(cache) == [("random", 3, 11, None)]
    calls: list[set] = []
    real = evaluation.evaluate_policies

    def counting(env, policies, *a, **k):
        calls.append(set(policies))
        return real(env, policies, *a, **k)

    monkeypatch.setattr(evaluation, "evaluate_policies", counting)
    again = compare_with_p_controller(
        parts, 3, 11, "random", tmp_path / "b", p_cache=cache, figure=False
    )
    assert calls == [{"mddpg"}]  # the P controller came from the cache
    assert again == fresh
    for name in ("eval_episodes.csv", "eval_summary.csv"):
        assert (tmp_path / "b" / name).read_text() == (tmp_path / "a" / name).read_text()
    assert (tmp_path / "a" / "eval_forces.png").is_file()
    assert not (tmp_path / "b" / "eval_forces.png").exists()
    compare_with_p_controller(parts, 2, 11, "random", tmp_path / "c", p_cache=cache)
    compare_with_p_controller(parts, 3, 12, "random", tmp_path / "d", p_cache=cache)
    compare_with_p_controller(parts, 3, 11, "robustness", tmp_path / "e", p_cache=cache)
    assert calls[1:] == [{"mddpg"}, {"p_controller"}] * 3  # each a new key: computed
    assert len(cache) == 4
