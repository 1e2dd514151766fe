"""The robot-like task ``dual_peg_robot`` (issue 8, item 4): the P controller as the paper reports
it on its robot, inserting from search-phase starts and stalling from the robustness start."""

from __future__ import annotations

import numpy as np

from mddpg.config import compose_plain
from mddpg.envs import load_task
from mddpg.registration import make_env


def run_p_controller(start: str, seeds: range) -> tuple[list[str], float]:
    env = make_env(task="dual_peg_robot", controller="paper_robot", start=start, reward_fn="zero")
    reasons, peak = [], 0.0
    for seed in seeds:
        env.reset(seed=seed)
        while True:
            _, _, term, trunc, info = env.step(np.zeros(6))
            peak = max(peak, info["f_max"])
            assert info["solve_converged"]
            if term or trunc:
                break
        reasons.append(info["reason"])
    return reasons, peak


def test_the_task_is_the_robot_platform() -> None:
    t = load_task("dual_peg_robot")
    assert (t.max_force, t.max_moment, t.k_max, t.goal_depth) == (80.0, 5.0, 65, 40.0)
    assert t.start_mode == "search" and t.robust_after == "search"
    assert t.peg_xy == ((-100.0, 0.0), (100.0, 0.0))
    cfg = compose_plain("train", ["exp=robot_task"])  # the task with the robot's gains
    assert cfg["task"]["name"] == "dual_peg_robot"
    assert cfg["controller"]["kp"]["z"] == 0.015 and cfg["controller"]["f_ref"]["z"] == 70.0
    over = compose_plain("train", ["exp=robot_task", "controller.mode=residual"])
    assert over["controller"]["mode"] == "residual" and over["controller"]["kp"]["z"] == 0.015


def test_the_p_controller_inserts_from_search_starts() -> None:
    reasons, peak = run_p_controller("search", range(12))
    assert reasons == ["success"] * 12
    assert peak < 30.0


def test_the_p_controller_stalls_from_the_robustness_start_as_in_the_paper() -> None:
    """Section VI-B: it "cannot decrease the contact forces Fz and then exceeds the maximum
    steps": pressing at about F_ref = 70 N on the top faces until K_max, below the 80 N limit."""
    reasons, peak = run_p_controller("robustness", range(6))
    assert reasons == ["max_steps"] * 6
    assert 60.0 < peak < 80.0
