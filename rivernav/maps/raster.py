"""Exact grid traversal, vectorised over many segments or rays.

All functions work in continuous cell coordinates (u, v) on a grid indexed [v, u]: cell [j, i] spans
[i, i+1) x [j, j+1). (`GridMap` hands them its grids viewed south-up, so u, v grow with x, y.)
A segment touches a cell when some point of it lies in the cell; the cells a straight segment touches
are the ones containing its end points and the ones on either side of every grid line it crosses (a
supercover). Visiting exactly those cells is what makes `segments_clear` exact, not sampled.
"""

from __future__ import annotations

import numpy as np

# A crossing that lands within this many cells of a grid corner counts as touching both neighbours.
CORNER_EPS = 1e-9


def lookup(grid: np.ndarray, rows: np.ndarray, cols: np.ndarray, outside=True) -> np.ndarray:
    """grid[rows, cols], with `outside` for indices off the grid."""
    h, w = grid.shape
    ok = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    out = np.full(np.shape(rows), outside, dtype=grid.dtype)
    out[ok] = grid[rows[ok], cols[ok]]
    return out


class PaddedGrid:
    """A boolean grid with a one-cell blocked border, flattened: one fancy-index per lookup, no masks."""

    def __init__(self, grid: np.ndarray):
        self.h, self.w = grid.shape
        padded = np.ones((self.h + 2, self.w + 2), dtype=bool)
        padded[1:-1, 1:-1] = grid
        self.flat = padded.ravel()

    def at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """grid[rows, cols]; any index off the grid reads the blocked border."""
        # ufuncs rather than np.clip: its Python wrapper costs more than the lookup on small arrays
        r = np.minimum(np.maximum(rows, -1), self.h) + 1
        c = np.minimum(np.maximum(cols, -1), self.w) + 1
        return self.flat[r * (self.w + 2) + c]


def _ragged_range(first: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each i, the integers first[i], first[i]+1, ... (count[i] of them), flattened, with owner i."""
    owner = np.repeat(np.arange(len(count)), count)
    start = np.cumsum(count) - count
    values = first[owner] + (np.arange(owner.size) - start[owner])
    return owner, values


def segments_clear(blocked: PaddedGrid, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """True for each segment a[i] -> b[i] (cell coordinates) that touches no blocked cell."""
    n = len(a)
    ends = np.floor(np.concatenate((a, b))).astype(np.int64)
    end_hit = blocked.at(ends[:, 1], ends[:, 0])
    clear = ~(end_hit[:n] | end_hit[n:])
    for axis in (0, 1):  # axis 0: lines u = k; axis 1: lines v = k
        other = 1 - axis
        lo = np.minimum(a[:, axis], b[:, axis])
        hi = np.maximum(a[:, axis], b[:, axis])
        count = (np.floor(hi) - np.floor(lo)).astype(np.int64)
        count[~clear] = 0  # segments already known blocked need no more work
        seg, line = _ragged_range(np.floor(lo).astype(np.int64) + 1, count)
        if seg.size == 0:
            continue
        t = (line - a[seg, axis]) / (b[seg, axis] - a[seg, axis])
        across = a[seg, other] + t * (b[seg, other] - a[seg, other])
        cell = np.floor(across).astype(np.int64)
        hit = _both_sides(blocked, axis, line, cell)
        # Within CORNER_EPS of a grid corner the segment also touches the diagonal neighbours.
        near = np.flatnonzero(np.abs(across - np.round(across)) < CORNER_EPS)
        if near.size:
            flip = np.where(cell[near] == np.round(across[near]), cell[near] - 1, cell[near] + 1)
            hit[near] |= _both_sides(blocked, axis, line[near], flip)
        clear &= np.bincount(seg[hit], minlength=n) == 0
    return clear


def _both_sides(blocked: PaddedGrid, axis: int, line: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """Blocked state of the two cells either side of grid line `line` at cross-axis index `cell`."""
    if axis == 0:
        return blocked.at(cell, line - 1) | blocked.at(cell, line)
    return blocked.at(line - 1, cell) | blocked.at(line, cell)


def ray_cast(blocked: PaddedGrid, origin: np.ndarray, direction: np.ndarray, max_steps: float) -> np.ndarray:
    """Distance (cells) along unit `direction` from `origin` to the first blocked cell, capped at max_steps.

    Both axes at once: for each ray the next M grid lines in u and in v, shape (n, 2, M). Crossing a line
    enters a new cell; the first entered cell that is blocked ends the ray. Few, large NumPy operations,
    because the environment calls this every step with only 8 rays.
    """
    o, d = origin[:, :, None], direction[:, :, None]
    forward = d > 0
    j = np.arange(int(np.ceil(max_steps)) + 1)
    base = np.floor(o)
    # Moving backwards from a point on a line crosses that line at t = 0.
    line = np.where(forward, base + 1 + j, base - j)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (line - o) / d
    t[~np.isfinite(t)] = np.inf
    entered = (line - ~forward).astype(np.int64)
    across = np.floor(o[:, ::-1] + np.where(np.isinf(t), 0.0, t) * d[:, ::-1]).astype(np.int64)
    u = np.concatenate((entered[:, :1], across[:, 1:]), axis=1)  # axis-0 lines fix u, axis-1 lines fix v
    v = np.concatenate((across[:, :1], entered[:, 1:]), axis=1)
    hit = blocked.at(v, u)
    first = np.where(hit, t, np.inf).min(axis=(1, 2))
    start = np.floor(origin).astype(np.int64)
    first[blocked.at(start[:, 1], start[:, 0])] = 0.0
    return np.minimum(first, max_steps)
