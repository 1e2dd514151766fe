"""Variants: configs equal but the pooled keys, hashes, short labels, selection."""

from __future__ import annotations

from pathlib import Path

from mddpg.report.discovery import discover
from mddpg.report.variants import config_hash, flatten, group, identity, labels, select

from .runs import config, make_run


def _variants(tmp_path: Path, cfgs: list[dict]) -> list:
    for i, cfg in enumerate(cfgs):
        make_run(tmp_path / str(i), cfg)
    runs, _ = discover([tmp_path])
    return group(runs)


def test_runs_differing_in_seed_and_run_location_keys_are_one_variant(tmp_path: Path) -> None:
    variants = _variants(
        tmp_path,
        [
            config(seed=0),
            config(seed=1, **{"train.progress": True, "resume": "outputs/train/x"}),
            config(seed=2, seeds=4, **{"train.tensorboard": False}),
            config(seed=0, **{"exploration.kind": "ou"}),
        ],
    )
    assert [len(v.runs) for v in variants] == [3, 1]
    assert [v.id for v in variants] == ["V1", "V2"]
    assert variants[0].seeds == [0, 1, 2]
    assert variants[0].label == "exploration=feedback"
    assert variants[1].label == "exploration=ou"
    assert variants[1].differs == {"exploration.kind": "ou"}
    assert len(variants[0].hash) == 12 and variants[0].hash != variants[1].hash


def test_hash_is_of_the_config_without_pooled_keys_and_key_order() -> None:
    a = identity(config(seed=0), ["seed", "seeds", "resume", "train.progress"])
    b = identity(config(seed=7), ["seed", "seeds", "resume", "train.progress"])
    assert "seed" not in a and "train.progress" not in a and "train.episodes" in a
    assert config_hash(a) == config_hash(b) == config_hash(dict(reversed(list(a.items()))))
    assert flatten({"a": {"b": 1, "c": [1, 2]}, "d": {}}) == {"a.b": 1, "a.c": [1, 2], "d": {}}


def test_labels_name_the_values_that_tell_variants_apart() -> None:
    grid = [
        flatten(config(**{"reward.kind": r, "exploration.kind": e}))
        for r in ("fuzzy", "time_force")
        for e in ("ou", "param")
    ]
    assert labels(grid) == [
        "reward=fuzzy exploration=ou",
        "reward=fuzzy exploration=param",
        "reward=time_force exploration=ou",
        "reward=time_force exploration=param",
    ]
    # keys that follow from one already taken (the task's own values) are not repeated
    tasks = [
        flatten(config()),
        flatten(config(**{"task.name": "dual_peg_robot", "task.episode.k_max": 65})),
    ]
    assert labels(tasks) == ["task=dual_peg", "task=dual_peg_robot"]
    # a key that is not a name is shown in full
    gains = [flatten(config(**{"controller.kp.z": z})) for z in (0.02, 0.015)]
    assert labels(gains) == ["controller.kp.z=0.02", "controller.kp.z=0.015"]
    assert labels([flatten(config())]) == ["task=dual_peg reward=fuzzy exploration=feedback"]


def test_long_labels_leave_out_the_values_most_variants_share() -> None:
    explorations = ("none", "ou", "param", "feedback_ou", "feedback_param", "feedback")
    cfgs = [flatten(config(**{"exploration.kind": e})) for e in explorations]
    cfgs.append(flatten(config(**{"task.name": "dual_peg_robot", "controller.mode": "residual"})))
    out = labels(cfgs, width=30)
    assert out[:6] == [f"exploration={e}" for e in explorations]
    # task.name tells the last apart: controller.mode, which follows it here, is not taken
    assert out[6] == "task=dual_peg_robot exploration=feedback"
    full = labels(cfgs, width=1000)
    assert full[0] == "task=dual_peg exploration=none"


