"""metrics.csv and checkpoints: atomic rewrites, the resume integrity check, the resume rules."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from mddpg.runs.files import (
    MetricsWriter,
    ResumeError,
    atomic_write_text,
    load_checkpoint,
    prepare_resumed_metrics,
    resumed_config,
    run_folder,
    save_checkpoint,
)
from mddpg.schema import ConfigError

COLUMNS = ("episode", "steps", "wall_time")


def write_rows(path: Path, episodes: list[int]) -> None:
    w = MetricsWriter(path, COLUMNS)
    for e in episodes:
        w.write({"episode": e, "steps": 10 + e, "wall_time": 0.5 * e})
    w.close()


def episodes_in(path: Path) -> list[int]:
    with path.open() as fh:
        return [int(r["episode"]) for r in csv.DictReader(fh)]


def test_a_new_run_refuses_to_overwrite_metrics(tmp_path: Path) -> None:
    path = tmp_path / "metrics.csv"
    write_rows(path, [0, 1])
    with pytest.raises(ConfigError, match="refusing to overwrite"):
        MetricsWriter(path, COLUMNS)
    assert episodes_in(path) == [0, 1]


def test_resume_keeps_rows_before_the_checkpoint_and_sets_the_rest_aside(tmp_path: Path) -> None:
    path = tmp_path / "metrics.csv"
    write_rows(path, list(range(8)))
    prepare_resumed_metrics(path, COLUMNS, keep_episodes=5)
    assert episodes_in(path) == [0, 1, 2, 3, 4]
    aside = list(tmp_path.glob("metrics_dropped_*.csv"))
    assert len(aside) == 1 and episodes_in(aside[0]) == [5, 6, 7]
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize(
    ("episodes", "message"),
    [
        (list(range(50, 60)), "episodes 0-49 are missing"),  # a file cut short and rewritten
        ([0, 1, 3, 4, 5], "episodes 2 are missing"),
        ([0, 1, 1, 2, 3, 4], "repeated or out of order"),
    ],
)
def test_resume_refuses_when_rows_before_the_checkpoint_are_missing(
    tmp_path: Path, episodes: list[int], message: str
) -> None:
    path = tmp_path / "metrics.csv"
    write_rows(path, episodes)
    before = path.read_text()
    with pytest.raises(ResumeError, match=message):
        prepare_resumed_metrics(path, COLUMNS, keep_episodes=5 if len(episodes) < 10 else 50)
    assert path.read_text() == before  # nothing rewritten


@pytest.mark.parametrize("rename", [False, True])
def test_resume_refuses_a_column_it_would_drop(tmp_path: Path, rename: bool) -> None:
    """A column added by hand (or a renamed one, which also leaves its own cells empty):
    refused naming it (before: rewritten without it, silently)."""
    path = tmp_path / "metrics.csv"
    write_rows(path, [0, 1, 2])
    lines = path.read_text().splitlines()
    if rename:
        lines[0] = lines[0].replace("steps", "step_count")
    else:
        lines = [lines[0] + ",note"] + [line + ",x" for line in lines[1:]]
    path.write_text("\n".join(lines) + "\n")
    before = path.read_text()
    found = "step_count" if rename else "note"
    with pytest.raises(ResumeError) as exc:
        prepare_resumed_metrics(path, COLUMNS, keep_episodes=3)
    assert str(exc.value) == (
        f"{path}: header: found the column(s) {found}, which this version does not write: "
        "resuming would drop them; allowed: the columns episode, steps, wall_time (restore the "
        "file, or start a new run)"
    )
    assert path.read_text() == before


def test_resume_reads_a_file_saved_with_a_byte_order_mark(tmp_path: Path) -> None:
    """A spreadsheet's UTF-8 BOM is not part of the first column's name."""
    path = tmp_path / "metrics.csv"
    write_rows(path, [0, 1, 2, 3])
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    prepare_resumed_metrics(path, COLUMNS, keep_episodes=3)
    assert episodes_in(path) == [0, 1, 2] and not path.read_bytes().startswith(b"\xef")


def test_resume_refuses_a_missing_metrics_file(tmp_path: Path) -> None:
    with pytest.raises(ResumeError, match="missing, but the checkpoint is at episode 3"):
        prepare_resumed_metrics(tmp_path / "metrics.csv", COLUMNS, keep_episodes=3)


def test_a_crash_during_a_rewrite_leaves_the_old_file_whole(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "metrics.csv"
    write_rows(path, list(range(6)))
    before = path.read_text()

    def killed(src, dst):  # the process dies between writing the temporary file and the rename
        raise KeyboardInterrupt

    monkeypatch.setattr("mddpg.runs.files.os.replace", killed)
    with pytest.raises(KeyboardInterrupt):
        prepare_resumed_metrics(path, COLUMNS, keep_episodes=4)
    assert path.read_text() == before
    monkeypatch.undo()
    prepare_resumed_metrics(path, COLUMNS, keep_episodes=4)  # a later resume still works
    assert episodes_in(path) == [0, 1, 2, 3]


def test_atomic_write_replaces_whole(tmp_path: Path) -> None:
    path = tmp_path / "x.txt"
    atomic_write_text(path, "a\n")
    atomic_write_text(path, "b\n")
    assert path.read_text() == "b\n" and not list(tmp_path.glob("*.tmp"))


def test_checkpoint_round_trip_and_missing_folder(tmp_path: Path) -> None:
    save_checkpoint(tmp_path / "checkpoint.pt", {"episode": 7, "wall_time": 1.5})
    state = load_checkpoint(tmp_path / "checkpoint.pt")
    assert state["episode"] == 7 and state["wall_time"] == 1.5 and state["format"] == 2
    with pytest.raises(ResumeError, match="no checkpoint.pt in this folder .the folder does not"):
        load_checkpoint(tmp_path / "nope" / "checkpoint.pt")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"garbage\n", r"cannot be read \(ValueError: invalid literal"),
        (b"", r"cannot be read \(EOFError: Ran out of input\)"),
        (None, r"cannot be read \("),  # a real checkpoint cut after 300 bytes
    ],
)
def test_a_damaged_checkpoint_is_one_error_naming_it(
    tmp_path: Path, content: bytes | None, message: str
) -> None:
    path = tmp_path / "checkpoint.pt"
    save_checkpoint(path, {"episode": 7, "config": {}, "payload": list(range(1000))})
    path.write_bytes(path.read_bytes()[:300] if content is None else content)
    with pytest.raises(ResumeError, match=message) as err:
        load_checkpoint(path)
    assert str(err.value).startswith(f"{path}: ") and "allowed: a checkpoint.pt" in str(err.value)


def test_a_file_that_is_not_a_checkpoint_is_refused(tmp_path: Path) -> None:
    import torch

    torch.save([1, 2], tmp_path / "checkpoint.pt")
    with pytest.raises(ResumeError, match="not a checkpoint of mddpg-train .found list"):
        load_checkpoint(tmp_path / "checkpoint.pt")


SAVED = {
    "seed": 3,
    "resume": None,
    "train": {"episodes": 40, "checkpoint_every": 7, "progress": False, "tensorboard": False},
    "eval": {"episodes": 5, "start": "random", "seed": 1},
    "agent": {"tau": 0.01},
}
CURRENT = {  # the defaults of a resume command
    "seed": 0,
    "resume": "run",
    "train": {"episodes": 1000, "checkpoint_every": 100, "progress": True, "tensorboard": True},
    "eval": {"episodes": 50, "start": "robustness", "seed": 12345},
    "agent": {"tau": 0.001},
}


def test_resume_alone_keeps_every_setting_of_the_run() -> None:
    """``resume=<run>`` alone: the run's own episodes, checkpoint_every, progress, tensorboard
    and eval, not the defaults (the bug: train.episodes reset to 1000)."""
    merged = resumed_config(SAVED, CURRENT, ["resume"])
    assert merged["train"] == SAVED["train"]
    assert merged["eval"] == SAVED["eval"]
    assert merged["seed"] == 3 and merged["agent"] == {"tau": 0.01}
    assert merged["resume"] == "run"


def test_resume_takes_the_resumable_keys_given_again() -> None:
    merged = resumed_config(SAVED, CURRENT, ["resume", "train.episodes", "eval.start"])
    assert merged["train"]["episodes"] == 1000
    assert merged["train"]["checkpoint_every"] == 7
    assert merged["eval"] == {"episodes": 5, "start": "robustness", "seed": 1}
    assert SAVED["train"]["episodes"] == 40  # the saved config is not modified


def test_resume_refuses_other_keys() -> None:
    with pytest.raises(ResumeError, match=r"resume: agent.tau: cannot change"):
        resumed_config(SAVED, CURRENT, ["resume", "agent.tau"])


def test_resume_accepts_the_runs_own_env_and_refuses_another() -> None:
    """``resume=<robot run> env=robot robot.port=...``: env=robot only brings robot.* into the
    composed config; another env would move the run (to the simulator) and is refused."""
    saved = {**SAVED, "env": {"kind": "robot"}, "robot": {"port": 1, "host": "h"}}
    now = {**CURRENT, "env": {"kind": "robot"}, "robot": {"port": 2, "host": "x"}}
    merged = resumed_config(saved, now, ["resume", "env", "robot.port"])
    assert merged["robot"] == {"port": 2, "host": "h"} and merged["env"] == {"kind": "robot"}
    with pytest.raises(ResumeError, match=r"resume: env: found env.kind 'sim' for a run trained "
                       r"with 'robot'; allowed: the run's own env \(env=robot\)"):  # fmt: skip
        resumed_config(saved, {**CURRENT, "env": {"kind": "sim"}}, ["resume", "env"])


def test_draws_figures_follows_train_figures() -> None:
    from mddpg.runs.files import draws_figures

    assert draws_figures({}) and draws_figures({"figures": "all"}, 3)
    assert draws_figures({"figures": "first"}) and not draws_figures({"figures": "first"}, 1)
    assert not draws_figures({"figures": "none"}) and not draws_figures({"figures": "none"}, 0)


def test_draws_figures_redraws_a_folder_that_has_them(tmp_path: Path) -> None:
    from mddpg.runs.files import draws_figures

    assert not draws_figures({"figures": "first"}, 1, tmp_path)
    (tmp_path / "curves.png").write_bytes(b"")
    assert draws_figures({"figures": "first"}, 1, tmp_path)
    assert draws_figures({"figures": "none"}, 0, tmp_path)


def test_run_folder_points_from_a_parallel_run_to_its_seeds(tmp_path: Path) -> None:
    """A parallel run's top folder has no checkpoint of its own: the error names its first
    seed's folder (parallel.yaml's order: seed_9 before seed_10)."""
    (tmp_path / "parallel.yaml").write_text("seeds: [9, 10]\nfolders: [seed_9, seed_10]\n")
    for seed in (9, 10):
        (tmp_path / f"seed_{seed}").mkdir()
        (tmp_path / f"seed_{seed}" / "checkpoint.pt").write_bytes(b"")
    with pytest.raises(ConfigError, match=r"a parallel run .*allowed: one of its seed folders, "
                                          r"e.g. .*seed_9$"):  # fmt: skip
        run_folder(str(tmp_path), "conf/eval.yaml", "run")
    assert run_folder(str(tmp_path / "seed_10"), "conf/eval.yaml", "run") == tmp_path / "seed_10"
