"""Run discovery: sweeps and parallel-seed folders recursively, skipped runs with reasons."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mddpg.report.discovery import discover
from mddpg.schema import ConfigError

from .runs import config, make_run


def test_sweep_and_parallel_seed_folders_are_found_recursively(tmp_path: Path) -> None:
    sweep = tmp_path / "multirun" / "train" / "t0"
    make_run(sweep / "0", config(seed=0))
    make_run(sweep / "1", config(seed=1))
    make_run(sweep / "10", config(seed=10))
    parallel = tmp_path / "outputs" / "train" / "p"
    (parallel / ".hydra").mkdir(parents=True)  # the parent's own config, no metrics: not a run
    (parallel / ".hydra" / "config.yaml").write_text("seed: 0\n")
    for k in (3, 4):
        make_run(parallel / f"seed_{k}", config(seed=k))
    runs, skipped = discover([tmp_path / "multirun", parallel, sweep / "1"])
    names = [f"{r.path.parent.name}/{r.path.name}" for r in runs]
    assert names == ["t0/0", "t0/1", "t0/10", "p/seed_3", "p/seed_4"]  # 2 before 10; 1 once
    assert [r.seed for r in runs] == [0, 1, 10, 3, 4]
    assert skipped == []
    run = runs[0]
    assert run.episodes == 5 and run.wall_time == pytest.approx(0.5)
    assert run.eval_start == "random" and run.eval_seed == 12345
    np.testing.assert_array_equal(run.evaluations["random"].policies["mddpg"]["steps"], [17] * 3)


def test_further_starts_are_read_from_eval_start_files(tmp_path: Path) -> None:
    evals = {
        "search": {"mddpg": {"steps": [30, 32]}, "p_controller": {"steps": [38, 38]}},
        "robustness": {
            "mddpg": {"steps": [65, 65], "success": [0, 0]},
            "p_controller": {"steps": [65, 65], "success": [0, 0]},
        },
    }
    make_run(tmp_path / "r", config(**{"eval.start": "search"}), evals=evals)
    assert (tmp_path / "r" / "eval_episodes.csv").is_file()
    assert (tmp_path / "r" / "eval_robustness_episodes.csv").is_file()
    (run,), _ = discover([tmp_path / "r"])
    assert sorted(run.evaluations) == ["robustness", "search"]
    np.testing.assert_array_equal(run.evaluations["search"].policies["mddpg"]["steps"], [30, 32])
    assert run.evaluations["robustness"].tests("p_controller") == 2
    assert run.evaluations["robustness"].tests("nobody") == 0


def test_interrupted_and_configless_runs_are_skipped_with_their_reason(tmp_path: Path) -> None:
    make_run(tmp_path / "ok")
    make_run(tmp_path / "cut", steps=[20, 19, 18], evals={})
    bare = make_run(tmp_path / "bare")
    (bare / ".hydra" / "config.yaml").unlink()
    broken = make_run(tmp_path / "broken")
    (broken / ".hydra" / "config.yaml").write_text("seed: [1,\n")
    runs, skipped = discover([tmp_path])
    assert [r.path.name for r in runs] == ["ok"]
    reasons = {s.path.name: s.reason for s in skipped}
    assert reasons["cut"].startswith("no evaluation files (eval_episodes.csv): interrupted")
    assert "3 training episodes" in reasons["cut"]
    assert {s.path.name: s.episodes for s in skipped}["cut"] == 3
    assert reasons["bare"] == "no .hydra/config.yaml: its variant cannot be told"
    assert "YAML syntax error" in reasons["broken"] and "config.yaml, line" in reasons["broken"]


def test_a_path_without_runs_is_one_config_error_naming_it(tmp_path: Path) -> None:
    make_run(tmp_path / "ok")
    with pytest.raises(ConfigError) as err:
        discover([tmp_path / "ok", tmp_path / "nothing"], source="conf/report.yaml", key="runs")
    text = str(err.value)
    assert text.startswith("conf/report.yaml: runs[1]: found '")
    assert "nothing', no folder; allowed: a training run folder" in text


def test_another_learners_policy_is_the_trained_one():
    from mddpg.report.discovery import TRAINED, trained_policy

    assert [trained_policy(p) for p in ("td3", "sac", "mddpg", "p_controller")] == [
        TRAINED,
        TRAINED,
        TRAINED,
        "p_controller",
    ]


def set_cell(file: Path, row: int, column: str, text: str) -> None:
    """Write ``text`` into data row ``row`` (1: the first after the header) of a CSV file."""
    lines = file.read_text().splitlines()
    cells = lines[row].split(",")
    cells[lines[0].split(",").index(column)] = text
    lines[row] = ",".join(cells)
    file.write_text("\n".join(lines) + "\n")


def test_a_cell_that_is_not_a_number_skips_the_run_naming_line_and_column(tmp_path: Path) -> None:
    """An edited or damaged CSV is not read as NaN: its run is skipped, saying where."""
    make_run(tmp_path / "ok")
    set_cell(make_run(tmp_path / "bad_eval") / "eval_episodes.csv", 1, "steps", "seventeen")
    set_cell(make_run(tmp_path / "bad_metrics") / "metrics.csv", 2, "success", "yes")
    runs, skipped = discover([tmp_path])
    assert [r.path.name for r in runs] == ["ok"]
    reasons = {s.path.name: s.reason for s in skipped}
    assert reasons["bad_eval"] == (
        "eval_episodes.csv: line 2, column steps: found 'seventeen', not a number"
    )
    assert reasons["bad_metrics"] == (
        "metrics.csv: line 3, column success: found 'yes'; allowed: a number, or empty (a "
        "metrics.csv as mddpg-train writes it)"
    )


def test_one_run_given_twice_is_refused_but_seeds_of_a_variant_are_not(tmp_path: Path) -> None:
    """A copied run folder (or two sweeps of the same seeds) would count one seed twice;
    runs that differ only in where they ran (train.progress) count once each too."""
    import shutil

    from mddpg.report.variants import check_distinct

    make_run(tmp_path / "a" / "0", config(seed=0))
    make_run(tmp_path / "a" / "1", config(seed=1))
    make_run(tmp_path / "b" / "0", config(seed=0, **{"agent.gamma": 0.9}))  # another variant
    runs, _ = discover([tmp_path])
    check_distinct(runs, "conf/report.yaml")
    shutil.copytree(tmp_path / "a" / "1", tmp_path / "c" / "1")
    runs, _ = discover([tmp_path])
    with pytest.raises(ConfigError) as err:
        check_distinct(runs, "conf/report.yaml")
    assert str(err.value) == (
        f"conf/report.yaml: runs: found one run twice: {tmp_path / 'a' / '1'} and "
        f"{tmp_path / 'c' / '1'} have seed 1 and the same config, so they would count as two "
        "independent runs; allowed: each run once (leave one of the folders out of runs=)"
    )


def test_runs_alike_but_for_a_pooled_key_of_the_report_are_one_run_twice(tmp_path: Path) -> None:
    """The duplicate check pools what the report's ``pool`` pools (before: always the default
    list, so with ``pool=[..., agent.gamma]`` seed 0 of two gammas counted twice in one
    variant)."""
    from mddpg.report.variants import DEFAULT_POOL, check_distinct

    make_run(tmp_path / "a" / "0", config(seed=0))
    make_run(tmp_path / "b" / "0", config(seed=0, **{"agent.gamma": 0.9}))
    runs, _ = discover([tmp_path])
    check_distinct(runs, "conf/report.yaml")  # two variants by default
    with pytest.raises(ConfigError, match="found one run twice: .* have seed 0"):
        check_distinct(runs, "conf/report.yaml", [*DEFAULT_POOL, "agent.gamma"])


def test_train_figures_does_not_split_variants(tmp_path: Path) -> None:
    """exp=paper's runs draw ``train.figures=first``, hand runs ``all``: one variant."""
    from mddpg.report.variants import group

    make_run(tmp_path / "a" / "0", config(seed=0, **{"train.figures": "first"}))
    make_run(tmp_path / "a" / "1", config(seed=1, **{"train.figures": "all"}))
    runs, _ = discover([tmp_path])
    assert len(group(runs)) == 1


