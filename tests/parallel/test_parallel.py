"""``train_parallel``: per-seed run folders that are ordinary runs, and resuming them."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
import yaml

from mddpg.analysis.curves import run_label
from mddpg.runs.files import CHECKPOINT, ResumeError, load_checkpoint
from mddpg.runs.parallel import (
    MARKER,
    is_parallel_run,
    load_parallel,
    seed_config,
    seed_folder,
    train_parallel,
)
from mddpg.train import train

from .conftest import composed

RUN = ["train.episodes=4", "train.checkpoint_every=2", "train.parallel_seeds=2", "seed=3"]


@pytest.fixture
def no_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    """Skip the final evaluation and the figures (the folder test runs them; here they would
    only cost time)."""
    import mddpg.analysis.curves
    import mddpg.runs.evaluation

    monkeypatch.setattr(mddpg.runs.evaluation, "final_evaluation", lambda *a, **k: {})
    monkeypatch.setattr(mddpg.analysis.curves, "plot_run", lambda *a, **k: None)


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(fh)]


def test_seed_folders_are_the_single_runs(tmp_path: Path) -> None:
    cfg = composed(RUN)
    out = tmp_path / "par"
    (out / ".hydra").mkdir(parents=True)
    (out / ".hydra" / "overrides.yaml").write_text(
        yaml.safe_dump(["train.parallel_seeds=2", "seed=3", "reward=time", "seeds=2"])
    )
    summaries = train_parallel(cfg, out)
    assert is_parallel_run(out) and not is_parallel_run(tmp_path)
    assert yaml.safe_load((out / MARKER).read_text()) == {
        "seeds": [3, 4],
        "folders": ["seed_3", "seed_4"],
    }
    single = train(seed_config(cfg, 4), tmp_path / "single")
    folder = seed_folder(out, 4)
    assert folder.name == "seed_4"
    assert _rows(folder / "metrics.csv") == _rows(tmp_path / "single" / "metrics.csv")
    assert summaries[1] == single  # the final evaluation too (batched: the same episodes)
    for name in ("eval_episodes.csv", "eval_summary.txt"):
        mine, theirs = (folder / name).read_text(), (tmp_path / "single" / name).read_text()
        assert mine.replace("par/seed_4", "single") == theirs, name
    for name in ("curves.png", "eval_forces.png", "eval_episodes.csv", CHECKPOINT):
        assert (folder / name).is_file(), name
    saved = yaml.safe_load((folder / ".hydra" / "config.yaml").read_text())
    assert saved["seed"] == 4 and saved["train"]["parallel_seeds"] == 1
    assert load_checkpoint(folder / CHECKPOINT)["config"] == seed_config(cfg, 4)
    overrides = yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text())
    assert overrides == ["reward=time", "seed=4"]
    assert run_label(folder) == run_label(seed_folder(out, 3)) == "reward=time"  # pooled
    with (out / "seeds.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [r["seed"] for r in table] == ["3", "4"]
    assert float(table[1]["mddpg_success_rate"]) == single["mddpg"]["success_rate"]


def test_figures_first_draws_only_the_first_seeds_pngs(tmp_path: Path) -> None:
    """Catches: ``train.figures=first`` drawing every seed's PNGs or none, a seed's CSVs left
    out with its PNGs, and the shared P controller row (one run for all seeds, every start)
    differing from what a single run of that seed writes."""
    extra = ["eval.extra_starts=[robustness]", "eval.episodes=2"]
    cfg = composed([*RUN, "train.figures=first", *extra])
    out = tmp_path / "par"
    train_parallel(cfg, out)
    pngs = ("curves.png", "eval_forces.png", "eval_robustness_forces.png")
    csvs = ("eval_episodes.csv", "eval_summary.csv", "eval_robustness_episodes.csv")
    first, second = seed_folder(out, 3), seed_folder(out, 4)
    for name in (*pngs, *csvs):
        assert (first / name).is_file(), name
    for name in pngs:
        assert not (second / name).exists(), name
    single_cfg = seed_config(composed([*RUN, "train.figures=none", *extra]), 4)
    train(single_cfg, tmp_path / "single")
    for name in pngs:
        assert not (tmp_path / "single" / name).exists(), name
    for name in csvs:
        assert (second / name).read_text() == (tmp_path / "single" / name).read_text(), name


def test_a_seed_folder_with_figures_keeps_them_current(tmp_path: Path) -> None:
    """Catches: a seed folder whose PNGs an earlier draw left (a resume alone, or a run with
    ``train.figures=all``) keeping them stale when the whole run resumes under ``first``."""
    cfg = composed([*RUN, "train.figures=first"])
    out = tmp_path / "par"
    train_parallel(cfg, out)
    second = seed_folder(out, 4)
    assert not (second / "curves.png").exists()
    (second / "curves.png").write_bytes(b"stale")
    cfg, states = load_parallel(out)
    cfg["train"]["episodes"] = 6
    train_parallel(cfg, out, resume_states=states)
    assert (second / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (second / "eval_forces.png").is_file()


def test_parallel_run_resumes_as_a_whole_and_seed_folders_alone(
    tmp_path: Path, no_figures: None
) -> None:
    straight = tmp_path / "straight"
    train_parallel(composed([*RUN, "train.episodes=6"]), straight)
    out = tmp_path / "par"
    train_parallel(composed(RUN), out)
    cfg, states = load_parallel(out)
    assert cfg["seed"] == 3 and cfg["train"]["parallel_seeds"] == 2
    assert [s["episode"] for s in states] == [4, 4]
    cfg["train"]["episodes"] = 6
    train_parallel(cfg, out, resume_states=states)
    for s in (3, 4):
        a = _rows(seed_folder(straight, s) / "metrics.csv")
        assert a == _rows(seed_folder(out, s) / "metrics.csv"), s
    # one seed folder resumed alone, as an ordinary single run
    folder = seed_folder(out, 3)
    state = load_checkpoint(folder / CHECKPOINT)
    single_cfg = dict(state["config"])
    single_cfg["train"] = {**single_cfg["train"], "episodes": 8}
    train(single_cfg, folder, resume_state=state)
    assert [int(r["episode"]) for r in _rows(folder / "metrics.csv")] == list(range(8))
    # then the whole run again: seed 3 is ahead, seed 4 catches up to 8 first
    cfg, states = load_parallel(out)
    assert [s["episode"] for s in states] == [8, 6]
    cfg["train"]["episodes"] = 8
    train_parallel(cfg, out, resume_states=states)
    assert [int(r["episode"]) for r in _rows(seed_folder(out, 4) / "metrics.csv")] == list(range(8))


def test_resume_refuses_fewer_episodes_than_done(tmp_path: Path, no_figures: None) -> None:
    out = tmp_path / "par"
    train_parallel(composed([*RUN, "eval.episodes=1"]), out)
    cfg, states = load_parallel(out)
    cfg["train"]["episodes"] = 3
    with pytest.raises(ResumeError) as err:
        train_parallel(cfg, out, resume_states=states)
    assert "train.episodes" in str(err.value) and "found 3" in str(err.value)
    assert "seed 3 already has 4 episodes" in str(err.value) and ">= 4" in str(err.value)
    with pytest.raises(ResumeError, match="1 checkpoints"):
        train_parallel(cfg, out, resume_states=states[:1])


def test_seed_config_changes_only_the_seed_keys() -> None:
    cfg = composed(["seeds=4", "seed=7"])
    assert cfg["train"]["parallel_seeds"] == 4
    one = seed_config(cfg, 9)
    assert one["seed"] == 9 and one["seeds"] == 1 and one["train"]["parallel_seeds"] == 1
    assert cfg["seed"] == 7 and cfg["train"]["parallel_seeds"] == 4  # the input is untouched
    rest = {k: v for k, v in one.items() if k not in ("seed", "seeds", "train")}
    assert rest == {k: v for k, v in cfg.items() if k not in ("seed", "seeds", "train")}
    assert not math.isnan(one["agent"]["tau"])


def test_check_parallel_refuses_a_robot_and_async_updates() -> None:
    from mddpg.runs.parallel import ParallelConfigError, check_parallel
    from mddpg.schema import ConfigError

    cfg = composed(["train.parallel_seeds=3"])
    check_parallel(cfg)  # the simulator: fine
    robot = {**cfg, "env": {"kind": "robot"}}
    with pytest.raises(ParallelConfigError) as err:
        check_parallel(robot, "conf/train.yaml with overrides env=robot")
    assert isinstance(err.value, ConfigError)
    text = str(err.value)
    assert "conf/train.yaml with overrides env=robot" in text and "train.parallel_seeds" in text
    assert "found 3 with env.kind 'robot'" in text and "allowed: 1" in text
    asynchronous = {**cfg, "train": {**cfg["train"], "async_updates": True}}
    with pytest.raises(ParallelConfigError, match="async_updates true; allowed: 1"):
        check_parallel(asynchronous)
    check_parallel({**robot, "train": {**cfg["train"], "parallel_seeds": 1}})  # one seed: fine


def test_init_from_starts_every_seed_from_the_run(tmp_path: Path, no_figures: None) -> None:
    source = tmp_path / "source"
    train(seed_config(composed(["train.episodes=3"]), 0), source)
    trained = load_checkpoint(source / CHECKPOINT)["agent"]["actor"]
    out = tmp_path / "par"
    cfg = composed([*RUN, "train.episodes=1", f"init_from={source}"])
    train_parallel(cfg, out)
    import torch

    for s in (3, 4):  # one episode, no update: the actors are still the source's
        actor = load_checkpoint(seed_folder(out, s) / CHECKPOINT)["agent"]["actor"]
        assert all(torch.equal(actor[k], trained[k]) for k in trained)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("seeds: 5\n", "TypeError: 'int' object is not iterable"),
        ("seeds: [0,\n  - x", "ParserError: while parsing a flow node"),
        ("folders: [seed_0]\n", "KeyError: 'seeds'"),
        ("seeds: []\n", None),
    ],
)
def test_a_damaged_parallel_yaml_is_one_error_naming_it(
    tmp_path: Path, text: str, reason: str | None
) -> None:

    (tmp_path / "parallel.yaml").write_text(text)
    with pytest.raises(ResumeError) as err:
        load_parallel(tmp_path)
    head = f"{tmp_path / 'parallel.yaml'}: seeds: "
    if reason is None:
        assert str(err.value) == head + "found none; allowed: the run's seeds"
    else:
        assert str(err.value).startswith(head + f"cannot be read ({reason})")


def test_fast_layout_runs_ordinary_seed_folders(tmp_path: Path, no_figures: None) -> None:
    """``train.parallel_exact=false``: the feature-major update. Episodes before the first
    update round are the single run's exactly; later ones follow other float32 rounding, and
    the seed folders, checkpoints and a resume work as with the exact update."""
    from mddpg.agent.fast_stacked import FastStackedDDPG
    from mddpg.runs import lockstep

    made = []
    real = FastStackedDDPG.from_agents.__func__  # type: ignore[attr-defined]

    def spy(cls, agents, kernels=None):
        made.append(len(agents))
        return real(cls, agents, kernels)

    cfg = composed([*RUN, "train.parallel_exact=false", "train.episodes=6"])
    out = tmp_path / "fast"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lockstep.FastStackedDDPG, "from_agents", classmethod(spy))
        train_parallel(cfg, out)
    assert made == [2]
    single = tmp_path / "single"
    train(seed_config(cfg, 4), single)
    fast_rows = _rows(seed_folder(out, 4) / "metrics.csv")
    single_rows = _rows(single / "metrics.csv")
    last = int(cfg["train"]["updates_every"]) - 1  # the episode the first round follows
    assert fast_rows[:last] == single_rows[:last]
    losses = ("critic_loss", "actor_loss")
    assert {k: v for k, v in fast_rows[last].items() if k not in losses} == {
        k: v for k, v in single_rows[last].items() if k not in losses
    }
    assert len(fast_rows) == 6
    updated = [r for r in fast_rows if int(r["updates"]) > 0]
    assert len(updated) == 2 and all(math.isfinite(float(r["critic_loss"])) for r in updated)
    states = [load_checkpoint(seed_folder(out, s) / CHECKPOINT) for s in (3, 4)]
    train_parallel(composed([*RUN, "train.parallel_exact=false", "train.episodes=8"]), out,
                   resume_states=states)  # fmt: skip
    assert len(_rows(seed_folder(out, 3) / "metrics.csv")) == 8


def test_seed_configs_are_rendered_once_and_equal_a_full_render(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from omegaconf import OmegaConf

    from mddpg.runs.parallel import _SeedYaml

    cfg = composed(["train.parallel_seeds=3", "seed=11"])
    full = {
        s: OmegaConf.to_yaml(OmegaConf.create(seed_config(cfg, s))) for s in (11, 12, 13, 111, 1)
    }
    renders = []
    to_yaml = OmegaConf.to_yaml
    monkeypatch.setattr(OmegaConf, "to_yaml", lambda c: renders.append(1) or to_yaml(c))
    render = _SeedYaml()
    for s in (11, 12, 13, 111, 1):  # 1 and 111: a seed that is a prefix or a suffix of 11
        text = render(seed_config(cfg, s), s)
        assert text == full[s]
        assert yaml.safe_load(text)["seed"] == s
    assert len(renders) == 1  # the first seed's; the others are its text with the seed swapped
    other = seed_config(cfg, 12)
    other["train"] = {**other["train"], "episodes": 7}  # differs beyond the seed: full render
    assert yaml.safe_load(render(other, 12))["train"]["episodes"] == 7
    assert len(renders) == 2
