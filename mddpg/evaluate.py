"""``mddpg-eval run=<run folder>``: a trained run's policy and the P controller side by side.

Both run from the same start poses (episode ``i`` from ``reset(seed=seed + i)``); results go to
``<run>/eval/<start>_<time>/``: ``eval_<start>_episodes.csv``, ``_summary.csv``/``.txt`` and
``_forces.png``. The test protocol itself is :mod:`mddpg.runs.evaluation`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from mddpg.cli import hydra_app
from mddpg.runs.compose import StartName, check_start_pose
from mddpg.runs.evaluation import (  # noqa: F401  (re-exported for users of mddpg.evaluate)
    EpisodeTrace,
    evaluate_policies,
    format_summary,
    run_test_episode,
    summarise,
    write_results,
    zero_policy,
)
from mddpg.schema import Int, Num, Schema, Seed, validate


class EvalAppSchema(Schema):
    """``conf/eval.yaml``."""

    run: str
    episodes: Int = Field(ge=1)
    start: StartName
    seed: Seed
    pose: list[Num] | None = None
    env: dict[str, Any] | None = None  # env=robot: where to evaluate (else the run's own env)
    robot: dict[str, Any] | None = None
    train: dict[str, Any] | None = None  # set by conf/env/robot.yaml for training; unused here
    eval: dict[str, Any] | None = None

    @model_validator(mode="after")
    def _pose(self) -> EvalAppSchema:
        return check_start_pose(self)


def evaluate_run(
    run_dir: Path,
    episodes: int,
    start: str,
    seed: int,
    out_dir: Path,
    pose: Any = None,
    env: dict[str, Any] | None = None,
) -> Any:
    """Rebuild ``run_dir``'s parts from its checkpoint (weights restored) and compare; ``env``
    (``{"env": {...}, "robot": {...}}``) replaces the run's own env (e.g. a simulation run
    tested on the robot)."""
    from mddpg.robot.config import env_factory
    from mddpg.runs.compose import build
    from mddpg.runs.evaluation import compare_with_p_controller
    from mddpg.runs.files import CHECKPOINT, load_checkpoint, restore

    state = load_checkpoint(run_dir / CHECKPOINT)
    saved = dict(state["config"])
    source = f"{run_dir / CHECKPOINT} (the run's config)"
    if env is not None:
        saved.update(env)
        source = "conf/eval.yaml (env)"
    parts = build(saved, {"app": source}, env=env_factory(saved, source))
    getattr(parts.env, "unwrapped", parts.env).task.check_pose(pose, "conf/eval.yaml")
    restore(parts, state)
    summaries = compare_with_p_controller(
        parts, episodes, seed, start, out_dir, f"eval_{start}", run_dir.name, pose
    )
    print(f"trained for {state['episode']} episodes; wrote results to {out_dir}")
    return summaries


@hydra_app("eval", schema=EvalAppSchema)
def main(cfg: Any) -> None:
    """Hydra entry point of ``mddpg-eval``."""
    from hydra.core.hydra_config import HydraConfig

    from mddpg.config import to_plain

    app = validate(EvalAppSchema, to_plain(cfg), "conf/eval.yaml")  # run: checked by Hydra's
    # run dir resolver (mddpg.cli), before any folder is made
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    env = None if app.env is None else {"env": app.env, "robot": app.robot}
    evaluate_run(Path(app.run), app.episodes, app.start, app.seed, out_dir, app.pose, env)


if __name__ == "__main__":
    main()
