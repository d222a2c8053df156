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
    reach = grid.clearance(a) - clearance - math.sqrt(2.0) * grid.resolution
    sure = (reach > np.hypot(*(b - a).T)) & grid.inside(b)  # outside the map counts as land
    clear = sure.copy()
    if not sure.all():
        check = ~sure
        clear[check] = grid.segments_free(a[check], b[check], clearance)
    return clear


def closest_approach(rel_start: np.ndarray, rel_end: np.ndarray) -> np.ndarray:
    """Minimum |rel| over a step along which each relative vector moves linearly start -> end."""
    d = rel_end - rel_start
    dd = np.einsum("ij,ij->i", d, d)
    t = np.clip(-np.einsum("ij,ij->i", rel_start, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    closest = rel_start + t[:, None] * d
    return np.hypot(closest[:, 0], closest[:, 1])