def test_the_tables_name_the_configured_confidence() -> None:
    """bootstrap.confidence=0.8: the tables' titles say 80% (before: always 95%)."""
    from mddpg.report.tables import ci_name, claims_table, eval_table, final_table

    assert (ci_name(0.95), ci_name(0.8), ci_name(0.999)) == ("95% CI", "80% CI", "99.9% CI")
    assert claims_table([], 0.8)[0].columns[-1] == "evidence: d (> 0: a better) [80% CI]"
    assert final_table([], 100, 0.8)[0].title == "Final performance (IQM over runs [80% CI])"
    assert "[80% CI]" in eval_table([], 0.8)[0].title


def test_a_resumed_run_is_read_with_the_config_it_was_resumed_with(tmp_path: Path) -> None:
    """``resume=<run> train.episodes=40`` keeps .hydra/config.yaml (episodes 30): the report
    reads the checkpoint's config, so the run is not grouped with 30-episode runs (before:
    one variant of 30- and 40-episode runs, their windows at different stages)."""
    from mddpg.runs.files import save_checkpoint

    run = make_run(tmp_path / "a" / "0", config(seed=0, **{"train.episodes": 30}))
    (run / ".hydra" / "resume_2026-12-20_10-00-00").mkdir()
    resumed = config(seed=0, **{"train.episodes": 40})
    save_checkpoint(run / "checkpoint.pt", {"episode": 40, "config": resumed})
    make_run(tmp_path / "a" / "1", config(seed=1, **{"train.episodes": 30}))  # never resumed
    runs, _ = discover([tmp_path])
    by_seed = {r.seed: r.config["train"]["episodes"] for r in runs}
    assert by_seed == {0: 40, 1: 30}
    (run / "checkpoint.pt").write_bytes(b"not a checkpoint")
    runs, skipped = discover([tmp_path])
    assert [s.path for s in skipped] == [run] and "resumed" in skipped[0].reason
