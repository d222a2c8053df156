"""k-nearest neighbours of a batch's states, compiled: a bucket grid over the points, searched ring by ring.

`query(points, k, upper)` answers what `scipy.spatial.cKDTree(points).query(points, k, distance_upper_bound=
upper)` answers: for each point its k nearest points (itself included), nearest first, with their Euclidean
distances; a slot with no point closer than `upper` holds index n and distance inf. The distances are
computed as the k-d tree computes them (sqrt(dx^2 + dy^2), dx first), so they are bit for bit the same.
Ties in distance are broken by the lower index (the k-d tree breaks them by the order its traversal meets
the points), so the two answers are equal on every input without equal distances at a row's k-th place or
within a row, which for BIT*'s samples (uniform jitter in continuous coordinates) happens with probability
zero (`tests/test_bitstar_knn.py` compares them on random, clustered and degenerate inputs).

Why not the k-d tree: for a first batch (~200 states) its build and query cost ~0.5 ms, most of it per-point
overhead of a general d-dimensional query (a priority queue of nodes, a heap of neighbours); the grid here
visits the few cells around each point in one compiled loop without the GIL (~0.05 ms for 200 states).

The grid: cells of side s over the points' bounding box, about `PER_CELL` points per cell on average; the
points sorted by cell (a counting sort, stable, so each cell lists its points by increasing index). A query
visits the rings of cells around its own cell, 0, 1, 2, ..., and stops when its k-th nearest is closer than
anything outside the rings visited can be (with a margin for rounding: cells are assigned in floating point).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

PER_CELL = 2.0  # points per grid cell on average over the bounding box (our choice: cells small enough that
# a query reads few points beyond its k nearest, large enough that it visits few empty cells)


class Buckets(NamedTuple):
    """The points sorted into grid cells: cell (cx, cy) holds order[start[c]:start[c + 1]], c = cy * nx + cx."""

    points: np.ndarray  # (n, 2) the points
    order: np.ndarray  # (n,) point indices by cell, increasing within a cell
    start: np.ndarray  # (nx * ny + 1,) where each cell's run begins in `order`
    origin: np.ndarray  # (2,) lower left corner of the grid
    side: float  # cell side (> 0)
    nx: int
    ny: int
    slack: float  # absolute rounding margin of a cell boundary (metres)


@njit(nogil=True, cache=True)
def _box(points, per_cell):
    """(x0, y0, width, height, side, nx, ny) of the grid over `points` (n >= 1), ~`per_cell` points per cell."""
    n = len(points)
    x0, x1, y0, y1 = points[0, 0], points[0, 0], points[0, 1], points[0, 1]
    for i in range(1, n):
        x, y = points[i, 0], points[i, 1]
        x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
    wx, wy = x1 - x0, y1 - y0
    area = max(wx * wy, max(wx, wy) ** 2 / n)  # a thin box (points on a line) gets about n / per_cell cells
    side = math.sqrt(area * per_cell / n) if area > 0.0 else 1.0
    nx = min(int(wx / side) + 1, n + 1)
    ny = min(int(wy / side) + 1, n + 1)
    if (wx / side) > n or (wy / side) > n:  # cap the cell count on extreme aspect ratios
        side = max(wx, wy) / n
        nx, ny = int(wx / side) + 1, int(wy / side) + 1
    return x0, y0, wx, wy, side, nx, ny


@njit(nogil=True, cache=True)
def build_into(points, per_cell, order, start, origin):
    """`build` into arrays the caller made: order (n,), start (at least nx * ny + 1; its first nx * ny + 1 are
    the grid's), origin (2,); returns (side, nx, ny, slack), or nx = ny = 0 when `start` is too short."""
    n = len(points)
    x0, y0, wx, wy, side, nx, ny = _box(points, per_cell)
    if nx * ny + 1 > len(start):
        return side, 0, 0, 0.0
    cell = np.empty(n, np.int64)
    start[: nx * ny + 1] = 0
    for i in range(n):
        cx = min(int((points[i, 0] - x0) / side), nx - 1)
        cy = min(int((points[i, 1] - y0) / side), ny - 1)
        cell[i] = cy * nx + cx
        start[cell[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[: nx * ny].copy()
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    origin[0], origin[1] = x0, y0
    return side, nx, ny, 1e-9 * (abs(x0) + abs(y0) + wx + wy + side)


@njit(nogil=True, cache=True)
def build(points, per_cell):
    """The `Buckets` of `points` (n >= 1), with about `per_cell` points per cell over their bounding box."""
    _, _, _, _, _, nx, ny = _box(points, per_cell)
    order, start, origin = np.empty(len(points), np.int64), np.empty(nx * ny + 1, np.int64), np.empty(2)
    side, nx, ny, slack = build_into(points, per_cell, order, start, origin)
    return Buckets(points, order, start, origin, side, nx, ny, slack)


@njit(nogil=True, cache=True, inline="always")
def _offer(dist2, index, d2, p, count, k):
    """Insert (d2, p) into the row's sorted buffers of `count` entries (at most k kept); the new count."""
    at = count if count < k else k - 1
    if count == k and not (d2 < dist2[at] or (d2 == dist2[at] and p < index[at])):
        return count
    while at > 0 and (dist2[at - 1] > d2 or (dist2[at - 1] == d2 and index[at - 1] > p)):
        dist2[at], index[at] = dist2[at - 1], index[at - 1]
        at -= 1
    dist2[at], index[at] = d2, p
    return min(count + 1, k)


@njit(nogil=True, cache=True)
def _visit(b, c, qx, qy, upper2, dist2, index, count, k):
    """Offer every point of cell c; the new count."""
    pts = b.points
    for at in range(b.start[c], b.start[c + 1]):
        p = b.order[at]
        dx, dy = pts[p, 0] - qx, pts[p, 1] - qy
        d2 = dx * dx + dy * dy
        if d2 < upper2:
            count = _offer(dist2, index, d2, p, count, k)
    return count


@njit(nogil=True, cache=True)
def query_one(b, qx, qy, k, upper2, dist2, index):
    """The k nearest points of (qx, qy) with squared distance below upper2, into dist2/index (sorted)."""
    n = len(b.points)
    for j in range(k):
        dist2[j], index[j] = np.inf, n
    cx = min(max(int((qx - b.origin[0]) / b.side), 0), b.nx - 1)
    cy = min(max(int((qy - b.origin[1]) / b.side), 0), b.ny - 1)
    count = 0
    r = 0
    while True:
        lo_x, hi_x, lo_y, hi_y = cx - r, cx + r, cy - r, cy + r
        for gy in range(max(lo_y, 0), min(hi_y, b.ny - 1) + 1):
            if gy == lo_y or gy == hi_y:  # a full row of the ring
                for gx in range(max(lo_x, 0), min(hi_x, b.nx - 1) + 1):
                    count = _visit(b, gy * b.nx + gx, qx, qy, upper2, dist2, index, count, k)
            else:  # the ring's two side cells
                if lo_x >= 0:
                    count = _visit(b, gy * b.nx + lo_x, qx, qy, upper2, dist2, index, count, k)
                if hi_x < b.nx and hi_x != lo_x:
                    count = _visit(b, gy * b.nx + hi_x, qx, qy, upper2, dist2, index, count, k)
        # The nearest any point outside the visited block can be: the distance to the block's nearest open side.
        reach = np.inf
        if lo_x > 0:
            reach = min(reach, qx - (b.origin[0] + lo_x * b.side))
        if hi_x < b.nx - 1:
            reach = min(reach, b.origin[0] + (hi_x + 1) * b.side - qx)
        if lo_y > 0:
            reach = min(reach, qy - (b.origin[1] + lo_y * b.side))
        if hi_y < b.ny - 1:
            reach = min(reach, b.origin[1] + (hi_y + 1) * b.side - qy)
        if reach == np.inf:
            return
        reach -= b.slack
        if reach > 0.0:
            bound = reach * reach
            if bound >= upper2 or (count == k and dist2[k - 1] < bound):
                return
        r += 1


@njit(nogil=True, cache=True)
def query_rows(b, queries, k, upper):
    """(distances (m, k), indices (m, k)) of each query point's k nearest points of `b` (see the module)."""
    m = len(queries)
    dist = np.empty((m, k))
    idx = np.empty((m, k), np.int64)
    upper2 = upper * upper
    for i in range(m):
        query_one(b, queries[i, 0], queries[i, 1], k, upper2, dist[i], idx[i])
        for j in range(k):
            dist[i, j] = math.sqrt(dist[i, j])
    return dist, idx


@njit(nogil=True, cache=True)
def query(points, k, upper):
    """`cKDTree(points).query(points, k, distance_upper_bound=upper)` (2-D, k >= 1), compiled: see the module."""
    return query_rows(build(points, PER_CELL), points, k, upper)


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the loops, with exactly the argument
    types the planners pass."""
    points = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 2.5]])
    query(points, 2, np.inf)
    query_rows(build(points, PER_CELL), points[:1].copy(), 2, 1.0)
