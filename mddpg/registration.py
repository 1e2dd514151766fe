"""gymnasium registration of ``mddpg/PegInHole-v0`` and the factories behind it.

``gymnasium.make("mddpg/PegInHole-v0", task="dual_peg", controller="paper_sim")`` gives one
environment; ``gymnasium.make_vec("mddpg/PegInHole-v0", num_envs=N,
vectorization_mode="vector_entry_point", ...)`` the batched simulator. Keyword arguments:

* ``task``: a name in ``conf/task/``, a YAML path, a mapping or a :class:`TaskConfig`;
* ``controller``: a table name in ``rules/controller/``, a mapping, a ``ControllerTable``, or
  ``None`` for direct pose increments (``DirectActionMap``), or any :class:`ActionMap`;
* ``reward_fn``: a batched reward function of :class:`mddpg.envs.StepData` (None: reward 0);
* ``start``: ``random`` | ``robustness`` | ``exact`` overrides the task's ``start.mode``;
* ``task_overrides``: dotted key paths for :func:`load_task`, e.g. ``{"contact.friction": 0.1}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mddpg.control import ControllerTable, DirectActionMap, PForceController
from mddpg.envs import ActionMap, RewardFn, TaskConfig, load_task
from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv

ENV_ID = "mddpg/PegInHole-v0"

__all__ = ["ENV_ID", "register", "make_env", "make_vec_env", "make_action_map"]


def make_action_map(controller: Any = "paper_sim") -> ActionMap:
    """``None`` -> direct increments; a name/mapping/table -> the P controller; else as given."""
    if controller is None:
        return DirectActionMap()
    if isinstance(controller, str | Mapping | ControllerTable):
        return PForceController(controller)
    if isinstance(controller, ActionMap):
        return controller
    raise TypeError(
        f"controller must be None, a table name, mapping or ActionMap; got {controller!r}"
    )


def _task(task: Any, start: str | None, task_overrides: Mapping[str, Any] | None) -> TaskConfig:
    over = dict(task_overrides or {})
    if start is not None:
        over["start.mode"] = start
    if isinstance(task, TaskConfig) and over:
        raise ValueError("task overrides need a task name, path or mapping")
    return load_task(task, **over)


def make_env(
    task: Any = "dual_peg",
    controller: Any = "paper_sim",
    reward_fn: RewardFn | None = None,
    start: str | None = None,
    task_overrides: Mapping[str, Any] | None = None,
) -> PegInHoleEnv:
    """One environment (the gymnasium ``entry_point``)."""
    return PegInHoleEnv(_task(task, start, task_overrides), make_action_map(controller), reward_fn)


def make_vec_env(
    num_envs: int = 1,
    task: Any = "dual_peg",
    controller: Any = "paper_sim",
    reward_fn: RewardFn | None = None,
    start: str | None = None,
    task_overrides: Mapping[str, Any] | None = None,
    **_ignored: Any,
) -> PegInHoleVectorEnv:
    """N environments stepped in one numpy call (the gymnasium ``vector_entry_point``)."""
    t = _task(task, start, task_overrides)
    return PegInHoleVectorEnv(t, make_action_map(controller), num_envs, reward_fn)


def register() -> None:
    """Register :data:`ENV_ID` once (idempotent)."""
    import gymnasium

    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(
        id=ENV_ID,
        entry_point="mddpg.registration:make_env",
        vector_entry_point="mddpg.registration:make_vec_env",
        max_episode_steps=None,
        disable_env_checker=False,
    )
