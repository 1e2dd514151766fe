"""The P force controller (Eqs. 6-7), its tables, and action maps for :mod:`mddpg.envs`.

A table's ``mode`` says how the policy's output is composed with the controller: Eq. 7
(``multiplicative``, the paper), ``residual`` or ``direct`` (ours); see :mod:`.p_force`.
"""

from mddpg.control.p_force import DirectActionMap, PForceController
from mddpg.control.table import (
    AXES,
    MODES,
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
    "MODES",
    "PForceController",
    "load_controller",
]
