"""``init_from=`` (transfer) and ``eval.extra_starts``: what is copied, what is refused."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import torch

from mddpg.runs.compose import build, check_config
from mddpg.runs.files import CHECKPOINT, load_checkpoint
from mddpg.runs.transfer import TransferError, check_transfer, init_from_run
from mddpg.schema import ConfigError
from mddpg.train import train

from .conftest import TINY, composed


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("source_run")
    cfg = composed([*TINY, "eval.extra_starts=[robustness]"])
    train(cfg, out)
    return out


def test_extra_starts_write_their_files(trained_run):
    for prefix in ("eval", "eval_robustness"):
        with (trained_run / f"{prefix}_summary.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        assert [r["policy"] for r in rows] == ["mddpg", "p_controller"]
    with (trained_run / "eval_robustness_episodes.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 4  # 2 episodes x 2 policies


def test_init_from_copies_networks_not_optimisers(trained_run):
    state = load_checkpoint(trained_run / CHECKPOINT)
    cfg = composed([*TINY, "task=triple_peg", f"init_from={trained_run}"])
    parts = build(cfg)
    before = parts.agent.state_dict()
    init_from_run(parts, check_transfer(cfg, "test"), with_replay=False)
    after = parts.agent.state_dict()
    for net in ("actor", "critic", "actor_target", "critic_target"):
        for key, value in state["agent"][net].items():
            assert torch.equal(after[net][key], value), (net, key)
    assert after["n_updates"] == 0
    assert after["actor_opt"]["state"] == before["actor_opt"]["state"]  # fresh optimiser
    assert len(parts.replay) == 0
    obs = np.zeros((3, 12), np.float32)
    np.testing.assert_allclose(parts.agent.act(obs), parts.agent.act_reference(obs), atol=1e-6)


def test_the_actors_keep_this_runs_action_bound(trained_run):
    """A source trained with b = 0.2, this run with b = 0.1: actions within [-0.1, 0.1]
    (before: the source's bound was copied with the weights)."""
    cfg = composed([*TINY, f"init_from={trained_run}", "controller.b=0.1"])
    parts = build(cfg)
    init_from_run(parts, check_transfer(cfg, "test"), with_replay=False)
    state = parts.agent.state_dict()
    for net in ("actor", "actor_target"):
        assert float(state[net]["action_bound"]) == pytest.approx(0.1)
    obs = np.random.default_rng(0).normal(0, 3, (64, 12)).astype(np.float32)
    assert np.abs(parts.agent.act(obs)).max() <= 0.1 + 1e-7


def test_init_replay_copies_the_buffer(trained_run):
    state = load_checkpoint(trained_run / CHECKPOINT)
    cfg = composed([*TINY, f"init_from={trained_run}", "init_replay=true"])
    parts = build(cfg)
    init_from_run(parts, check_transfer(cfg, "test"), with_replay=True)
    assert len(parts.replay) == state["replay"]["size"] > 0
    np.testing.assert_array_equal(parts.replay.state_dict()["obs"], state["replay"]["obs"])


def test_a_transferred_run_trains_and_says_so(trained_run, tmp_path):
    cfg = composed([*TINY, "task=single_peg", f"init_from={trained_run}"])
    summary = train(cfg, tmp_path)
    assert set(summary) == {"mddpg", "p_controller"}


def test_a_transfer_run_resumes_from_its_own_checkpoint(trained_run, tmp_path):
    """Its saved config keeps init_from (where it started), which with resume= was refused:
    a transfer run could never be resumed. Now it continues, and keeps the record."""
    import subprocess
    import sys

    run = tmp_path / "transfer"
    quiet = ["train.progress=false", "train.tensorboard=false"]

    def cli(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "mddpg.train", *args], capture_output=True,
                              text=True, cwd=tmp_path, timeout=300)  # fmt: skip

    first = cli(*TINY, *quiet, f"init_from={trained_run}", f"hydra.run.dir={run}")
    assert first.returncode == 0, first.stderr[-2000:]
    again = cli(f"resume={run}", "train.episodes=8")
    assert again.returncode == 0, again.stderr[-2000:]
    with (run / "metrics.csv").open() as fh:
        assert [int(r["episode"]) for r in csv.DictReader(fh)] == list(range(8))
    assert load_checkpoint(run / CHECKPOINT)["config"]["init_from"] == str(trained_run)
    both = cli(f"resume={run}", f"init_from={trained_run}", "train.episodes=9")
    assert both.returncode == 1 and "init_from: found" in both.stderr
    assert "with resume; allowed: one of them" in both.stderr


@pytest.mark.parametrize(
    ("override", "key", "text"),
    [
        ("agent.actor_hidden=[32]", "init_from", "actor_hidden=[64, 64], this run has"),
        ("agent.batch_norm=false", "init_from", "batch_norm=True"),
    ],
)
def test_network_mismatch_is_one_error(trained_run, override, key, text):
    cfg = composed([*TINY, f"init_from={trained_run}", override])
    with pytest.raises(TransferError) as err:
        check_transfer(cfg, "conf/train.yaml")
    assert err.value.key == key and text in str(err.value)
    assert "allowed: a run with the same network sizes" in str(err.value)


def test_replay_size_must_match_with_init_replay(trained_run):
    cfg = composed([*TINY, f"init_from={trained_run}", "init_replay=true", "agent.replay_size=999"])
    text = "replay_size=10000, this run has agent.replay_size=999"
    with pytest.raises(TransferError, match=text):
        check_transfer(cfg, "conf/train.yaml")


def test_missing_folder_and_bad_combinations(tmp_path):
    with pytest.raises(ConfigError, match="init_from: found .*no checkpoint.pt there"):
        check_transfer(composed([f"init_from={tmp_path}"]), "conf/train.yaml")
    with pytest.raises(ConfigError, match="init_replay: found true without init_from"):
        check_config(composed(["init_replay=true"]), {"app": "conf/train.yaml"})
    from mddpg.runs.compose import check_command_line_resume

    both = composed([f"init_from={tmp_path}", f"resume={tmp_path}"])
    with pytest.raises(ConfigError, match="init_from: found .* with resume"):
        check_command_line_resume(both, "conf/train.yaml")
    check_config(both)  # a resumed transfer run's saved config holds both: fine there


@pytest.mark.parametrize(
    ("value", "text"),
    [
        ("[random]", "eval.extra_starts: found 'random', which is eval.start already"),
        ("[search,search]", "allowed: each start once"),
        ("[exact]", "eval.extra_starts[0]: found the text 'exact'; allowed: random | robustness"),
    ],
)
def test_extra_starts_errors(value, text):
    with pytest.raises(ConfigError) as err:
        check_config(composed([f"eval.extra_starts={value}"]))
    assert text in str(err.value)