def test_select_matches_numbers_as_numbers_and_lists_as_any_of(tmp_path: Path) -> None:
    variants = _variants(
        tmp_path,
        [
            config(**{"exploration.kind": "ou", "controller.b": 0.2}),
            config(**{"exploration.kind": "param", "controller.b": 0.3}),
            config(**{"exploration.kind": "none", "controller.b": 1}),
        ],
    )
    assert [v.id for v in select(variants, {"exploration.kind": ["ou", "param"]})] == ["V1", "V2"]
    assert [v.id for v in select(variants, {"controller.b": 1.0})] == ["V3"]
    assert [v.id for v in select(variants, {"controller.b": "0.3"})] == ["V2"]
    assert select(variants, {"no.such.key": 1}) == []


def test_a_pool_key_of_no_run_is_refused_with_a_hint(tmp_path: Path) -> None:
    """``pool=[sed]`` would pool nothing and split the variants by seed, silently."""
    import pytest

    from mddpg.report.variants import DEFAULT_POOL, check_pool
    from mddpg.schema import ConfigError

    for i in range(2):
        make_run(tmp_path / str(i), config(seed=i))
    runs, _ = discover([tmp_path])
    check_pool([*DEFAULT_POOL, "agent", "agent.gamma", "train"], runs, "src")  # keys and above
    with pytest.raises(ConfigError) as err:
        check_pool(["sed"], runs, "src")
    assert str(err.value).startswith("src: pool: found 'sed', a key of none of the runs' composed")
    assert str(err.value).endswith("(did you mean 'seed'?)")


def test_the_report_config_pools_runs_older_than_its_pool_keys(tmp_path: Path) -> None:
    """Runs trained before ``train.parallel_exact`` existed (no such key in their configs) are
    reported with conf/report.yaml's pool, not refused as a misspelt pool key."""
    import yaml

    from mddpg.config import REPO_ROOT
    from mddpg.report.variants import check_pool

    old = config(seed=0)
    old["train"].pop("parallel_exact", None)
    make_run(tmp_path / "old", old)
    runs, _ = discover([tmp_path])
    pool = yaml.safe_load((REPO_ROOT / "conf" / "report.yaml").read_text())["pool"]
    assert "train.parallel_exact" in pool
    check_pool(pool, runs, "src")


def test_mddpg_and_stable_baselines3_runs_are_labelled_by_algorithm(tmp_path: Path) -> None:
    """mddpg-train runs beside mddpg-train-sb3 runs (an ``sb3`` node, saved by Hydra with its
    interpolations ``${agent.gamma}``): labels name the algorithm, the values are resolved, and
    the MDDPG variant's differs names the node it lacks once, not each of its keys."""
    sb3 = {"algo": "td3", "gamma": "${agent.gamma}", "td3": {"policy_delay": 2}}
    variants = _variants(
        tmp_path,
        [
            config(seed=0),
            config(seed=0, sb3=sb3, **{"agent.gamma": 0.9}),
            config(seed=1, sb3={**sb3, "algo": "sac"}, **{"agent.gamma": 0.9}),
        ],
    )
    assert [v.label for v in variants] == ["algorithm=mddpg", "algorithm=td3", "algorithm=sac"]
    assert variants[1].config["sb3.gamma"] == 0.9  # resolved, as the run used it
    assert variants[0].differs == {"agent.gamma": 0.95, "sb3": None}
    assert variants[2].differs["sb3.algo"] == "sac"
    alone = _variants(tmp_path / "alone", [config(seed=0), config(**{"reward.kind": "time"})])
    assert [v.label for v in alone] == ["reward=fuzzy", "reward=time"]  # MDDPG only: as before


def test_a_config_whose_interpolation_does_not_resolve_is_read_as_saved(tmp_path: Path) -> None:
    cfg = config(seed=0, note="${not.a.key}")
    (variant,) = _variants(tmp_path, [cfg])
    assert variant.config["note"] == "${not.a.key}"
