"""Where the env gets its current and its vessel: `rivernav.flow` and `rivernav.energy`, cached per map.

While those modules are still being written the env falls back to still water and a placeholder
power curve, so it stays usable; the fallbacks disappear on their own once the real classes import.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from rivernav.maps import GridMap, as_points

PLACEHOLDER_SERVICE_SPEED = 3.0  # m/s, a small inland vessel (used only until rivernav.energy lands)
PLACEHOLDER_POWER_AT_SERVICE = 50e3  # W at 3 m/s; cubic in speed (used only until rivernav.energy lands)


class StillWater:
    """No current anywhere: the fallback flow, and `FlowField.zero` in spirit."""

    max_speed = 0.0

    def velocity(self, points) -> np.ndarray:
        return np.zeros((len(as_points(points)), 2))


class PlaceholderVessel:
    """Cubic power curve standing in for `rivernav.energy.VesselModel` until it exists."""

    service_speed = PLACEHOLDER_SERVICE_SPEED

    def power(self, speed):
        return PLACEHOLDER_POWER_AT_SERVICE * (np.asarray(speed, dtype=float) / PLACEHOLDER_SERVICE_SPEED) ** 3


@lru_cache(maxsize=4)
def flow_for(grid: GridMap, mean_speed: float):
    """The river current on `grid` (cached: one map serves many episodes)."""
    try:
        from rivernav.flow import FlowField
    except ImportError:
        return StillWater()
    if mean_speed == 0:
        return FlowField.zero(grid)
    return FlowField.from_map(grid, mean_speed=mean_speed)


def default_vessel():
    try:
        from rivernav.energy import VesselModel
    except ImportError:
        return PlaceholderVessel()
    return VesselModel()


@lru_cache(maxsize=1)
def route_planner():
    """One shared A* planner, so its per-map water graph is built once per process."""
    try:
        from rivernav.planning import AStar
    except ImportError:
        from rivernav.planning.astar import AStar
    return AStar()
