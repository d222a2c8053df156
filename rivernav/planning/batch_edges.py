"""The compiled pass over one batch's neighbour table: which edges could help, and what we know of them.

For each state u in a block of rows and each of its k nearest neighbours v, one loop without the GIL
fills the batch tables: the edge's validity, its heuristic cost c^(u, v), whether it could still improve
the solution (g^(u) + c^(u, v) + h^(v) < c_best), its collision result (from the cross-batch cache, or
checked exactly now) and its turn-free true cost where the cost cache knows it. Edge costs still to
compute come back as jobs, for the cost's own vectorised functions (`bitstar_batch` runs them).

Each undirected edge is handled once. When both u -> v and v -> u could help, the end with the lower
stable id *owns* the pair: it checks the segment once, fills both slots of the tables, and asks for both
directions' costs in one job (`BOTH`, for `segment_costs_both`). Both ends take that decision from the
same inputs, so exactly one block writes each slot: blocks can run on several threads at once, and the
tables do not depend on how the rows were blocked.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rivernav.maps.raster import _segment_clear

# Cost jobs: (u, j, v, j_reverse, kind), j_reverse = -1 when v -> u is not a slot of the tables.
FORWARD, BACKWARD, BOTH = 0, 1, 2
ID_BITS = 31  # an edge's key packs its two end states' stable ids: (first << ID_BITS) | second


@njit(nogil=True, cache=True)
def edge_pass(rows, idx, dist, c_hat_in, per_metre, g_hat, h_hat, best, ids, cells, flat, gh, gw,
              col_keys, col_free, cost_keys, cost_values, need_cost, knn, c_hat, useful, free, c_plus_h, base_cost):
    """Fill the given rows of the tables (knn, c_hat, useful, free, c_plus_h, base_cost; set to 0 / inf / False
    by the caller) and, for owned pairs, the reverse slots in other rows.

    idx, dist: the k-d tree's raw (n, k) answer (idx == n: no neighbour). c_hat is per_metre x dist when
    per_metre > 0, else read from c_hat_in. cells: the states in the grid's cell coordinates; flat, gh, gw:
    the padded blocked grid (`raster.PaddedGrid`). Caches: sorted keys with their values.
    Returns (new collision keys, their results, cost jobs (m, 5)).
    """
    n, k = idx.shape
    new_keys = np.empty(len(rows) * k, np.int64)
    new_free = np.empty(len(rows) * k, np.bool_)
    jobs = np.empty((len(rows) * k, 5), np.int64)
    n_new = n_jobs = 0
    for u in rows:
        for j in range(k):
            v = idx[u, j]
            if not _valid(u, v, n):
                continue
            knn[u, j] = v
            c = _heuristic(u, j, dist, c_hat_in, per_metre)
            c_hat[u, j] = c
            if not g_hat[u] + c + h_hat[v] < best:
                continue
            useful[u, j] = True
            c_plus_h[u, j] = c + h_hat[v]
            jr = _reverse_slot(idx, dist, c_hat_in, per_metre, g_hat, h_hat, best, u, v, n)
            if jr >= 0 and ids[v] < ids[u]:
                continue  # v's row owns the pair and fills this slot
            key = min(ids[u], ids[v]) << ID_BITS | max(ids[u], ids[v])
            at = _find(col_keys, key)
            if at >= 0:
                ok = col_free[at]
            else:
                ok = _segment_clear(flat, gh, gw, cells[u, 0], cells[u, 1], cells[v, 0], cells[v, 1])
                new_keys[n_new], new_free[n_new] = key, ok
                n_new += 1
            free[u, j] = ok
            if jr >= 0:
                free[v, jr] = ok
            if not (need_cost and ok):
                continue
            forward = _find(cost_keys, ids[u] << ID_BITS | ids[v])
            if forward >= 0:
                base_cost[u, j] = cost_values[forward]
            backward = _find(cost_keys, ids[v] << ID_BITS | ids[u]) if jr >= 0 else 0
            if backward >= 0 and jr >= 0:
                base_cost[v, jr] = cost_values[backward]
            if forward < 0 or backward < 0:
                kind = BOTH if forward < 0 and backward < 0 else (FORWARD if forward < 0 else BACKWARD)
                jobs[n_jobs, 0], jobs[n_jobs, 1], jobs[n_jobs, 2] = u, j, v
                jobs[n_jobs, 3], jobs[n_jobs, 4] = jr, kind
                n_jobs += 1
    return new_keys[:n_new], new_free[:n_new], jobs[:n_jobs]


@njit(nogil=True, cache=True, inline="always")
def _valid(u, v, n):
    """A neighbour edge BIT* may use: a real neighbour, not u itself, not into the start, not out of the goal."""
    return v < n and v != u and v != 0 and u != 1


@njit(nogil=True, cache=True, inline="always")
def _heuristic(u, j, dist, c_hat_in, per_metre):
    return per_metre * dist[u, j] if per_metre > 0.0 else c_hat_in[u, j]


@njit(nogil=True, cache=True)
def _reverse_slot(idx, dist, c_hat_in, per_metre, g_hat, h_hat, best, u, v, n):
    """Column of u in v's row when v -> u is a valid edge that could help too, else -1."""
    if not _valid(v, u, n):
        return -1
    for jr in range(idx.shape[1]):
        if idx[v, jr] == u:
            return jr if g_hat[v] + _heuristic(v, jr, dist, c_hat_in, per_metre) + h_hat[u] < best else -1
    return -1


@njit(nogil=True, cache=True)
def _find(keys, key):
    """Index of key in the sorted array keys, or -1."""
    lo, hi = 0, len(keys)
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < len(keys) and keys[lo] == key else -1
