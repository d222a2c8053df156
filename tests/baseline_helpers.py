"""Shared checks for the baseline planner tests: an independent fine collision sampler, a toy cost."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from rivernav.maps import GridMap

# Sampling step along each segment, in cells: fine enough that a segment crossing a blocked cell's
# interior by more than a hair is caught, independent of the map's exact supercover code.
FINE_STEP = 0.02


def path_is_free(grid: GridMap, path: np.ndarray, clearance: float) -> bool:
    """Every sampled point of the polyline lies in a water cell farther than `clearance` from land.

    Recomputes the clearance rule from the raw occupancy (its own distance transform and its own
    metres-to-cell conversion), so it does not share code with `GridMap.segments_free`.
    """
    path = np.asarray(path, dtype=float)
    free = ndimage.distance_transform_edt(~grid.occupancy) * grid.resolution > clearance
    h, w = free.shape
    pts = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / grid.resolution / FINE_STEP)) + 1)
        pts.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    pts = np.concatenate(pts)
    col = np.floor(pts[:, 0] / grid.resolution).astype(int)
    row = h - 1 - np.floor(pts[:, 1] / grid.resolution).astype(int)
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    return bool(inside.all() and free[row, col].all())


class HeadingCost:
    """A toy asymmetric cost with turning: going east is cheap, west dear; each turn costs extra.

    Per metre: 1 - east * cos(heading) (in [1 - east, 1 + east]); turning: `turn` per radian.
    Lower bound (1 - east) * distance is admissible since turns cost >= 0. `forbid_west` makes any
    segment with a westward component infinitely dear, as a current the vessel cannot stem.
    """

    name = "heading"
    unit = "J"

    def __init__(self, east: float = 0.5, turn: float = 3.0, forbid_west: bool = False):
        self.east, self.turn, self.forbid_west = east, turn, forbid_west

    def segment_costs(self, a, b, prev=None) -> np.ndarray:
        a, b = np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float)
        d = b - a
        length = np.hypot(*d.T)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.where(length > 0, d[:, 0] / length, 0.0)
        cost = length * (1 - self.east * cos)
        if self.forbid_west:
            cost = np.where(d[:, 0] < -1e-9, np.inf, cost)
        if prev is not None:
            prev = np.atleast_2d(prev).astype(float)
            din = a - prev
            ok = np.isfinite(prev).all(axis=1) & (np.hypot(*din.T) > 0) & (length > 0)
            ang = np.abs(np.arctan2(din[:, 0] * d[:, 1] - din[:, 1] * d[:, 0], (din * d).sum(axis=1)))
            cost = cost + np.where(ok, self.turn * ang, 0.0)
        return cost

    def lower_bound(self, a, b) -> np.ndarray:
        a, b = np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float)
        return (1 - self.east) * np.hypot(*(b - a).T)

    def path_cost(self, path) -> float:
        path = np.asarray(path, dtype=float)
        if len(path) < 2:
            return 0.0
        prev = np.vstack((np.full((1, 2), np.nan), path[:-2]))
        return float(self.segment_costs(path[:-1], path[1:], prev).sum())


def random_grid(rng: np.random.Generator, size: int, land_fraction: float, resolution: float = 10.0) -> GridMap:
    """A small random map of land and water cells (the map edge counts as land)."""
    occ = rng.random((size, size)) < land_fraction
    occ[0, 0] = False  # at least one water cell
    return GridMap(occ, resolution, name="random")
