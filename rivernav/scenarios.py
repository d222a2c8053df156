"""Traffic scenarios like the paper's Table 2: head-on, crossing, overtaking, and dense traffic.

A scenario turns the planned route into initial traffic for `RiverEnv` (`options["traffic"]`): the
scripted encounters put one vessel where it meets ours on the route, holding its course (no re-draws);
"dense" is the training distribution, ten random obstacles near the route. Encounter geometry (our
choice, the paper prints none): the meeting point is `meet_at` metres along the route, reached by
both vessels at the same time when each holds its speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import GridMap

SCENARIOS = ("head_on", "crossing", "overtaking", "dense")


@dataclass(frozen=True)
class Encounter:
    """Where the scripted vessel meets ours; metres and m/s."""

    meet_at: float = 900.0  # m along the route: ~60 steps of sailing, well inside one episode
    lead: float = 250.0  # m ahead of us where the overtaken vessel starts


def _along(route: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent of the route at arc length s (clipped to the route)."""
    seg = np.diff(route, axis=0)
    length = np.hypot(*seg.T)
    arc = np.concatenate(([0.0], np.cumsum(length)))
    s = float(np.clip(s, 0.0, arc[-1] - 1e-6))
    i = int(np.searchsorted(arc, s, side="right") - 1)
    tangent = seg[i] / length[i]
    return route[i] + (s - arc[i]) * tangent, tangent


def encounter_traffic(kind: str, route: np.ndarray, grid: GridMap, own_speed: float, other_speed: float,
                      geometry: Encounter = Encounter()) -> dict | None:
    """Initial traffic for scenario `kind` on `route`; None for "dense" (the env's random traffic)."""
    if kind not in SCENARIOS:
        raise RivernavError(f"unknown scenario {kind!r}; choose one of {', '.join(SCENARIOS)}")
    if kind == "dense":
        return None
    meet_time = geometry.meet_at / own_speed
    if kind == "overtaking":
        point, tangent = _along(route, geometry.lead)
        return _one(point, tangent * other_speed)
    if kind == "head_on":
        # Starts where it would be, sailing down our route, to meet us at `meet_at`.
        point, tangent = _along(route, geometry.meet_at + other_speed * meet_time)
        return _one(point, -tangent * other_speed)
    meet, tangent = _along(route, geometry.meet_at)
    normal = np.array([-tangent[1], tangent[0]])
    for side in (1.0, -1.0):  # cross from the left if there is water there, else from the right
        start = meet + side * normal * other_speed * meet_time
        if grid.segments_free(start[None], meet[None])[0]:
            return _one(start, -side * normal * other_speed)
    return _one(meet + normal * 2 * grid.resolution, -normal * other_speed)  # a narrow channel: cut across


def _one(position: np.ndarray, velocity: np.ndarray) -> dict:
    return {"positions": position[None].copy(), "velocities": velocity[None].copy(), "redraw": False}
