"""Transfer, the paper's future work (Section VII): start a run from a trained run's networks.

``mddpg-train init_from=<run folder>`` loads that run's ``checkpoint.pt`` and copies its actor,
critic and their targets (weights and batch-norm statistics) into the freshly built agent; the
optimisers, the explorer and the episode counter start fresh, since the new run is a new
training on a (possibly) new task. With ``init_replay=true`` the new run also starts from the
old run's replay buffer (its transitions were collected on the old task: useful when the tasks
share their observation bounds, harmful otherwise).

What must match: the networks' sizes (``agent.actor_hidden``, ``critic_*``, ``batch_norm``) and,
with the replay, ``agent.replay_size``. A mismatch is one :class:`TransferError` naming
``init_from``, the key, both values and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mddpg.runs.files import CHECKPOINT, load_checkpoint, run_folder
from mddpg.schema import ConfigError

__all__ = ["NETWORK_KEYS", "TransferError", "check_transfer", "init_from_run"]

NETWORK_KEYS = ("actor_hidden", "critic_state_width", "critic_action_width", "critic_hidden",
                "batch_norm")  # fmt: skip
"""``agent`` keys that fix the shapes of the networks: equal in both runs."""

_NETWORKS = ("actor", "critic", "actor_target", "critic_target")


class TransferError(ConfigError):
    """``init_from`` names a run whose networks cannot start this run."""


def check_transfer(cfg: Mapping[str, Any], source: str) -> dict[str, Any] | None:
    """The checkpoint ``cfg["init_from"]`` names, checked against ``cfg`` (None without
    ``init_from``); raises :class:`TransferError` (a ConfigError) naming ``source``."""
    value = cfg.get("init_from")
    if not value:
        return None
    folder = run_folder(value, source, "init_from")  # a ResumeError (ConfigError) if none
    state = load_checkpoint(folder / CHECKPOINT)
    theirs, ours = state["config"]["agent"], cfg["agent"]
    keys = [*NETWORK_KEYS, *(("replay_size",) if cfg.get("init_replay") else ())]
    for key in keys:
        if theirs.get(key) != ours.get(key):
            raise TransferError(
                source,
                "init_from",
                f"'{value}' was trained with agent.{key}={theirs.get(key)!r}, this run has "
                f"agent.{key}={ours.get(key)!r}; allowed: a run with the same network sizes "
                "(set agent.* to the run's values)"
                + (" and agent.replay_size (with init_replay)" if key == "replay_size" else ""),
            )
    return state


def init_from_run(parts: Any, state: Mapping[str, Any], with_replay: bool) -> None:
    """Copy ``state``'s networks (and, with ``with_replay``, its replay) into ``parts``.

    The agent keeps its own optimiser state (fresh) and update count (0): only the four
    networks are taken, through :meth:`mddpg.agent.DDPG.load_state_dict` (in place, so the
    acting policy and the explorer's perturbed copy follow). The actors keep this run's
    ``action_bound`` (its ``controller.b``): the bound is a setting, not a learnt weight (a
    source trained with another b would otherwise bound this run's actions by its own)."""
    fresh = parts.agent.state_dict()
    for name in _NETWORKS:
        ours = fresh[name]
        fresh[name] = {
            k: (ours[k] if k.endswith("action_bound") and k in ours else v)
            for k, v in state["agent"][name].items()
        }
    parts.agent.load_state_dict(fresh)
    if with_replay:
        parts.replay.load_state_dict(state["replay"])


def transfer_note(cfg: Mapping[str, Any]) -> str:
    """One line for the run's summary: where its networks came from (empty without)."""
    if not cfg.get("init_from"):
        return ""
    extra = " and replay" if cfg.get("init_replay") else ""
    return f"transfer: actor, critic{extra} from {Path(str(cfg['init_from']))}"
