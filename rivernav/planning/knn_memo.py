"""k-nearest neighbourhoods carried from one BIT* batch to the next: the same rows as a fresh query, for a
fraction of its work.

Between two batches without a prune, the states are the previous batch's, in the same order, and the new
samples after them. The top D entries of a state's row over the old states and the new ones, ordered as
`bitstar_knn` orders them (squared distance, then index), are then the top D of (its previous top D) and (the
new samples): nothing else can enter. So the memo keeps every row D deep (D = k + 1 + `DEPTH_MARGIN`), and a
batch offers each old row only the new samples closer than its D-th entry (found in a bucket grid of the new
samples alone), and queries the new rows against all states; the first k + 1 entries of each row are the
batch's rows. Squared distances are computed as `bitstar_knn` computes them (point minus query, dx first), so
the rows are bit for bit what `bitstar_knn.query_rows` returns (tests). When the states are not the previous
ones plus new samples (a prune, another search), or k + 1 outgrows D, the rows are queried afresh.

Only for k-nearest neighbourhoods (`BITStarConfig.neighbours == "k"`: no distance bound that changes between
batches).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rivernav.planning.bitstar_knn import PER_CELL, _offer, build, query_one

DEPTH_MARGIN = 6  # columns kept beyond k + 1 (our choice: k grows by one every few batches; six carry ~10 of them)
NONE = np.int64(1) << np.int64(62)  # index of an empty slot in the memo (the rows show n there)


class KnnMemo:
    """The previous batch's rows, D deep, and the states they were made over."""

    def __init__(self):
        self.X: np.ndarray | None = None
        self.d2 = np.empty((0, 0))
        self.idx = np.empty((0, 0), np.int64)
        self.carried = self.fresh = 0  # batches whose rows were carried / queried afresh
        self.carried_from = 0  # the last rows: the first this many carried (0: queried afresh)
        self.bounds: tuple | None = None  # the last batch's states' (h^, g^), kept by `NeighbourTables`

    def rows(self, X: np.ndarray, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """(distances (n, k1), indices (n, k1)) of each state's k1 nearest states, itself included: what
        `bitstar_knn.query_rows(build(X), X, k1, inf)` returns."""
        X = np.ascontiguousarray(X, dtype=float)
        n, m = len(X), 0 if self.X is None else len(self.X)
        depth = self.d2.shape[1]
        if self.X is not None and k1 <= depth and n >= m and np.array_equal(X[:m], self.X):
            d2, idx = np.empty((n, depth)), np.empty((n, depth), np.int64)
            d2[:m], idx[:m] = self.d2, self.idx
            if n > m:
                _carry(build(X, PER_CELL), build(X[m:], PER_CELL), m, d2, idx)
            self.carried, self.carried_from = self.carried + 1, m
        else:
            self.carried_from = 0
            depth = k1 + DEPTH_MARGIN
            d2, idx = np.empty((n, depth)), np.empty((n, depth), np.int64)
            _query_from(build(X, PER_CELL), 0, d2, idx)
            self.fresh += 1
        self.X, self.d2, self.idx = X, d2, idx
        return _shown(d2, idx, k1)


@njit(nogil=True, cache=True)
def _query_from(grid, first, d2, idx):
    """Rows first.. of d2/idx: each state's len(d2[0]) nearest of `grid` (squared distances, NONE where empty)."""
    pts = grid.points
    depth = d2.shape[1]
    for u in range(first, len(pts)):
        query_one(grid, pts[u, 0], pts[u, 1], depth, np.inf, d2[u], idx[u])
        for j in range(depth):
            if idx[u, j] == len(pts):
                idx[u, j] = NONE


@njit(nogil=True, cache=True)
def _carry(grid, fresh, m, d2, idx):
    """Rows :m offered the new states m.. (in the bucket grid `fresh`, indexed from 0) closer than their last
    entry; rows m.. queried against all states (`grid`)."""
    depth = d2.shape[1]
    for u in range(m):
        qx, qy = grid.points[u, 0], grid.points[u, 1]
        limit = d2[u, depth - 1]
        count = depth
        if limit == np.inf:  # fewer states than the depth: every new one enters
            for c in range(fresh.nx * fresh.ny):
                count = _offer_cell(fresh, c, qx, qy, m, limit, d2[u], idx[u], count, depth)
            continue
        reach = math.sqrt(limit)
        lo_x, hi_x = _cells(qx - reach, qx + reach, fresh.origin[0], fresh.side, fresh.nx)
        lo_y, hi_y = _cells(qy - reach, qy + reach, fresh.origin[1], fresh.side, fresh.ny)
        for gy in range(lo_y, hi_y + 1):
            for gx in range(lo_x, hi_x + 1):
                count = _offer_cell(fresh, gy * fresh.nx + gx, qx, qy, m, limit, d2[u], idx[u], count, depth)
    _query_from(grid, m, d2, idx)


@njit(nogil=True, cache=True, inline="always")
def _cells(lo, hi, origin, side, cells):
    """The cell range covering [lo, hi] along one axis, widened by one cell each way (rounding), clipped."""
    a = int(math.floor((lo - origin) / side)) - 1
    b = int(math.floor((hi - origin) / side)) + 1
    return max(a, 0), min(b, cells - 1)


@njit(nogil=True, cache=True, inline="always")
def _offer_cell(fresh, c, qx, qy, m, limit, dist2, index, count, depth):
    """Offer each new state of cell c closer than `limit` (squared) to the row; the new count."""
    pts = fresh.points
    for at in range(fresh.start[c], fresh.start[c + 1]):
        p = fresh.order[at]
        dx, dy = pts[p, 0] - qx, pts[p, 1] - qy
        d2 = dx * dx + dy * dy
        if d2 < limit:
            count = _offer(dist2, index, d2, p + m, count, depth)
    return count


@njit(nogil=True, cache=True)
def _shown_into(d2, idx, k1, dist, out):
    n = len(d2)
    for u in range(n):
        for j in range(k1):
            dist[u, j] = math.sqrt(d2[u, j])
            out[u, j] = n if idx[u, j] == NONE else idx[u, j]


def _shown(d2: np.ndarray, idx: np.ndarray, k1: int) -> tuple[np.ndarray, np.ndarray]:
    dist, out = np.empty((len(d2), k1)), np.empty((len(d2), k1), np.int64)
    _shown_into(d2, idx, k1, dist, out)
    return dist, out


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the loops, with the planners' types."""
    memo = KnnMemo()
    X = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 2.5], [3.0, 1.0]])
    memo.rows(X[:3], 2)
    memo.rows(X, 2)


__all__ = ["DEPTH_MARGIN", "KnnMemo"]
