"""The training app end to end: a tiny run, its files, resume equivalence, and mddpg-eval."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from mddpg.config import compose_plain
from mddpg.runs.compose import check_config
from mddpg.runs.files import CHECKPOINT, ResumeError, load_checkpoint, resumed_config
from mddpg.runs.loop import METRIC_COLUMNS, episode_seed
from mddpg.schema import ConfigError
from mddpg.train import train

TINY = [
    "train.episodes=20",
    "train.updates_every=5",
    "train.updates=5",
    "train.warmup=64",
    "train.checkpoint_every=10",
    "train.progress=false",
    "train.tensorboard=false",
    "eval.episodes=2",
]


def composed(overrides: list[str]) -> dict:
    return compose_plain("train", overrides)


def read_metrics(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_tiny_run_from_the_command_line(tmp_path: Path) -> None:
    run = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.train", f"hydra.run.dir={run}", *TINY],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    rows = read_metrics(run / "metrics.csv")
    assert [int(r["episode"]) for r in rows] == list(range(20))
    assert set(METRIC_COLUMNS) <= set(rows[0])
    for r in rows:
        assert 1 <= int(r["steps"]) <= 50
        assert r["success"] in ("0", "1")
        assert float(r["peak_force"]) >= 0.0
    # 5 updates after every 5th episode (replay holds >= 64 transitions by then: >= 16 steps
    # per episode), and the losses are logged on those rows only
    assert [int(r["updates"]) for r in rows] == [5 if (i + 1) % 5 == 0 else 0 for i in range(20)]
    for r in rows:
        assert (r["critic_loss"] == "nan") == (r["updates"] == "0")
    state = load_checkpoint(run / CHECKPOINT)
    assert state["episode"] == 20
    assert (run / "eval_summary.csv").is_file() and (run / "eval_forces.png").is_file()
    assert (run / ".hydra" / "config.yaml").is_file()
    assert "task=dual_peg reward=fuzzy exploration=feedback seed=0" in result.stdout
    assert "success_rate" in result.stdout

    # mddpg-eval on that run, robustness start
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.evaluate", f"run={run}", "episodes=2", "start=robustness"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    out = next((run / "eval").glob("robustness_*"))
    with (out / "eval_robustness_summary.csv").open() as fh:
        summary = {r["policy"]: r for r in csv.DictReader(fh)}
    assert set(summary) == {"mddpg", "p_controller"}
    assert 0.0 <= float(summary["p_controller"]["success_rate"]) <= 1.0
    episodes = (out / "eval_robustness_episodes.csv").read_text().splitlines()
    assert len(episodes) == 1 + 2 * 2


def test_resume_equals_one_long_run(tmp_path: Path) -> None:
    cfg = composed(TINY)
    cfg40 = composed([*TINY, "train.episodes=40"])
    train(cfg40, tmp_path / "long")
    train(cfg, tmp_path / "split")
    state = load_checkpoint(tmp_path / "split" / CHECKPOINT)
    assert state["episode"] == 20
    # as if the run had died after two more episodes without a checkpoint: resuming drops them
    metrics = tmp_path / "split" / "metrics.csv"
    lines = metrics.read_text().splitlines()
    extra = [lines[-1].replace("19,", "20,", 1), lines[-1].replace("19,", "21,", 1)]
    metrics.write_text("\n".join([*lines, *extra]) + "\n")
    merged = resumed_config(state["config"], cfg40, ["resume", "train.episodes"])
    train(merged, tmp_path / "split", resume_state=state)

    long_rows = read_metrics(tmp_path / "long" / "metrics.csv")
    split_rows = read_metrics(tmp_path / "split" / "metrics.csv")
    assert len(long_rows) == len(split_rows) == 40
    for a, b in zip(long_rows, split_rows, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_time"} == {
            k: v for k, v in b.items() if k != "wall_time"
        }
    long_state = load_checkpoint(tmp_path / "long" / CHECKPOINT)
    split_state = load_checkpoint(tmp_path / "split" / CHECKPOINT)
    for name, tensor in long_state["agent"]["actor"].items():
        assert torch.equal(tensor, split_state["agent"]["actor"][name]), name


def test_resume_refuses_other_settings() -> None:
    saved = composed([*TINY, "agent.tau=0.01"])
    now = composed([*TINY, "train.episodes=40"])
    with pytest.raises(ResumeError, match=r"resume: agent.tau: cannot change"):
        resumed_config(saved, now, ["resume", "agent.tau", "task", "train.episodes"])
    # the original overrides need not be repeated: the run keeps its own settings
    merged = resumed_config(saved, now, ["resume", "train.episodes"])
    assert merged["train"]["episodes"] == 40 and merged["agent"]["tau"] == 0.01
    assert merged["agent"] == saved["agent"] and merged["train"]["updates"] == 5


def run_cli(args: list[str], cwd: Path, module: str = "mddpg.train"):
    return subprocess.run(
        [sys.executable, "-m", module, *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_resume_from_the_command_line_keeps_the_run_settings(tmp_path: Path) -> None:
    """``resume=<run>`` alone continues with the run's own episodes (not the default 1000),
    checkpoint_every and logging settings, in the run's own folder (no new folder under
    outputs/), with the wall-time clock continued and the run's .hydra/ kept."""
    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=6"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    config_before = (run / ".hydra" / "config.yaml").read_text()
    wall_before = float(read_metrics(run / "metrics.csv")[-1]["wall_time"])
    # as if the run had been cut short: resume continues from the checkpoint at episode 6
    again = run_cli([f"resume={run}", "train.episodes=8"], tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"resuming {run} at episode 6" in again.stdout
    rows = read_metrics(run / "metrics.csv")
    assert [int(r["episode"]) for r in rows] == list(range(8))
    assert float(rows[6]["wall_time"]) >= wall_before
    state = load_checkpoint(run / CHECKPOINT)
    assert state["config"]["train"]["updates_every"] == 5
    assert state["config"]["train"]["checkpoint_every"] == 10  # the run's own, kept
    assert state["config"]["train"]["progress"] is False
    assert state["config"]["eval"]["episodes"] == 2
    assert not (tmp_path / "outputs").exists()  # no log-only run folder
    assert (run / ".hydra" / "config.yaml").read_text() == config_before
    assert list((run / ".hydra").glob("resume_*/overrides.yaml"))
    # resume alone: the run's train.episodes (8), nothing more to train
    alone = run_cli([f"resume={run}"], tmp_path)
    assert alone.returncode == 0, alone.stderr[-2000:]
    assert len(read_metrics(run / "metrics.csv")) == 8
    refused = run_cli([f"resume={run}", "agent.tau=0.5"], tmp_path)
    assert refused.returncode == 1
    assert "resume: agent.tau: cannot change" in refused.stderr
    assert "Traceback" not in refused.stderr
    for args, message in (  # this command's own mistakes are named as such
        (["+train.episode=9"], "train.episode: unknown key; allowed: episodes,"),
        (["train.checkpoint_every=0"], "train.checkpoint_every=0: train.checkpoint_every: found "
         "the number 0; allowed: a number >= 1"),
        ([f"hydra.run.dir={tmp_path / 'else'}"], f"hydra.run.dir: found {tmp_path / 'else'} "
         f"with resume={run}; allowed: no hydra.run.dir"),
    ):  # fmt: skip
        wrong = run_cli([f"resume={run}", *args], tmp_path)
        assert wrong.returncode == 1 and "Traceback" not in wrong.stderr, wrong.stderr[-2000:]
        assert message in wrong.stderr and "resumed run's config" not in wrong.stderr, wrong.stderr
    missing = run_cli([f"resume={tmp_path / 'nope'}"], tmp_path)
    assert missing.returncode == 1 and "no checkpoint.pt there (no such folder)" in missing.stderr
    assert not (tmp_path / "nope").exists()
    # a NEW run (or a report) into the run's folder: refused before Hydra writes its .hydra/
    kept = {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and p.suffix != ".log"}
    for args, module, key in (
        ([f"hydra.run.dir={run}", *TINY, "seed=7"], "mddpg.train", "hydra.run.dir"),
        ([f"runs=[{run}]", f"out={run}"], "mddpg.report.app", "out"),
    ):
        over = run_cli(args, tmp_path, module)
        assert over.returncode == 1, over.stderr[-2000:]
        assert over.stderr.strip() == (
            f"error: command line: {key}: found {run}, which holds a run already (metrics.csv, "
            f"checkpoint.pt); allowed: a new folder (nothing of that run is changed; mddpg-train "
            f"resume={run} continues it)"
        )
    assert {p: p.read_bytes() for p in kept} == kept


def test_a_mistake_in_the_resumed_config_names_the_checkpoint(tmp_path: Path) -> None:
    """The config resumed is the checkpoint's (not .hydra/config.yaml, which still holds the
    key here): the error names checkpoint.pt (before: .hydra/config.yaml)."""
    from mddpg.runs.files import load_checkpoint, save_checkpoint

    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=2"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    state = load_checkpoint(run / "checkpoint.pt")
    del state["config"]["controller"]["b"]
    save_checkpoint(run / "checkpoint.pt", state)
    result = run_cli([f"resume={run}", "train.episodes=3"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        f"error: {run / 'checkpoint.pt'} (the resumed run's config): controller.b: missing key"
    )


def test_resume_refuses_a_metrics_file_cut_short(tmp_path: Path) -> None:
    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=10"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    lines = (run / "metrics.csv").read_text().splitlines()
    (run / "metrics.csv").write_text("\n".join([lines[0], *lines[6:]]) + "\n")  # rows 0-4 lost
    again = run_cli([f"resume={run}", "train.episodes=12"], tmp_path)
    assert again.returncode == 1
    assert "episodes 0-4 are missing" in again.stderr and "Traceback" not in again.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train.episodes=0"], "train.episodes: found the number 0; allowed: a number >= 1"),
        (["task=dual_pegg"], "task=dual_pegg: no such option; allowed: dual_peg,"),
        (["task=dual_pegg"], "(did you mean 'dual_peg'?)"),
        (
            ["rules/reward@reward_rules=nope"],
            "reward_rules=nope: no such option; allowed: authors_code, paper",
        ),
        (["train.episode=10"], "train.episode: unknown key; allowed: episodes,"),
        (["+train.episode=10"], "train.episode: unknown key; allowed: episodes, updates_every"),
        (["+train.episode=10"], "(did you mean 'episodes'?)"),
        (["train.episodes=[1,"], "override 'train.episodes=[1,' does not parse"),
        (["agent.tau=nan"], "agent.tau: found the number nan; allowed: a finite number"),
        (["controller.step_limit.translation=nan"], "step_limit.translation"),
        (["~controller.kp"], "kp: missing key"),
        (["task="], "task=: no such option; allowed: dual_peg,"),
        (["task.contact=[1,2]"], "task.contact: found a list where the file has a mapping"),
        (["reward_rules.sets.reward.scale=0"], "use +reward_rules.sets.reward.scale=<value>"),
        (["resume=123"], "resume: found '123': no checkpoint.pt there (no such folder)"),
        (["seed=-1"], "seed: found the number -1; allowed: a number >= 0"),
        (
            ["seed=99999999999999999999"],
            "seed: found the number 99999999999999999999; allowed: a number <= 4294967295",
        ),
        (["eval.seed=-1"], "eval.seed: found the number -1; allowed: a number >= 0"),
        (
            ["eval.start=exact", "eval.pose=[0,0,1,0,0,0]"],
            "eval.pose: found [0, 0, 1, 0, 0, 0] (every tip 159 mm or more deep); allowed: a pose "
            "with a tip shallower than task dual_peg's episode.goal_depth = 40",
        ),
        (["task=null"], "task=null: a config group needs one of its options; allowed: dual_peg,"),
        (
            ["task=[dual_peg,single_peg]"],
            "task=[dual_peg,single_peg]: a list merges the options into one config; allowed: one "
            "option (task=<name>), or a sweep over them: -m task=dual_peg,single_peg",
        ),
        (
            ["hydra.output_subdir=null"],  # it would switch off the run-folder guards
            "error: command line: hydra.output_subdir: found 'null'; allowed: no "
            "hydra.output_subdir (mddpg sets it:",
        ),
        (
            ["agent.actor_hidden.first=32"],
            "agent.actor_hidden.first: agent.actor_hidden is a list, whose items are numbered "
            "0, 1, ...; found 'first'; allowed: agent.actor_hidden.<number>=<value>, or "
            "agent.actor_hidden=[...] for all of it",
        ),
        (["train.threads=100000"], "train.threads: found the number 100000; allowed: a number <="),
        (
            ["hydra.run.dir="],  # before: trained into the working directory
            "error: command line: hydra.run.dir: found an empty path (the job would write into "
            "the working directory); allowed: a folder, e.g. hydra.run.dir=outputs/mine",
        ),
        (
            ["controller.b=${nope}"],
            "error: command line: controller.b=${nope}: ${nope}: the config has no key nope; "
            "allowed: an interpolation of a key the composed config has, from its top",
        ),
        (
            ["seed=1,2"],
            "error: seed=1,2: a value with a comma, given without -m; allowed: a sweep over it "
            "(-m seed=1,2), a list (seed=[1,2]) or a string (seed='1,2')",
        ),
        (["exp=fig7"], "exp=fig7: a sweep (variant: sim_fuzzy_ou,sim_time_force_ou,"),
        (["exp=fig7"], "given without -m; allowed: mddpg-train -m exp=fig7 ..."),
        (
            ["robot.port=5"],
            "robot.*: in the composed config only with env=robot "
            "(conf/env/robot.yaml); allowed: add env=robot",
        ),
    ],
)
def test_bad_values_get_one_clear_error(tmp_path: Path, args: list[str], message: str) -> None:
    result = run_cli([f"hydra.run.dir={tmp_path}/run", *args], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert result.stdout == ""  # nothing printed before the check
    assert not (tmp_path / "run").exists()  # nor Hydra's .hydra/, log and lock of the job


@pytest.mark.parametrize(
    ("module", "args"),
    [("mddpg.train", ["hydra.run.dir={bad}"]), ("mddpg.report.app", ["runs=[{tmp}]", "out={bad}"])],
)
def test_an_output_folder_that_cannot_be_made_is_one_line(
    tmp_path: Path, module: str, args: list[str]
) -> None:
    """An output folder under a file (as under a read-only or missing mount): the path and the
    reason in one line, no traceback."""
    (tmp_path / "a_file").write_text("")
    bad = tmp_path / "a_file" / "run"
    result = run_cli([a.format(bad=bad, tmp=tmp_path) for a in args], tmp_path, module)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert f"{bad}: Not a directory; allowed: a path this user can read" in result.stderr


def test_path_errors_inside_the_package_or_asked_for_keep_their_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno

    import mddpg
    from mddpg.cli import user_path_error

    outside = OSError(
        errno.EACCES, "Permission denied", str(tmp_path / "x"), None, str(tmp_path / "y")
    )
    line = user_path_error(outside)
    assert line is not None and line.startswith(f"{tmp_path / 'x'} -> {tmp_path / 'y'}: Permission")
    shipped = Path(mddpg.__file__).parent / "no_such_table.yaml"
    assert user_path_error(FileNotFoundError(errno.ENOENT, "No such file", str(shipped))) is None
    assert user_path_error(OSError(errno.ENOSPC, "No space left on device")) is None
    monkeypatch.setenv("MDDPG_TRACEBACK", "1")
    assert user_path_error(outside) is None


def test_episode_seeds_do_not_depend_on_the_split() -> None:
    seeds = [episode_seed(0, e) for e in range(100)]
    assert len(set(seeds)) == 100
    assert seeds[37] == episode_seed(0, 37) != episode_seed(1, 37)
    assert np.all(np.array(seeds) >= 0)


def test_experiments_compose() -> None:
    cfg = composed(["exp=authors_code"])
    assert cfg["task"]["name"] == "dual_peg_authors"
    assert cfg["controller"]["kp"]["x"] == 0.0008
    assert cfg["reward_rules"]["sets"]["reward"]["and"] == "min"
    assert cfg["agent"]["critic_l2"] == 0.01
    robot = composed(["exp=robot", "train.episodes=7"])
    assert robot["train"]["updates_every"] == 1 and robot["train"]["episodes"] == 7
    assert robot["controller"]["f_ref"]["z"] == 70.0


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("agent.batch_norm=no", "agent.batch_norm: found the text 'no'; allowed: true or false"),
        ("train.progress=maybe", "train.progress: found the text 'maybe'; allowed: true or false"),
        ("agent.batch_size=100000", "agent.replay_size: found 10000; allowed: at least the 100000"),
        ("train.warmup=20000", "at least the 20000 transitions"),
        ("agent.critic_l2=-1", "agent.critic_l2: found the number -1; allowed: a number >= 0"),
        ("agent.critic_l2=abc", "agent.critic_l2: found the text 'abc'; allowed: a number"),
        ("agent.critic_hidden=[0]", "agent.critic_hidden[0]: found 0; allowed: a layer width"),
        ("agent.critic_state_width=0", "agent.critic_state_width: found the number 0"),
        ("seed=abc", "seed: found the text 'abc'; allowed: a whole number"),
        ("eval.start=robust", "eval.start: found the text 'robust'; allowed: random | robustness"),
        ("agent.tau=2", "agent.tau: found the number 2; allowed: a number <= 1"),
        ("eval.start=exact", "eval.pose: found None; allowed: 6 numbers"),
        ("eval.pose=[1,2,3,4,5,6]", "eval.pose: found [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] with start"),
        ("exploration.kind=feedbak", "kind: found 'feedbak'; allowed: none | ou"),
    ],
)
def test_check_config_names_the_key(override: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        check_config(composed([override]))
    assert message in str(info.value)


def test_a_saved_runs_controller_mistake_names_the_runs_config_and_the_node() -> None:
    """resume= and mddpg-eval check a run's saved config labelled only as the app file: a
    controller mistake there is ``<file>: controller.<key>`` (before: ``<mapping>: <key>``)."""
    cfg = composed(["controller.b=1.5"])
    with pytest.raises(ConfigError) as info:
        check_config(cfg, {"app": "run/.hydra/config.yaml (resumed run)"})
    assert str(info.value).startswith(
        "run/.hydra/config.yaml (resumed run): controller.b: found the number 1.5 with mode "
        "'multiplicative'; allowed: a number < 1"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: bad\npegs: {positions: [[1, 2]\n", "bad.yaml, line 3: YAML error: while parsing"),
        ("name: dup\nname: dup2\n", "dup.yaml, line 2: YAML error: while constructing a mapping"),
    ],
)
def test_yaml_errors_in_a_user_task_are_one_line(tmp_path: Path, text: str, message: str) -> None:
    name = message.split(".yaml")[0]
    (tmp_path / "conf" / "task").mkdir(parents=True)
    (tmp_path / "conf" / "task" / f"{name}.yaml").write_text(text)
    result = run_cli([f"task={name}"], tmp_path)
    assert result.returncode == 1
    assert message in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_resume_hint_names_the_checkpoint_or_says_there_is_none(tmp_path: Path) -> None:
    """What a stopped run (Ctrl-C, a robot fault) says: resume from the checkpoint (the fewest
    episodes over a parallel run's seeds), or, without one, that there is nothing to resume."""
    from mddpg.runs.files import save_checkpoint
    from mddpg.train import resume_hint

    stopped = tmp_path / "stopped"  # before its first episode ended: made reusable
    (stopped / "seed_0").mkdir(parents=True)
    (stopped / "seed_0" / "metrics.csv").write_text("episode,steps\n")
    (stopped / "parallel.yaml").write_text("seeds: [0]\n")
    (stopped / "config_summary.txt").write_text("x\n")
    assert resume_hint(stopped) == (
        f"no episode had ended, so nothing was kept: the same command starts the run again "
        f"(also into {stopped})"
    )
    assert sorted(p.name for p in stopped.rglob("*")) == ["config_summary.txt", "seed_0"]
    (stopped / "metrics.csv").write_text("episode,steps\n0,17\n")  # a row: kept, as it is
    assert "no episode was checkpointed yet, so there is nothing to resume" in resume_hint(stopped)
    assert (stopped / "metrics.csv").read_text() == "episode,steps\n0,17\n"
    for k, episode in ((0, 30), (1, 20)):
        (tmp_path / f"seed_{k}").mkdir()
        save_checkpoint(tmp_path / f"seed_{k}" / CHECKPOINT, {"episode": episode})
    assert resume_hint(tmp_path) == f"resume={tmp_path} continues from the checkpoint at episode 20"


def test_output_subdir_refuses_a_new_job_in_a_runs_folder(tmp_path: Path) -> None:
    """``hydra.output_subdir`` of a new job: ``.hydra`` in a folder without a run, a refusal
    naming what the user set (hydra.run.dir, hydra.sweep.dir, out) in a run's folder, and a
    resumed run's own ``.hydra/resume_<time>``."""
    from mddpg.config import _output_subdir

    assert _output_subdir(None, tmp_path, "RunMode.RUN") == ".hydra"
    (tmp_path / "parallel.yaml").write_text("seeds: [0, 1]\n")
    for mode, key in (("RunMode.RUN", "hydra.run.dir"), ("RunMode.MULTIRUN", "hydra.sweep.dir"),
                      ("out", "out")):  # fmt: skip
        with pytest.raises(ConfigError, match=f"{key}: found {tmp_path}, which holds a run "
                           r"already \(parallel.yaml\)"):  # fmt: skip
            _output_subdir(None, tmp_path, mode)
    assert _output_subdir(str(tmp_path), tmp_path, "RunMode.RUN").startswith(".hydra/resume_")
    other = tmp_path / "sb3_run"  # metrics only (mddpg-train-sb3's): no resume= to suggest
    other.mkdir()
    (other / "metrics.csv").write_text("episode\n")
    with pytest.raises(ConfigError) as refused:
        _output_subdir(None, other, "RunMode.RUN")
    assert refused.value.detail == (
        f"found {other}, which holds a run already (metrics.csv); allowed: a new folder "
        "(nothing of that run is changed)"
    )


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ("gap", "rules/reward/mine.yaml: rule set 'force_moment': no rule fires for this input"),
        ("raise", "rules/reward/mine.yaml: input 'depth' = "),
    ],
)
def test_a_rule_table_that_fails_while_training_is_one_error_naming_it(
    tmp_path: Path, edit: str, message: str
) -> None:
    """A table that loads but does not cover what training meets (a partial table with a gap,
    ``out_of_range: raise`` with depths past the goal): the table's file and what to do, no
    traceback."""
    import yaml

    from mddpg.resources import find_file

    table = yaml.safe_load(find_file("rules/reward", "paper").read_text())
    if edit == "gap":  # the two strongest moment rows left out
        fm = table["sets"]["force_moment"]
        fm["partial"] = True
        fm["grid"]["values"][3:] = [[None] * 5, [None] * 5]
    else:
        table.setdefault("options", {})["out_of_range"] = "raise"
    (tmp_path / "rules" / "reward").mkdir(parents=True)
    (tmp_path / "rules" / "reward" / "mine.yaml").write_text(yaml.safe_dump(table))
    run = tmp_path / "run"
    args = [f"hydra.run.dir={run}", *TINY, "train.episodes=5", "rules/reward@reward_rules=mine"]
    result = run_cli(args, tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    first, second = result.stderr.strip().splitlines()[-2:]
    assert first.startswith(f"error: {message}"), result.stderr[-2000:]
    assert second == (
        f"found while training: {run / 'metrics.csv'} has every finished episode; fix the table "
        "(a copy in ./rules/, see mddpg-init) and start a new run"
    )


def test_value_errors_of_user_mistakes_are_one_line(tmp_path: Path) -> None:
    """The ValueErrors Hydra, joblib and logging raise for a user's mistake without naming it
    become one line naming it; any other ValueError keeps its traceback (None)."""
    from mddpg.cli import known_value_error

    log = tmp_path / "ro" / "train.log"
    try:
        try:
            raise OSError(30, "Read-only file system", str(log))
        except OSError as cause:
            raise ValueError("Unable to configure handler 'file'") from cause
    except ValueError as exc:
        assert known_value_error(exc) == (
            f"{log}: Read-only file system; allowed: a path this user can read, or create and "
            "write (outputs: hydra.run.dir, hydra.sweep.dir, out= of mddpg-report)"
        )
    assert known_value_error(ValueError("n_jobs == 0 in Parallel has no meaning")) == (
        "hydra.launcher.n_jobs: found 0; allowed: a number >= 1 (jobs at a time), or -1 (one "
        "per core)"
    )
    assert known_value_error(ValueError("a bug")) is None


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"5\n", "holds a single int, not a mapping; allowed: a YAML mapping (key: value)"),
        (b"\xff\xfe", "not UTF-8 text (invalid start byte at byte 0); allowed: a YAML file"),
    ],
)
def test_a_task_file_that_cannot_be_loaded_is_one_line_naming_it(
    tmp_path: Path, content: bytes, message: str
) -> None:
    (tmp_path / "conf" / "task").mkdir(parents=True)
    (tmp_path / "conf" / "task" / "mine.yaml").write_bytes(content)
    result = run_cli([f"hydra.run.dir={tmp_path}/run", "task=mine"], tmp_path)
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr[-2000:]
    (line,) = result.stderr.strip().splitlines()
    assert line == f"error: {(tmp_path / 'conf' / 'task' / 'mine.yaml').resolve()}: {message}"


