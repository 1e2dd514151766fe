"""Other learners on exactly mddpg-train's task, writing mddpg-train's run folders.

:mod:`mddpg.baselines.sb3` is ``mddpg-train-sb3`` (Stable-Baselines3 TD3 and SAC, the ``bench``
extra); :mod:`mddpg.baselines.config` its config schema, :mod:`mddpg.baselines.env` the
gymnasium wrappers that give SB3 mddpg-train's episode seeds and normalised observations.
"""
