"""SB3 TD3 and SAC trained as mddpg-train trains: the same episodes, schedule and run folder."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import yaml

from mddpg.baselines.config import check_sb3_config, without_sb3
from mddpg.baselines.sb3 import MODEL_FILE, fit, rows_callback
from mddpg.exploration.explorer import STAT_KEYS
from mddpg.runs.compose import build
from mddpg.runs.loop import METRIC_COLUMNS, Schedule, train_loop
from mddpg.schema import describe

from .conftest import TINY, composed


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open() as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


class ResetSpy:
    """Records the observation of every reset of ``env`` (mddpg-train's env)."""

    def __init__(self, env: Any) -> None:
        self.env, self.task, self.starts = env, env.task, []

    def reset(self, seed: int | None = None, options: Any = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.starts.append(obs.copy())
        return obs, info

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)


def mddpg_train_starts(cfg: dict, episodes: int) -> list[np.ndarray]:
    """The normalised start observations of mddpg-train's first ``episodes`` episodes."""
    parts = build(without_sb3(cfg))
    spy = ResetSpy(parts.env)
    parts.env = spy
    t = cfg["train"]
    schedule = Schedule(episodes, t["updates_every"], t["updates"], t["warmup"], 100, cfg["seed"])
    rows: list[dict] = []

    class Sink:
        def write(self, row: dict) -> None:
            rows.append(row)

    train_loop(parts, schedule, Sink())
    assert len(rows) == episodes
    return [parts.normalize(s) for s in spy.starts]


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_episodes_seeds_schedule_and_composition_are_mddpg_trains(algo: str) -> None:
    """A baseline that started other poses, dropped or added a transition, updated on another
    schedule or lost controller.mode would not be a comparison on the same task."""
    cfg = composed([*TINY, f"sb3.algo={algo}", "seed=5", "controller.mode=residual"])
    sb3, tables = check_sb3_config(cfg)
    parts = build(without_sb3(cfg))
    rows: list[dict] = []

    class Sink:
        def write(self, row: dict) -> None:
            rows.append(dict(row))

    done = fit(sb3, tables, parts, Sink())
    model = done.model
    # the same start of every episode as mddpg-train's, for the same seed
    ours = mddpg_train_starts(cfg, 4)
    for k in range(4):
        np.testing.assert_array_equal(done.recorder.starts[k], ours[k])
    # every step of the 4 episodes in replay, nothing more (the step SB3 takes after the last
    # episode is refused before it is stored)
    steps = [r["steps"] for r in rows]
    assert [r["episode"] for r in rows] == [0, 1, 2, 3]
    assert model.replay_buffer.size() == sum(steps)
    # an update round of 3 gradient steps after episodes 1 and 3, logged on their rows only
    assert [r["updates"] for r in rows] == [0, 3, 0, 3]
    assert model._n_updates == 6
    for r in rows:
        assert math.isfinite(r["critic_loss"]) == (r["updates"] > 0)
        assert r["wall_time"] >= 0
    assert rows[1]["wall_time"] <= rows[3]["wall_time"]
    # the composition of the config reaches the env SB3 steps, and SB3 acts in [-b, b]
    env = model.get_env().envs[0]
    assert env.unwrapped.action_map.mode == "residual"
    assert env.unwrapped is parts.env
    np.testing.assert_allclose(model.action_space.high, tables.controller.b)
    assert type(model).__name__.lower() == algo, describe(model)


@pytest.mark.slow
def test_a_sweep_of_td3_and_sac_writes_mddpg_trains_run_folders(tmp_path: Path) -> None:
    """``mddpg-train-sb3 -m sb3.algo=td3,sac``: two run folders the report reads like
    mddpg-train's (metrics.csv, .hydra/config.yaml, the evaluation files)."""
    sweep = tmp_path / "sweep"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mddpg.baselines.sb3",
            "-m",
            "sb3.algo=td3,sac",
            *TINY,
            "eval.extra_starts=[robustness]",
            f"hydra.sweep.dir={sweep}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    p_rows = []
    for num, algo in enumerate(("td3", "sac")):
        run = sweep / str(num)
        columns, rows = read_csv(run / "metrics.csv")
        assert tuple(columns) == METRIC_COLUMNS
        assert [int(r["episode"]) for r in rows] == [0, 1, 2, 3]
        assert [int(r["updates"]) for r in rows] == [0, 3, 0, 3]
        for r in rows:
            assert all(r[c] == "nan" for c in STAT_KEYS)
            assert (r["critic_loss"] == "nan") == (r["updates"] == "0")
            assert 1 <= int(r["steps"]) <= 50 and r["success"] in ("0", "1")
        config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        assert config["sb3"]["algo"] == algo and config["seed"] == 0
        assert config["train"]["episodes"] == 4
        for prefix in ("eval", "eval_robustness"):
            _, summary = read_csv(run / f"{prefix}_summary.csv")
            assert [s["policy"] for s in summary] == [algo, "p_controller"]
            _, episodes = read_csv(run / f"{prefix}_episodes.csv")
            assert len(episodes) == 4  # 2 episodes x 2 policies
            assert (run / f"{prefix}_forces.png").is_file()
        p_rows.append(summary[1])
        assert (run / MODEL_FILE).is_file() and (run / "curves.png").is_file()
        assert f"sb3 {algo}: task=dual_peg" in (run / "config_summary.txt").read_text()
    assert p_rows[0] == p_rows[1]  # the same start poses and noise for both runs


def test_a_rounds_losses_go_on_its_last_row_and_a_non_finite_loss_stops_the_run() -> None:
    """The row logic on a stand-in model: losses of the round after an episode on that row
    only, a loss SB3 did not log this round (TD3's delayed actor) NaN, a NaN loss an error,
    and the step after the last episode refused."""
    recorder = SimpleNamespace(rows=[])
    rows: list[dict] = []

    class Sink:
        def write(self, row: dict) -> None:
            rows.append(dict(row))

    logged: dict[str, float] = {}
    cb = rows_callback(recorder, Sink(), episodes=4, progress=None)
    cb.init_callback(SimpleNamespace(_n_updates=0, num_timesteps=0, logger=SimpleNamespace(
        name_to_value=logged)))  # fmt: skip
    cb.on_training_start({}, {})
    for ep in (0, 1):
        recorder.rows.append({"episode": ep, "steps": 10, "success": True})
        assert cb.on_step()
    cb.model._n_updates = 3
    logged.update({"train/critic_loss": 0.5, "train/actor_loss": -1.0})
    cb.on_rollout_start()
    assert [r["updates"] for r in rows] == [0, 3]
    assert (rows[1]["critic_loss"], rows[1]["actor_loss"]) == (0.5, -1.0)
    assert math.isnan(rows[0]["critic_loss"]) and math.isnan(rows[0]["actor_loss"])
    assert rows[0]["wall_time"] <= rows[1]["wall_time"]
    for ep in (2, 3):
        recorder.rows.append({"episode": ep, "steps": 10, "success": False})
        assert cb.on_step()  # the step that ends the last episode is kept...
    assert not cb.on_step()  # ...the next one is refused (never stored)
    cb.model._n_updates = 6
    logged["train/critic_loss"] = 0.25  # no actor loss this round
    cb.on_rollout_start()
    assert [r["updates"] for r in rows] == [0, 3, 0, 3]
    assert rows[3]["critic_loss"] == 0.25 and math.isnan(rows[3]["actor_loss"])

    bad = rows_callback(SimpleNamespace(rows=recorder.rows[:2]), Sink(), 4, None)
    bad.init_callback(SimpleNamespace(_n_updates=3, num_timesteps=0, logger=SimpleNamespace(
        name_to_value={"train/critic_loss": math.nan})))  # fmt: skip
    bad.on_training_start({}, {})
    bad.on_step()
    with pytest.raises(FloatingPointError, match=r"episode 1: the losses are not finite"):
        bad.on_rollout_start()
