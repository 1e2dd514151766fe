"""mddpg: model-driven DDPG with fuzzy reward and feedback exploration for multiple peg-in-hole.

Reference implementation of Xu et al., IEEE TII 2019. Importing the package registers the
gymnasium environment ``mddpg/PegInHole-v0`` (once the simulator is present).
"""

__version__ = "0.1.0"

try:  # the simulator registers the gymnasium environment
    from mddpg.registration import register as _register
except ModuleNotFoundError as _exc:  # pragma: no cover - only while the simulator is absent
    if _exc.name != "mddpg.registration":
        raise
else:
    _register()
