"""Hypothesis runs the same examples on every run (CI must not pass or fail by chance); set
HYPOTHESIS_PROFILE=explore for fresh random examples, many more of them, while developing."""

import os

from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", max_examples=500, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))
