"""The search-phase start (Section VI-A) and the robustness perturbation about a pivot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mddpg.envs import TaskConfigError, load_task
from mddpg.envs.sim import Geometry, forces_batch, perturbed_start, sample_start
from mddpg.registration import make_env


def test_search_starts_are_in_contact_within_the_force_range() -> None:
    task = load_task("dual_peg", **{"start.mode": "search"})
    geom = Geometry.from_task(task)
    poses = sample_start(task, geom, np.random.default_rng(0), 200)
    fm, depths = forces_batch(geom, poses)
    f = np.abs(fm[:, :3]).max(axis=1)
    lo, hi = task.start_search.force_range
    assert (f >= lo).all() and (f <= hi).all()
    assert (np.abs(fm[:, 3:]).max(axis=1) < task.max_moment).all()
    # the search stops at first contact: one descent step earlier there was less than lo
    s = task.start_search
    assert depths.min() > -s.height and depths.max() < 0.5  # near the top face, not inside
    # approach errors are drawn within their ranges
    assert np.abs(poses[:, 0]).max() <= s.xy + s.max_steps * s.noise[0]
    assert len({round(p, 9) for p in poses[:, 0]}) == 200


def test_from_search_starts_on_the_rigid_dual_peg_the_p_controller_presses_past_the_limit() -> None:
    """A search stops at the first contact, often with a tip on a top face (0.1 mm approach
    error, 0.02 mm clearance). With contact continuity the tip cannot slide into its hole
    through the face, and the P controller's 2 mm descent on a 200 N/mm face breaks the force
    limit: the rigid model cannot insert from there (the compliant robot task is issue 8)."""
    env = make_env(task="dual_peg", start="search")
    reasons, on_face = [], 0
    for seed in range(10):
        env.reset(seed=seed)
        on_face += int(min(env.unwrapped.in_hole) == 0.0)
        while True:
            _, _, term, trunc, info = env.step(np.zeros(6))
            if term or trunc:
                break
        reasons.append(info["reason"])
    assert on_face >= 8
    assert reasons == ["force_limit"] * 10


def test_search_descends_by_step_until_the_first_contact() -> None:
    """Hand-computed: holes 0.5 mm off the peg axes (beyond the 0.02 mm clearance), no approach
    error or noise, tips 0.3 mm above the faces, 0.07 mm per step: after 4 steps the tips are
    0.02 mm above, after 5 they are 0.05 mm into the faces, max |F| = 2 pegs x 200 N/mm x 0.05
    mm = 20 N >= 1 N: the search stops there."""
    over = {
        "start.mode": "search",
        "holes.offsets": [[0.5, 0.0], [0.5, 0.0]],
        "start.search.xy": 0.0,
        "start.search.angles": [0.0, 0.0, 0.0],
        "start.search.noise": [0.0] * 6,
        "start.search.height": 0.3,
        "start.search.step": 0.07,
    }
    task = load_task("dual_peg", **over)
    geom = Geometry.from_task(task)
    p = sample_start(task, geom, np.random.default_rng(1), 1)[0]
    z0 = task.nominal_pose(-0.3)[2]
    assert p[2] == pytest.approx(z0 - 5 * 0.07, abs=1e-12)
    fm, depths = forces_batch(geom, p[None])
    np.testing.assert_allclose(depths[0], [0.05, 0.05], atol=1e-9)
    assert fm[0, 2] == pytest.approx(20.0, rel=1e-6)


def test_no_contact_is_a_task_error_naming_the_search_keys() -> None:
    task = load_task(
        "dual_peg",
        **{"start.mode": "search", "start.search.max_steps": 2, "start.max_tries": 2},
    )
    with pytest.raises(TaskConfigError, match=r"start.search: no search reached contact"):
        sample_start(task, Geometry.from_task(task), np.random.default_rng(0), 4)


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"start.search": None, "start.mode": "search"}, "start.search: found nothing (null)"),
        ({"start.search.force_range": [5.0, 2.0]}, "start.search.force_range: found [5, 2]"),
        ({"start.search.force_range": [1.0, 200.0]}, "hi < episode.max_force = 150"),
        ({"start.search.noise": [0, 0, 0.1, 0, 0, 0]}, "start.search.noise[2]: found the number"),
        ({"start.search.step": 0.0}, "start.search.step: found the number 0.0"),
        ({"start.search.step": math.nan}, "start.search.step: found the number nan"),
        ({"start.robustness.after": "serch"}, "start.robustness.after: found the text 'serch'"),
    ],
)
def test_search_config_mistakes(over: dict, message: str) -> None:
    with pytest.raises(TaskConfigError) as info:
        load_task("dual_peg", **over)
    assert message in str(info.value)


@pytest.mark.filterwarnings("ignore:.*bounds")  # 90 deg is beyond the normalisation bounds
def test_robustness_rotates_about_the_pivot_and_shifts_along_y() -> None:
    """Hand-computed: a rotation of 90 deg about the pivot (10, 0) takes O' at (0, 0) to
    (10, -10); then the shift adds 0.1 mm along Y; Oz grows by the rotation."""
    over = {
        "start.robustness.rotate_z": 90.0,
        "start.robustness.shift_y": 0.1,
        "start.robustness.pivot": [10.0, 0.0],
    }
    task = load_task("dual_peg", **over)
    p = perturbed_start(task, np.array([[0.0, 0.0, 150.0, 0.1, 0.2, 0.3]]))[0]
    np.testing.assert_allclose(p, [10.0, -9.9, 150.0, 0.1, 0.2, 90.3], atol=1e-12)
    plain = load_task("dual_peg")  # pivot null: the tool point stays, only Oz and Py change
    q = perturbed_start(plain, np.array([[0.05, 0.0, 150.0, 0.0, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(q, [0.05, 0.1, 150.0, 0.0, 0.0, 1.0], atol=1e-12)


def test_robustness_after_search_starts_from_a_search() -> None:
    task = load_task("dual_peg", **{"start.robustness.after": "search"})
    geom = Geometry.from_task(task)
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    robust = sample_start(task, geom, rng_a, 5, mode="robustness")
    searched = sample_start(task, geom, rng_b, 5, mode="search")
    np.testing.assert_allclose(robust, perturbed_start(task, searched), atol=1e-12)
    coaxial = sample_start(load_task("dual_peg"), geom, np.random.default_rng(3), 1, "robustness")
    assert coaxial[0, 2] != pytest.approx(robust[0, 2])
