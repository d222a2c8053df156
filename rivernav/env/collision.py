"""Collision tests for one step's tracks: exact, but cheap for the common case far from land."""

from __future__ import annotations

import math

import numpy as np

from rivernav.maps import GridMap


def tracks_clear(grid: GridMap, a: np.ndarray, b: np.ndarray, clearance: float = 0.0) -> np.ndarray:
    """`grid.segments_free(a, b, clearance)`, skipping the exact traversal where it cannot fail.

    Why the shortcut is exact: a point lies within half a cell diagonal of its cell's centre, every
    point of a blocked cell within half a diagonal of that cell's centre, and the distance field is
    1-Lipschitz between centres; so a segment starting in a cell whose distance field exceeds
    clearance + one cell diagonal + the segment's length cannot touch a blocked cell. (The distance
    field ignores the map edge, which counts as land: both ends inside the rectangle keep it inside.)
    """
    h, w = grid.shape
    rows = np.floor(h - a[:, 1] / grid.resolution).astype(np.int64)
    cols = np.floor(a[:, 0] / grid.resolution).astype(np.int64)
    inside_a = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    reach = np.zeros(len(a))
    reach[inside_a] = grid.distance_field[rows[inside_a], cols[inside_a]]
    reach -= clearance + math.sqrt(2.0) * grid.resolution
    inside_b = (b[:, 0] >= 0) & (b[:, 0] < grid.width) & (b[:, 1] >= 0) & (b[:, 1] < grid.height)
    sure = (reach > np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])) & inside_b  # off the map counts as land
    clear = sure.copy()
    if not sure.all():
        check = ~sure
        clear[check] = grid.segments_free(a[check], b[check], clearance)
    return clear


def closest_approach(rel_start: np.ndarray, rel_end: np.ndarray) -> np.ndarray:
    """Minimum |rel| over a step along which each relative vector moves linearly start -> end."""
    dx, dy = rel_end[:, 0] - rel_start[:, 0], rel_end[:, 1] - rel_start[:, 1]
    x0, y0 = rel_start[:, 0], rel_start[:, 1]
    dd = dx * dx + dy * dy
    t = np.minimum(np.maximum(-(x0 * dx + y0 * dy) / np.where(dd > 0, dd, 1.0), 0.0), 1.0)
    return np.hypot(x0 + t * dx, y0 + t * dy)