def test_check_step_limits_compares_each_axis_with_the_controllers_clamp() -> None:
    """Translation axes against the table's step_translation (mm), rotations against
    step_rotation (deg); equal is fine, one 1e-9 below is not; no table, no check."""
    from types import SimpleNamespace

    from mddpg.robot.config import check_step_limits
    from mddpg.robot.safety import Axes6

    table = SimpleNamespace(step_translation=1.5, step_rotation=0.2)
    ok = SimpleNamespace(step_limit=Axes6(x=1.5, y=2.0, z=1.5, rx=0.2, ry=0.3, rz=0.2))
    check_step_limits(ok, table, "robot.yaml")
    check_step_limits(ok, None, "robot.yaml")
    tight = SimpleNamespace(step_limit=Axes6(x=1.5, y=1.5, z=1.5, rx=0.2, ry=0.2 - 1e-9, rz=0.2))
    with pytest.raises(ConfigError) as err:
        check_step_limits(tight, table, "robot.yaml", "rules/controller/mine.yaml")
    assert err.value.source == "robot.yaml" and err.value.key == "robot.safety.step_limit.ry"
    assert err.value.detail.startswith(
        "found 0.2 deg, less than the controller's step_limit (rules/controller/mine.yaml: "
        "0.2 deg): the revision of the P controller would be clamped away; allowed: a number "
        ">= 0.2, or a controller table whose step_limit is within it"
    )


