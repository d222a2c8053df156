"""Test-wide settings: property tests are derandomised, so the suite is deterministic run to run."""

from hypothesis import settings

settings.register_profile("rivernav", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("rivernav")
