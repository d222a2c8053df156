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


def _ragged_range(first: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each i, the integers first[i], first[i]+1, ... (count[i] of them), flattened, with owner i."""
    owner = np.repeat(np.arange(len(count)), count)
    start = np.cumsum(count) - count
    values = first[owner] + (np.arange(owner.size) - start[owner])
    return owner, values


def segments_clear(blocked: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """True for each segment a[i] -> b[i] (cell coordinates) that touches no blocked cell."""
    n = len(a)
    ends = np.floor(np.concatenate((a, b))).astype(np.int64)
    end_hit = lookup(blocked, ends[:, 1], ends[:, 0])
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
        across_lo = np.floor(across - CORNER_EPS).astype(np.int64)
        across_hi = np.floor(across + CORNER_EPS).astype(np.int64)
        hit = np.zeros(seg.size, dtype=bool)
        for side in (line - 1, line):
            for acr in (across_lo, across_hi):
                rows, cols = (acr, side) if axis == 0 else (side, acr)
                hit |= lookup(blocked, rows, cols)
        clear &= np.bincount(seg[hit], minlength=n) == 0
    return clear


def ray_cast(blocked: np.ndarray, origin: np.ndarray, direction: np.ndarray, max_steps: float) -> np.ndarray:
    """Distance (cells) along unit `direction` from `origin` to the first blocked cell, capped at max_steps."""
    n = len(origin)
    start = np.floor(origin).astype(np.int64)
    dist = np.where(lookup(blocked, start[:, 1], start[:, 0]), 0.0, float(max_steps))
    m = int(np.ceil(max_steps)) + 1
    j = np.arange(m)[None, :]
    for axis in (0, 1):
        other = 1 - axis
        o, d = origin[:, axis : axis + 1], direction[:, axis : axis + 1]
        forward = d > 0
        # Next grid lines in the direction of travel; moving backwards from a line crosses it at t=0.
        line = np.where(forward, np.floor(o) + 1 + j, np.floor(o) - j)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (line - o) / d
        t = np.where((d != 0) & (t <= max_steps), t, np.inf)
        entered = np.where(forward, line, line - 1).astype(np.int64)
        across = np.floor(origin[:, other : other + 1] + np.nan_to_num(t, posinf=0.0) * direction[:, other : other + 1])
        across = across.astype(np.int64)
        rows, cols = (across, entered) if axis == 0 else (entered, across)
        hit = lookup(blocked, rows, cols) & np.isfinite(t)
        first = np.where(hit, t, np.inf).min(axis=1)
        dist = np.minimum(dist, first)
    return dist[:n]