def test_group_nodes_that_are_not_tables_name_their_file_or_the_override(tmp_path: Path) -> None:
    """A task file holding a list names that file; ``controller=<name>`` (which replaces the
    table by a string) names the override that chooses a table; the robot's safety clamp
    against the sim controller's names conf/env/robot.yaml and the controller's file, before
    anything is printed or a robot is reached."""
    (tmp_path / "conf" / "task").mkdir(parents=True)
    (tmp_path / "conf" / "task" / "listed.yaml").write_text("- 1\n- 2\n")
    cases = [
        (["task=listed"], "error: conf/task/listed.yaml: "
         "holds a list of 2, not a mapping; allowed: a YAML mapping (key: value)"),
        (["controller=authors_code"], "error: command line: controller: found 'authors_code', a "
         "value in place of the rules/controller table; allowed: rules/controller@controller="
         "<name> to choose a table (authors_code, paper_robot, paper_sim), or controller.<field>"
         "=<value>"),
    ]  # fmt: skip
    for args, line in cases:
        result = run_cli([f"hydra.run.dir={tmp_path}/run", *args], tmp_path)
        assert result.returncode == 1, result.stderr[-2000:]
        assert result.stderr.strip() == line
    robot = run_cli([f"hydra.run.dir={tmp_path}/robot", "env=robot", "robot.port=1"], tmp_path)
    assert robot.returncode == 1 and robot.stdout == "", robot.stdout + robot.stderr[-2000:]
    (line,) = robot.stderr.strip().splitlines()
    assert re.fullmatch(
        r"error: \S+/conf/env/robot\.yaml with overrides robot\.port=1: "
        r"robot\.safety\.step_limit\.x: found 1\.5 mm, less than the controller's step_limit "
        r"\(\S+/rules/controller/paper_sim\.yaml: 3 mm\): .*exp=robot_task sets\)",
        line,
    ), line


