"""The P force controller (Eqs. 6-7), its tables, and action maps for :mod:`mddpg.envs`."""

from mddpg.control.p_force import DirectActionMap, PForceController
from mddpg.control.table import (
    AXES,
    ControllerConfigError,
    ControllerSchema,
    ControllerTable,
    load_controller,
)

__all__ = [
    "AXES",
    "ControllerConfigError",
    "ControllerSchema",
    "ControllerTable",
    "DirectActionMap",
    "PForceController",
    "load_controller",
]
