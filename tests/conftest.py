"""Test-wide settings and shared fixtures: property tests are derandomised, so the suite is deterministic run to
run; `bend` is the bundled river_bend map the planner tests share."""

import pytest
from hypothesis import settings

from rivernav import load_map

settings.register_profile("rivernav", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("rivernav")


@pytest.fixture(scope="session")
def bend():
    """The bundled river_bend map (GridMap), default start upstream of the default goal."""
    return load_map("river_bend")


# The files that start other processes (a wheel's venv, Dask clusters, kernels) and take longest: collected first,
# so under pytest-xdist (`make unit` gives each worker whole files, in collection order) they start at once and the
# short files fill in behind them, instead of one of them starting last while the other worker idles.
SLOW_FIRST = ("test_wheel_install.py", "test_reproduce.py", "test_experiments.py", "test_sweeps.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOW_FIRST)))  # stable: every file keeps its own order
