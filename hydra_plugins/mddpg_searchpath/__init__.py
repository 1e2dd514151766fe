"""mddpg's Hydra plugins: the user's ``conf/`` and ``rules/`` before the shipped ones.

Hydra imports every module under the ``hydra_plugins`` namespace package when an app starts; the
plugins live in :mod:`hydra_plugins.mddpg_searchpath.mddpg_searchpath`.
"""
