"""Pure-numpy physics of pegs and holes (batched), gymnasium environments, task variants."""

from mddpg.envs.config import (
    START_MODES,
    EnvArgumentError,
    TaskConfig,
    TaskConfigError,
    TaskConfigWarning,
    TaskSchema,
    load_task,
)
from mddpg.envs.sim import (
    REASONS,
    ActionMap,
    BatchedPegInHole,
    Geometry,
    RewardFn,
    StepData,
    forces_batch,
    forces_one,
    sample_start,
)

__all__ = [
    "REASONS",
    "START_MODES",
    "ActionMap",
    "BatchedPegInHole",
    "EnvArgumentError",
    "Geometry",
    "RewardFn",
    "StepData",
    "TaskConfig",
    "TaskConfigError",
    "TaskConfigWarning",
    "TaskSchema",
    "forces_batch",
    "forces_one",
    "load_task",
    "sample_start",
]
