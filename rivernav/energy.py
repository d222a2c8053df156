"""Costs of straight segments: plain length, and the vessel's propulsion energy through a current.

Both follow `rivernav.planning.base.SegmentCost`: vectorised segment costs, an admissible lower bound,
and the cost of a whole path.
"""

from __future__ import annotations

import numpy as np

from rivernav.maps import as_points


class LengthCost:
    """Euclidean length in metres; its own lower bound (straight lines are shortest)."""

    name = "length"
    unit = "m"

    def segment_costs(self, a, b, prev=None) -> np.ndarray:
        a, b = as_points(a, "a"), as_points(b, "b")
        return np.hypot(*(b - a).T)

    def lower_bound(self, a, b) -> np.ndarray:
        return self.segment_costs(a, b)

    def path_cost(self, path) -> float:
        path = as_points(path, "path")
        return float(self.segment_costs(path[:-1], path[1:]).sum()) if len(path) > 1 else 0.0