def test_environment_variables_in_overrides_are_one_line(tmp_path: Path) -> None:
    """``${oc.env:X}`` unset names the key and the variable (one line, no Hydra "Error
    executing job" line); set, its value is text, and the schema's message says how to give
    a number."""
    from mddpg.schema import describe

    env = {k: v for k, v in os.environ.items() if k != "MDDPG_NOT_SET"}
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.train", f"hydra.run.dir={tmp_path}/run",
         "seed=${oc.env:MDDPG_NOT_SET}"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120, env=env,
    )  # fmt: skip
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: seed: ${oc.env:MDDPG_NOT_SET}: the environment variable MDDPG_NOT_SET is not "
        "set; allowed: set it, or give a default: ${oc.env:MDDPG_NOT_SET,<default>}"
    )
    assert describe("3") == (
        "the text '3' (a number as text: unquote it; ${oc.env:X} gives text, use the shell's $X, "
        "or in a YAML file ${oc.decode:${oc.env:X}})"
    )
    assert describe("0.0.0.0") == "the text '0.0.0.0'" and describe(" ") == "the text ' '"


def test_a_group_choice_a_command_does_not_have_is_one_line(tmp_path: Path) -> None:
    """``mddpg-eval task=...`` (the run's own task is evaluated): Hydra's "Could not override
    'task'. No match in the defaults list." becomes the override, why and the allowed keys."""
    result = run_cli([f"run={tmp_path}/nope", "task=triple_peg"], tmp_path, "mddpg.evaluate")
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: task=triple_peg: not a choice of this command (task is not one of its config "
        "groups: a command that reads a run uses the run's own task); allowed: run, episodes, "
        "start, seed, pose, env, robot, train, eval"
    )


