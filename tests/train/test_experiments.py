"""The paper's experiments as configs (conf/exp/fig*.yaml, paper, transfer; conf/variant/)."""

from __future__ import annotations

import pytest
import yaml

from mddpg.config import CONF_DIR, compose_plain
from mddpg.runs.compose import check_config

FIGURES = ("fig7", "fig8", "fig10", "fig11", "fig12")


def variants(exp: str) -> list[str]:
    """The variants ``mddpg-train -m exp=<exp>`` sweeps over."""
    raw = yaml.safe_load((CONF_DIR / "exp" / f"{exp}.yaml").read_text())
    return raw["hydra"]["sweeper"]["params"]["variant"].split(",")


def composed(exp: str, variant: str, *more: str) -> dict:
    return compose_plain("train", [f"exp={exp}", f"variant={variant}", *more])


@pytest.mark.parametrize("exp", [*FIGURES, "paper", "transfer"])
def test_every_variant_composes_and_checks(exp):
    for v in variants(exp):
        cfg = composed(exp, v)
        check_config(cfg)
        assert cfg["seeds"] == 20 and cfg["train"]["parallel_seeds"] == 20


def test_seeds_override_changes_the_count():
    cfg = composed("fig7", "sim_fuzzy_ou", "seeds=5")
    assert cfg["train"]["parallel_seeds"] == 5


def test_paper_is_every_figure_once():
    union = {v for f in FIGURES for v in variants(f)}
    paper = variants("paper")
    assert len(paper) == len(set(paper)) and set(paper) == union


@pytest.mark.parametrize(
    ("variant", "task", "reward", "exploration", "mode"),
    [
        ("sim_fuzzy_ou", "dual_peg", "fuzzy", "ou", "multiplicative"),
        ("sim_time_force_param", "dual_peg", "time_force", "param", "multiplicative"),
        ("sim_fuzzy_none", "dual_peg", "fuzzy", "none", "multiplicative"),
        ("robot_time", "dual_peg_robot", "time", "feedback", "multiplicative"),
        ("robot_fuzzy_residual", "dual_peg_robot", "fuzzy", "feedback", "residual"),
    ],
)
def test_variants_are_what_their_names_say(variant, task, reward, exploration, mode):
    cfg = composed("paper", variant)
    assert cfg["task"]["name"] == task
    assert cfg["reward"]["kind"] == reward
    assert cfg["exploration"]["kind"] == exploration
    assert cfg["controller"]["mode"] == mode


def test_robot_variants_use_the_robot_schedule_and_both_starts():
    for v in variants("paper"):
        cfg = composed("paper", v)
        if not v.startswith("robot_"):
            assert cfg["train"]["episodes"] == 1000 and cfg["train"]["updates_every"] == 10
            continue
        assert (cfg["train"]["episodes"], cfg["train"]["updates_every"]) == (200, 1)
        assert cfg["train"]["updates"] == 50
        assert cfg["eval"]["start"] == "search"
        assert cfg["eval"]["extra_starts"] == ["robustness"]
        assert cfg["controller"]["kp"]["z"] == pytest.approx(0.015)  # paper_robot's gains


def test_figure_variants_match_their_claims():
    assert {composed("fig7", v)["reward"]["kind"] for v in variants("fig7")} == {
        "fuzzy",
        "time_force",
    }
    kinds = {composed("fig8", v)["exploration"]["kind"] for v in variants("fig8")}
    assert kinds == {"none", "ou", "feedback_ou", "param", "feedback_param", "feedback"}
    modes = {composed("fig12", v)["controller"]["mode"] for v in variants("fig12")}
    assert modes == {"multiplicative", "residual"}


def test_transfer_variants_change_the_task():
    tasks = {v: composed("transfer", v)["task"] for v in variants("transfer")}
    assert tasks["transfer_triple_peg"]["name"] == "triple_peg"
    assert tasks["transfer_quad_peg"]["name"] == "quad_peg"
    assert tasks["transfer_chamfered"]["holes"]["chamfer"] == 0.5
    assert tasks["transfer_robot"]["name"] == "dual_peg_robot"


def test_the_tuned_exploration_table_loads_and_differs_only_in_the_tuned_bounds():
    from mddpg.exploration import parse_bounds

    paper = compose_plain("train", [])["exploration_rules"]
    tuned = compose_plain("train", ["rules/exploration@exploration_rules=tuned_robot"])
    tuned = tuned["exploration_rules"]
    parse_bounds(tuned, source="rules/exploration/tuned_robot.yaml")
    changed = {
        (group, key)
        for group in paper
        for key in paper[group]
        if paper[group][key] != tuned[group][key]
    }
    assert changed == {
        ("action_noise", "b_sigma"),
        ("action_noise", "b_mu"),
        ("param_noise", "update_rate"),
        ("param_noise", "epsilon"),
    }
