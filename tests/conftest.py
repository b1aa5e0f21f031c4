"""Shared test settings: every hypothesis test runs the same examples on every run.

``derandomize=True`` draws the examples from a fixed seed (derived from the test), so a test
that passes once passes always on the same code, and a failure reproduces; ``database=None``
keeps examples found on one machine from changing what runs on another. Tests keep their own
``max_examples``; this profile only fixes where the examples come from.
"""

from hypothesis import settings

settings.register_profile("dfgym", derandomize=True, database=None, deadline=None, print_blob=True)
settings.load_profile("dfgym")