def test_hydra_job_chdir_is_refused(tmp_path: Path) -> None:
    """With ``hydra.job.chdir=true`` a relative ``init_from=run`` was looked up inside the new
    run's folder ("no such folder"): refused, naming the key."""
    result = run_cli(["hydra.job.chdir=true", "hydra.run.dir=new", "init_from=run"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: command line: hydra.job.chdir: found true; allowed: false (paths on the command "
        "line, ./conf and ./rules are read from where the command runs; outputs go to "
        "hydra.run.dir by its path)"
    )


def test_a_goal_out_of_reach_is_warned_with_the_numbers() -> None:
    """dual_peg: goal 40 mm, deepest start 2 mm (start.depth [0.5, 2.0]; robustness 0.1 mm):
    38 mm to go. K_max 50 x 3 mm = 150 mm reaches it; 12 x 3 = 36 mm does not (>= 13 steps,
    or >= 38 / 12 = 3.17 mm per step)."""
    from dataclasses import replace

    from mddpg.control import load_controller
    from mddpg.envs import load_task
    from mddpg.runs.compose import unreachable_goal

    task, controller = load_task("dual_peg"), load_controller("paper_sim")
    sources = {"task": "task.yaml", "controller": "controller.yaml"}
    assert unreachable_goal(task, controller, sources) is None
    short = replace(task, k_max=12)
    assert unreachable_goal(short, controller, sources) == (
        "no episode can succeed: K_max = 12 steps (task.yaml) of at most step_limit.translation "
        "= 3 mm (controller.yaml) reach 36 mm, short of the 38 mm from the deepest start (2 mm) "
        "to episode.goal_depth (40 mm); a step_limit.translation >= 3.17 mm or an episode.k_max "
        ">= 13 reaches it"
    )
    assert unreachable_goal(replace(task, k_max=13), controller, sources) is None


def test_stopped_runs_say_where_their_episodes_are(tmp_path: Path) -> None:
    from mddpg.train import kept_episodes

    assert kept_episodes(tmp_path) == f"{tmp_path / 'metrics.csv'} has every finished episode"
    (tmp_path / "parallel.yaml").write_text("seeds: [0, 1]\n")  # seeds in lockstep
    assert kept_episodes(tmp_path) == f"{tmp_path}/seed_*/metrics.csv have every finished episode"


def test_a_file_given_for_a_run_folder_names_the_folder(tmp_path: Path) -> None:
    from mddpg.runs.files import ResumeError, run_folder

    (tmp_path / "checkpoint.pt").write_bytes(b"")
    with pytest.raises(ResumeError) as err:
        run_folder(tmp_path / "checkpoint.pt", "resume", "")
    assert str(err.value) == (
        f"resume: found '{tmp_path / 'checkpoint.pt'}', a file; allowed: a run folder written "
        f"by mddpg-train (its folder, resume={tmp_path})"
    )


def test_unknown_environment_values_and_ctrl_c_are_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mddpg.cli import hydra_app, unknown_env_value

    assert unknown_env_value(RuntimeError("MDDPG_MOUNT_SOLVER='x'; allowed: numpy")) == (
        "environment variable MDDPG_MOUNT_SOLVER='x'; allowed: numpy"
    )
    assert unknown_env_value(RuntimeError("a bug")) is None
    env = {**os.environ, "MDDPG_TORCH_KERNELS": "fast"}
    result = subprocess.run(
        [sys.executable, "-m", "mddpg.train", f"hydra.run.dir={tmp_path}/run"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120, env=env,
    )  # fmt: skip
    assert result.returncode == 1 and result.stdout == "", result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: environment variable MDDPG_TORCH_KERNELS='fast'; allowed: internal, public "
        "(or unset)"
    )

    def interrupted(cfg: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sys, "argv", ["mddpg-plot-rules", f"hydra.run.dir={tmp_path}/o"])
    with pytest.raises(SystemExit) as stop:
        hydra_app("plot_rules")(interrupted)()
    assert stop.value.code == (
        "interrupted: mddpg-plot-rules stopped before it finished; what it was writing may be "
        "incomplete (run it again)"
    )


def test_hydra_override_mistakes_say_what_is_allowed(tmp_path: Path) -> None:
    appended = run_cli([f"hydra.run.dir={tmp_path}/a", "+agent.gamma=0.5"], tmp_path)
    assert appended.returncode == 1
    assert appended.stderr.strip() == (
        "error: +agent.gamma=0.5: agent.gamma is in the config already ('+' adds a key the "
        "config lacks); allowed: agent.gamma=0.5 to change it (or ++agent.gamma=0.5: set or add)"
    )
    unquoted = run_cli([f"hydra.run.dir={tmp_path}/b", "task.description=ü"], tmp_path)
    assert unquoted.returncode == 1
    assert unquoted.stderr.strip().endswith(
        "(quote a value with characters other than letters, digits and _-./: key='...', in the "
        "shell \"key='...'\")"
    ), unquoted.stderr


def test_no_command_writes_its_folder_over_a_run_or_a_report(tmp_path: Path) -> None:
    """``hydra.run.dir=<run>`` for mddpg-eval / -plot-* (their .hydra/config.yaml replaced the
    run's, which the report then read), and ``mddpg-report out=<a report>`` (replaced it):
    refused, every byte kept."""
    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=3"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    report = tmp_path / "report"
    (report).mkdir()
    (report / "report.md").write_text("# an earlier report\n")
    kept = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and p.suffix != ".log"}
    for module, args in (
        ("mddpg.evaluate", [f"run={run}", f"hydra.run.dir={run}"]),
        ("mddpg.analysis.plot_episode", [f"run={run}", f"hydra.run.dir={run}"]),
        ("mddpg.analysis.plot_curves", [f"runs=[{run}]", f"hydra.run.dir={run}"]),
        ("mddpg.analysis.plot_rules", [f"hydra.run.dir={run}"]),
    ):
        result = run_cli(args, tmp_path, module)
        assert result.returncode == 1, (module, result.stderr[-2000:])
        assert result.stderr.strip().startswith(
            f"error: command line: hydra.run.dir: found {run}, which holds a run already"
        ), (module, result.stderr)
    result = run_cli([f"runs=[{run}]", f"out={report}"], tmp_path, "mddpg.report.app")
    assert result.returncode == 1
    assert result.stderr.strip() == (
        f"error: command line: out: found {report}, which holds a report already (report.md); "
        "allowed: a new folder (nothing of that report is changed)"
    )
    assert {p: p.read_bytes() for p in kept} == kept


def test_a_second_evaluation_into_an_explicit_folder_is_refused(tmp_path: Path) -> None:
    """``mddpg-eval hydra.run.dir=<dir>`` twice: the second would replace the first's results
    and its ``.hydra/``; refused in one line, every byte kept."""
    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=3"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    ev = tmp_path / "ev"
    args = [f"run={run}", "episodes=2", f"hydra.run.dir={ev}"]
    done = run_cli(args, tmp_path, "mddpg.evaluate")
    assert done.returncode == 0, done.stderr[-2000:]
    kept = {p: p.read_bytes() for p in ev.rglob("*") if p.is_file() and p.suffix != ".log"}
    assert ev / "eval_random_episodes.csv" in kept and ev / ".hydra" / "config.yaml" in kept
    for extra in ([], ["start=robustness"]):  # the same start, or another one into that folder
        again = run_cli([*args, *extra], tmp_path, "mddpg.evaluate")
        assert again.returncode == 1, again.stderr[-2000:]
        assert again.stderr.strip() == (
            f"error: command line: hydra.run.dir: found {ev}, which holds an evaluation already "
            "(eval_random_episodes.csv); allowed: a new folder (nothing of that evaluation is "
            "changed)"
        )
    assert {p: p.read_bytes() for p in kept} == kept


@pytest.mark.parametrize(("group", "original", "key"), [("task", "dual_peg", "name"),
                                                      ("reward", "fuzzy", "kind")])  # fmt: skip
def test_a_component_file_headed_package_global_is_named_with_the_fix(
    tmp_path: Path, group: str, original: str, key: str
) -> None:
    """A user's copy of a task or reward file that starts with ``# @package _global_`` (as
    variant and exp files do): its keys land at the top of the config. The error names that
    file and the header, not conf/train.yaml."""
    from mddpg.resources import find_file

    (tmp_path / "conf" / group).mkdir(parents=True)
    text = find_file(group, original).read_text()
    (tmp_path / "conf" / group / "mine.yaml").write_text("# @package _global_\n" + text)
    result = run_cli([f"{group}=mine", *TINY, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        f"error: conf/{group}/mine.yaml: {key}: found at the top of the config, where it is an "
        "unknown key: the file's first line '# @package _global_' puts its keys there; allowed: "
        f"the file without that line (its keys then land under {group})"
    )
    assert not (tmp_path / "run" / "metrics.csv").exists()


def test_an_interpolation_in_a_users_table_names_the_file_and_the_tables_node(
    tmp_path: Path,
) -> None:
    """``${sets.x...}`` in a reward table: its keys are composed under reward_rules, so the
    key is not found; the error names the table and the full path to use (before:
    "reward_rules.sets....: Interpolation key '...' not found", no file)."""
    from mddpg.resources import find_file

    text = find_file("rules/reward", "paper").read_text()
    at = text.rfind("divide_by: -4")
    (tmp_path / "rules" / "reward").mkdir(parents=True)
    mine = text[:at] + "divide_by: ${sets.depth_dz.divide_by}" + text[at + len("divide_by: -4") :]
    (tmp_path / "rules" / "reward" / "mine.yaml").write_text(mine)
    result = run_cli(["rules/reward@reward_rules=mine", *TINY], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == (
        "error: rules/reward/mine.yaml: reward_rules.sets.force_moment.divide_by: "
        "${sets.depth_dz.divide_by}: the config has no key sets.depth_dz.divide_by (a key of "
        "the config's top; this file's own keys are under reward_rules: "
        "${reward_rules.sets.depth_dz.divide_by}); allowed: an interpolation of a key the "
        "composed config has, from its top"
    )
    assert not (tmp_path / "outputs").exists()


GROUPS_LISTED = (
    "env, exp, exploration, hydra/launcher, reward, rules/controller, "
    "rules/exploration, rules/reward, task, variant"
)


@pytest.mark.parametrize(
    ("head", "entry", "message"),
    [
        (
            "# @package _global_\n",
            "override /task: nope",
            "conf/exp/mine.yaml: defaults: 'override /task: nope': no such option; allowed: "
            "dual_peg, dual_peg_authors, dual_peg_robot, quad_peg, single_peg, triple_peg",
        ),
        (
            "# @package _global_\n",
            "override /taks: dual_peg",
            "conf/exp/mine.yaml: defaults: 'override /taks': no config group 'taks' to override; "
            f"allowed: one of {GROUPS_LISTED} (did you mean 'task'?)",
        ),
        (
            "# @package _global_\n",
            "/task: single_peg",
            "conf/exp/mine.yaml: defaults: '/task: single_peg': task is chosen already (by "
            "conf/train.yaml's defaults); allowed: 'override /task: single_peg' (a choice of "
            "another config's group is an override)",
        ),
        (
            "",
            "override /task: single_peg",
            "conf/exp/mine.yaml: defaults: 'override /task': the file's keys and overrides "
            "land under 'exp': its first line is not '# @package _global_'; allowed: that line "
            "first (the file then sets keys of the whole config)",
        ),
        (
            "",
            "",  # no defaults list: its keys reach the config's check
            "conf/exp/mine.yaml: exp: the file's keys land under 'exp', an unknown key of the "
            "config: its first line is not '# @package _global_'; allowed: that line first (an "
            "exp file sets keys of the whole config, e.g. train.episodes)",
        ),
    ],
)
def test_a_mistake_in_the_users_own_exp_file_names_the_file(
    tmp_path: Path, head: str, entry: str, message: str
) -> None:
    """A user's ``conf/exp/mine.yaml``: each mistake names that file (before: "task=nope: no
    such option", as if typed; Hydra's "In 'exp/mine': Could not override 'taks'"; "task
    appears more than once in the final defaults list"; "conf/train.yaml: exp: unknown key")."""
    (tmp_path / "conf" / "exp").mkdir(parents=True)
    defaults = f"defaults:\n  - {entry}\n" if entry else ""
    text = f"{head}{defaults}train:\n  episodes: 2\n"
    (tmp_path / "conf" / "exp" / "mine.yaml").write_text(text)
    result = run_cli(["exp=mine", *TINY, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip().startswith(f"error: {message}"), result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        (
            "taks: dual_peg",
            "error: conf/train.yaml: defaults: 'taks: dual_peg': no config group 'taks'; allowed: "
            "one of env, exp, exploration, hydra/launcher, reward, rules/controller, "
            "rules/exploration, rules/reward, task, variant (did you mean 'task'?)",
        ),
        (
            "task dual_peg",
            "error: conf/train.yaml: defaults: 'task dual_peg': no such config; allowed: an entry "
            "'<group>: <option>' (e.g. 'task: dual_peg') or the name of a config file (did you "
            "mean 'task: dual_peg'?)",
        ),
    ],
)
def test_a_mistake_in_the_users_own_defaults_list_names_the_file(
    tmp_path: Path, entry: str, message: str
) -> None:
    """A user's ``conf/train.yaml`` (``mddpg-init``'s copy) with a wrong defaults entry: one
    line naming that file and the entry (Hydra's own text was "In 'train': Could not find
    'taks/dual_peg'")."""
    from mddpg.resources import find_file

    text = find_file("", "train").read_text()
    assert "  - task: dual_peg\n" in text
    (tmp_path / "conf").mkdir()
    (tmp_path / "conf" / "train.yaml").write_text(
        text.replace("  - task: dual_peg\n", f"  - {entry}\n")
    )
    result = run_cli([*TINY, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert result.stderr.strip() == message


def test_a_copied_task_file_keeping_the_originals_name_is_warned() -> None:
    from mddpg.train import task_name_mismatch

    assert task_name_mismatch("dual_peg", "dual_peg") is None
    assert task_name_mismatch("dual_peg", "/tmp/some/task.yaml") is None  # a path: no option
    assert task_name_mismatch("dual_peg", "my_task") == (
        "<task>: name: found 'dual_peg' for the option task=my_task; mddpg-report and its claims "
        "tell tasks apart by name, so this task counts as 'dual_peg': set name: my_task in the "
        "file (or give task.name=<name>)"
    )


def test_a_value_set_by_an_experiment_or_variant_file_names_that_file(tmp_path: Path) -> None:
    """Your own conf/exp or conf/variant file that sets a wrong value is named, not the
    table or task file whose key it is (which holds a good value); a command-line value
    still names the override."""
    (tmp_path / "conf" / "exp").mkdir(parents=True)
    (tmp_path / "conf" / "variant").mkdir(parents=True)
    (tmp_path / "conf" / "exp" / "mine.yaml").write_text(
        "# @package _global_\ncontroller:\n  b: -1\nagent: {gama: 0.9}\n"
    )
    (tmp_path / "conf" / "variant" / "v1.yaml").write_text(
        "# @package _global_\ntask:\n  holes:\n    chamfer: -1\n"
    )
    cases = [
        (["exp=mine"], "error: conf/exp/mine.yaml: agent.gama: unknown key; allowed: "),
        (["exp=mine", "agent.gamma=0.9", "~agent.gama"],
         "error: conf/exp/mine.yaml: controller.b: found the number -1; allowed: a number > 0.0"),
        (["variant=v1"], "error: conf/variant/v1.yaml: task.holes.chamfer: found the number -1; "
         "allowed: a number >= 0.0"),
        (["variant=v1", "task.holes.chamfer=-2"], "error: "),
    ]  # fmt: skip
    for args, start in cases:
        result = run_cli([f"hydra.run.dir={tmp_path}/run", *args], tmp_path)
        assert result.returncode == 1, result.stderr[-2000:]
        assert result.stderr.strip().startswith(start), (args, result.stderr)
    assert "with overrides task.holes.chamfer=-2: holes.chamfer: found the number -2" in (
        result.stderr
    )


def test_a_run_larger_than_the_memory_is_one_line(tmp_path: Path) -> None:
    """numpy's MemoryError (a 447 GiB replay) ends in one line naming what sizes a run
    (before: a traceback)."""
    result = run_cli([f"hydra.run.dir={tmp_path}/run", *TINY, "agent.replay_size=10000000000"],
                     tmp_path)  # fmt: skip
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr[-2000:]
    assert result.stderr.strip().splitlines()[-1] == (
        "error: not enough memory: Unable to allocate 447. GiB for an array with shape "
        "(10000000000, 12) and data type float32; allowed: sizes that fit this machine's memory "
        "(agent.replay_size, agent.actor_hidden, agent.critic_hidden, agent.batch_size, "
        "train.parallel_seeds)"
    )


def test_out_of_memory_reads_torchs_allocator_message() -> None:
    from mddpg.cli import out_of_memory

    torch_error = RuntimeError(
        "[enforce fail at alloc_cpu.cpp:121] err == 0. DefaultCPUAllocator: can't allocate "
        "memory: you tried to allocate 48000000000 bytes. Error code 12 (Cannot allocate memory)"
    )
    assert out_of_memory(torch_error).startswith(
        "not enough memory: err == 0. DefaultCPUAllocator: can't allocate memory: you tried to "
        "allocate 48000000000 bytes."
    )
    assert out_of_memory(RuntimeError("something else")) is None


def test_did_you_mean_names_the_keys_a_short_name_is_a_word_of() -> None:
    from mddpg.schema import did_you_mean

    keys = ["actor_hidden", "actor_lr", "critic_lr", "tau", "gamma"]
    assert did_you_mean("lr", keys) == " (did you mean 'actor_lr' or 'critic_lr'?)"
    assert did_you_mean("gama", keys) == " (did you mean 'gamma'?)"
    assert did_you_mean("zzz", keys) == ""


def test_a_refused_command_leaves_no_folder_and_a_refused_resume_changes_no_byte(
    tmp_path: Path,
) -> None:
    """Hydra makes the job's folder, log and .hydra/ before the command's checks: a refused
    ``mddpg-train`` (default folder or hydra.run.dir), ``mddpg-eval``, ``mddpg-report`` or a
    plot command leaves none of them; a refused ``resume=`` leaves the run as it was (no
    .hydra/resume_*, config_summary.txt as it was)."""
    for args in (["+unknown=x"], ["controller.b=1.5"], ["agent.batch_size=0"]):
        result = run_cli([*args, *TINY], tmp_path)
        assert result.returncode == 1 and result.stderr.startswith("error: "), result.stderr
    assert not (tmp_path / "outputs").exists()  # made by the first of them, for nothing
    run = tmp_path / "run"
    first = run_cli([f"hydra.run.dir={run}", *TINY, "train.episodes=3"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]

    def files() -> dict[Path, bytes]:  # (.lock holds the pid of its last holder)
        return {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and p.name != ".lock"}

    kept = files()
    commands = [
        ([f"resume={run}", "train.episodes=6", "agent.batch_size=0"], "mddpg.train"),
        ([f"resume={run}", "train.episodes=2"], "mddpg.train"),  # fewer than the run has:
        # refused before the summary is printed and config_summary.txt rewritten
        ([f"run={run}", "episodes=0"], "mddpg.evaluate"),
        ([f"runs=[{run}]", f"out={tmp_path / 'report'}", "last_n=0"], "mddpg.report.app"),
        ([f"runs=[{run}]", "window=0"], "mddpg.analysis.plot_curves"),  # default folders
        ([f"run={run}", "seed=-1"], "mddpg.analysis.plot_episode"),
        (["plot.dpi=0"], "mddpg.analysis.plot_rules"),
    ]
    for args, module in commands:
        result = run_cli(args, tmp_path, module)
        assert result.returncode == 1 and result.stderr.startswith("error: "), result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert files() == kept
    assert not (run / "eval").exists() and not (tmp_path / "report").exists()
    assert not (tmp_path / "outputs").exists()  # the plot commands' default folders


def test_an_eval_key_given_to_mddpg_eval_names_its_own_key(tmp_path: Path) -> None:
    """``mddpg-eval eval.episodes=10``: eval.* exists there only with env=robot (which sets
    eval.start only); the error points at the command's own ``episodes`` (before: "eval:
    unknown key ... did you mean 'eval'")."""
    for given, mean in (("eval.episodes", "episodes"), ("eval.start", "start")):
        result = run_cli(["run=somewhere", f"{given}=10"], tmp_path, "mddpg.evaluate")
        assert result.returncode == 1
        assert result.stderr.strip() == (
            f"error: conf/eval.yaml: {given}: not a key of this command (eval.* holds only "
            "eval.start, which env=robot sets (conf/env/robot.yaml)); allowed: one of run, "
            f"episodes, start, seed, pose, env (did you mean '{mean}'?)"
        )
