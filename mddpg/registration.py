"""gymnasium registration of ``mddpg/PegInHole-v0`` and the factories behind it.

``gymnasium.make("mddpg/PegInHole-v0", task="dual_peg", controller="paper_sim")`` gives one
environment; ``gymnasium.make_vec("mddpg/PegInHole-v0", num_envs=N,
vectorization_mode="vector_entry_point", ...)`` the batched simulator. Keyword arguments (the
same for both; any other raises :class:`mddpg.envs.EnvArgumentError` with a "did you mean"):

* ``task``: a task name (``conf/task/<name>.yaml``, the user's ``./conf/task`` folders first, as
  :func:`mddpg.envs.load_task`), a YAML path, a mapping or a :class:`TaskConfig`;
* ``controller``: a table name in ``rules/controller/`` (the user's folders first), a mapping, a
  ``ControllerTable``, ``None`` for direct pose increments (``DirectActionMap``), or any
  :class:`ActionMap`;
* ``reward_fn``: the reward. ``None`` (default) or ``"fuzzy"``: the paper's fuzzy reward
  (:class:`mddpg.rewards.FuzzyReward` with the table ``reward/paper``, the success bonus r1 and
  the reward's default failure penalty); ``"time"`` / ``"time_force"``: the paper's "accurate"
  rewards; ``"zero"``: reward 0 on every step; or any batched function of
  :class:`mddpg.envs.StepData` returning ``(N,)`` floats (e.g. ``FuzzyReward("my_table.yaml")``);
* ``start``: ``random`` | ``robustness`` | ``exact`` overrides the task's ``start.mode``;
* ``task_overrides``: dotted key paths for :func:`load_task`, e.g. ``{"contact.friction": 0.1}``;
* ``render_mode``: only ``None`` (the simulator does not render).

``make_vec`` also passes ``num_envs`` (>= 1); gymnasium would pass ``max_episode_steps`` only if
given, which is refused here (the episode length is the task's ``episode.k_max``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:  # the simulator is imported on first use: `import mddpg` stays light
    import numpy as np

    from mddpg.envs import RewardFn, StepData, TaskConfig
    from mddpg.envs.gym_env import PegInHoleEnv, PegInHoleVectorEnv

ENV_ID = "mddpg/PegInHole-v0"
DEFAULT_REWARD_TABLE = "reward/paper"
REWARD_NAMES = ("fuzzy", "time", "time_force", "zero")
KWARGS = ("task", "controller", "reward_fn", "start", "task_overrides", "render_mode")
VEC_KWARGS = ("num_envs", *KWARGS)

__all__ = [
    "DEFAULT_REWARD_TABLE",
    "ENV_ID",
    "make_env",
    "make_reward_fn",
    "make_vec_env",
    "register",
]


def _refuse(key: str, value: Any, allowed: str, call: str = ENV_ID) -> NoReturn:
    """Raise the one-line :class:`mddpg.envs.EnvArgumentError` for a keyword argument."""
    from mddpg.envs import EnvArgumentError
    from mddpg.schema import describe

    raise EnvArgumentError(call, key, f"found {describe(value)}; allowed: {allowed}")


def _zero_reward(step: StepData) -> np.ndarray:
    import numpy as np

    return np.zeros(np.shape(step.depth))


def make_reward_fn(reward_fn: Any = None) -> RewardFn:
    """The reward of the environments made here (see the module docstring for the choices)."""
    if callable(reward_fn):
        return reward_fn
    if reward_fn is None or reward_fn == "fuzzy":
        from mddpg.resources import find_file
        from mddpg.rewards import FuzzyReward

        return FuzzyReward(find_file("rules", DEFAULT_REWARD_TABLE, "reward table"))
    if reward_fn == "zero":
        return _zero_reward
    if reward_fn in ("time", "time_force"):
        from mddpg.rewards import TimeForceReward, TimeReward

        return TimeReward() if reward_fn == "time" else TimeForceReward()
    from mddpg.schema import did_you_mean

    hint = did_you_mean(reward_fn, REWARD_NAMES) if isinstance(reward_fn, str) else ""
    _refuse(
        "reward_fn",
        reward_fn,
        f"None (the paper's fuzzy reward), {', '.join(REWARD_NAMES)}, or a function of "
        f"StepData{hint}",
    )


def _check_common(
    unknown: Mapping[str, Any], allowed: tuple[str, ...], call: str, render_mode: Any
) -> None:
    """Unknown keyword arguments (with a "did you mean") and a render mode are refused."""
    from mddpg.envs import EnvArgumentError
    from mddpg.schema import did_you_mean

    for key in unknown:
        raise EnvArgumentError(
            f"{call}('{ENV_ID}')",
            key,
            f"unknown keyword argument; allowed: {', '.join(allowed)}{did_you_mean(key, allowed)}",
        )
    if render_mode is not None:
        _refuse(
            "render_mode",
            render_mode,
            "None (the simulator does not render; plot episodes with mddpg-plot-episode)",
        )


def _task(task: Any, start: Any, task_overrides: Any) -> TaskConfig:
    from mddpg.envs import load_task

    if task_overrides is not None and not isinstance(task_overrides, Mapping):
        _refuse("task_overrides", task_overrides, "a mapping of dotted task keys to values")
    over = dict(task_overrides or {})
    if start is not None:
        over["start.mode"] = start
    return load_task(task, **over)


def make_env(
    task: Any = "dual_peg",
    controller: Any = "paper_sim",
    reward_fn: Any = None,
    start: str | None = None,
    task_overrides: Mapping[str, Any] | None = None,
    render_mode: str | None = None,
    **unknown: Any,
) -> PegInHoleEnv:
    """One environment (the gymnasium ``entry_point``)."""
    from mddpg.envs.gym_env import PegInHoleEnv

    _check_common(unknown, KWARGS, "gymnasium.make", render_mode)
    t = _task(task, start, task_overrides)
    from mddpg.runs.compose import make_action_map

    return PegInHoleEnv(t, make_action_map(controller), make_reward_fn(reward_fn))


def make_vec_env(
    num_envs: int = 1,
    task: Any = "dual_peg",
    controller: Any = "paper_sim",
    reward_fn: Any = None,
    start: str | None = None,
    task_overrides: Mapping[str, Any] | None = None,
    render_mode: str | None = None,
    max_episode_steps: int | None = None,
    **unknown: Any,
) -> PegInHoleVectorEnv:
    """N environments stepped in one numpy call (the gymnasium ``vector_entry_point``)."""
    import numpy as np

    from mddpg.envs.gym_env import PegInHoleVectorEnv

    _check_common(unknown, VEC_KWARGS, "gymnasium.make_vec", render_mode)
    if max_episode_steps is not None:
        _refuse(
            "max_episode_steps",
            max_episode_steps,
            "None (the episode length is the task's episode.k_max: pass "
            "task_overrides={'episode.k_max': n})",
        )
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
        _refuse("num_envs", num_envs, "a whole number >= 1")
    t = _task(task, start, task_overrides)
    from mddpg.runs.compose import make_action_map

    amap, reward = make_action_map(controller), make_reward_fn(reward_fn)
    return PegInHoleVectorEnv(t, amap, int(num_envs), reward)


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
