"""Shared test settings: hypothesis runs derandomised, so CI sees the same examples every run."""

from hypothesis import settings

settings.register_profile("mddpg", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("mddpg")
