"""mddpg: model-driven DDPG with fuzzy reward and feedback exploration for multiple peg-in-hole.

Reference implementation of Xu et al., IEEE TII 2019. Importing the package registers the
gymnasium environment ``mddpg/PegInHole-v0`` (see :mod:`mddpg.registration`).
"""

from mddpg.registration import register as _register

__version__ = "0.1.0"

_register()
