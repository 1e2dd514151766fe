"""``objective=steps`` (hand-computed IQM) and the Optuna tuning config, run for real."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from mddpg.runs.objective import episode_costs, steps_objective


def _metrics(path, steps, success):
    lines = ["episode,steps,success"] + [
        f"{i},{s},{int(ok)}" for i, (s, ok) in enumerate(zip(steps, success, strict=True))
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_failures_cost_twice_k_max_and_only_the_last_episodes_count(tmp_path):
    m = _metrics(tmp_path / "m.csv", [50, 10, 20, 30], [False, True, False, True])
    np.testing.assert_array_equal(episode_costs(m, k_max=50, last=3), [10.0, 100.0, 30.0])


def test_iqm_pools_the_seeds(tmp_path):
    a = _metrics(tmp_path / "a.csv", [10, 12, 14, 16], [True] * 4)
    b = _metrics(tmp_path / "b.csv", [18, 20, 22, 5], [True, True, True, False])
    # pooled costs 10 12 14 16 18 20 22 100 -> the middle half 14 16 18 20 -> 17
    assert steps_objective([a, b], k_max=50, last=4) == pytest.approx(17.0)


def test_empty_metrics_are_an_error(tmp_path):
    with pytest.raises(ValueError, match="no episodes"):
        episode_costs(_metrics(tmp_path / "e.csv", [], []), k_max=50)


@pytest.mark.slow
def test_optuna_tuning_runs_and_records_the_best_values(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    cmd = [
        sys.executable, "-m", "mddpg.train", "-m", "exp=tune_exploration", "seeds=1",
        "train.episodes=4", "train.updates_every=2", "train.updates=2", "train.warmup=16",
        "agent.batch_size=16", "eval.episodes=1", "train.tensorboard=false",
        "hydra.sweeper.n_trials=2", f"hydra.sweep.dir={tmp_path}",
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    result = yaml.safe_load((tmp_path / "optimization_results.yaml").read_text())
    assert set(result["best_params"]) == {
        "exploration_rules.action_noise.b_sigma",
        "exploration_rules.action_noise.b_mu",
        "exploration_rules.param_noise.update_rate",
        "exploration_rules.param_noise.epsilon",
    }
    assert 0.0005 <= result["best_params"]["exploration_rules.action_noise.b_sigma"] <= 0.05
    assert 1.0 <= result["best_value"] <= 100.0  # steps, or 2 K_max = 100 if all failed
