"""The P force controller (Eqs. 6-7) and action maps for :mod:`mddpg.envs`."""

from mddpg.control.p_force import (
    AXES,
    ControllerConfigError,
    ControllerTable,
    DirectActionMap,
    PForceController,
    load_controller,
)

__all__ = [
    "AXES",
    "ControllerConfigError",
    "ControllerTable",
    "DirectActionMap",
    "PForceController",
    "load_controller",
]
