"""The compiled pass over one batch's neighbour table: which edges could help, and what we know of them.

For each state u in a block of rows and each of its k nearest neighbours v, one loop without the GIL
fills the batch tables: the edge's validity, its heuristic cost c^(u, v), whether it could still improve
the solution (g^(u) + c^(u, v) + h^(v) < c_best), its collision result (from the cross-batch cache, or
checked exactly now) and its turn-free true cost where the cache knows it. Edge costs still to
compute come back as jobs, for the cost's own vectorised functions (`bitstar_batch` runs them).

Each row fills its own slots from the cache: one lookup for an edge seen before. Work on an unseen
edge is done once: when both u -> v and v -> u could help, the end with the lower stable id *owns* the
pair; it checks the segment once and fills both slots, and prices both directions in one job (`BOTH`,
for `segment_costs_both`) when neither is priced. Both ends take that decision from the same inputs, so
exactly one block writes each slot: blocks can run on several threads at once, and the tables do not
depend on how the rows were blocked.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from rivernav.maps.raster import segment_clear
from rivernav.planning.edge_cache import FREE, HIGH_TO_LOW, ID_BITS, LOW_TO_HIGH, EdgeCache, find

# Cost jobs: (u, j, v, j_reverse, kind): price u -> v into slot (u, j), and with BOTH also v -> u into (v, j_reverse).
FORWARD, BOTH = 0, 1


class Neighbours(NamedTuple):
    """The k-nearest query's raw (n, k) answer (`bitstar_knn`) and how to read c^ from it."""

    idx: np.ndarray  # (n, k) int64 neighbour indices; n: no neighbour
    dist: np.ndarray  # (n, k) straight-line lengths
    c_hat_in: np.ndarray  # (n, k) c^ of each slot, read when per_metre < 0
    per_metre: float  # c^ = per_metre x dist when >= 0; pass -1.0 to read c_hat_in


class States(NamedTuple):
    """Per-state inputs of the pass, one row per state."""

    g_hat: np.ndarray  # (n,) lower bound from the start
    h_hat: np.ndarray  # (n,) lower bound to the goal
    ids: np.ndarray  # (n,) int64 stable ids (the cache's keys)
    cells: np.ndarray  # (n, 2) positions in the grid's cell coordinates


class Blocked(NamedTuple):
    """The padded blocked grid (`raster.PaddedGrid`'s flat, h, w)."""

    flat: np.ndarray
    h: int
    w: int


class Cache(NamedTuple):
    """The `EdgeCache` table: keys and records (FREE, LOW_TO_HIGH, HIGH_TO_LOW)."""

    keys: np.ndarray
    values: np.ndarray


class Tables(NamedTuple):
    """The batch tables the pass fills, each (n, k); base_cost is (0, 0) when the pass prices nothing."""

    knn: np.ndarray  # int64 neighbour index (0 in an invalid slot)
    c_hat: np.ndarray  # heuristic edge cost (inf: invalid)
    useful: np.ndarray  # could still improve the solution
    free: np.ndarray  # collision-free (False where not useful)
    c_plus_h: np.ndarray  # c^ + h^(v) (inf where not useful)
    base_cost: np.ndarray  # turn-free true cost (inf: not useful or blocked; unpriced slots left to cost jobs)
    unchecked: np.ndarray  # collision result unknown (lazy tables, see `edge_pass`); (0, 0): eager, all known


@njit(nogil=True, cache=True)
def edge_pass(rows, nb, states, blocked, cache, best, need_cost, out):
    """Fill the given rows of the `Tables` out (base_cost only if need_cost) and, for pairs they own, the
    reverse slots in other rows; slots left for cost jobs are priced by the caller. Every slot is written by
    exactly one block, so the tables need no initialising (np.empty).

    Lazy tables (out.unchecked of shape (n, k), only without costs to price): the collision result of every
    useful edge is left to the search, which looks it up in the cache or checks it when it first reads it
    (`bitstar_search`): free False, unchecked True; every slot is then its row's own.

    nb: `Neighbours`; states: `States`; blocked: `Blocked`; cache: `Cache`; best: c_best.
    Returns (new collision keys, their results, cost jobs (m, 5)).
    """
    idx = nb.idx
    n, k = idx.shape
    ids, cells = states.ids, states.cells
    new_keys = np.empty(len(rows) * k, np.int64)
    new_free = np.empty(len(rows) * k, np.bool_)
    jobs = np.empty((len(rows) * k, 5), np.int64)
    n_new = n_jobs = 0
    lazy = out.unchecked.shape[0] > 0
    for u in rows:
        for j in range(k):
            v = idx[u, j]
            if lazy:
                out.unchecked[u, j] = False
            valid = _valid(u, v, n)
            out.knn[u, j] = v if valid else 0
            c = _heuristic(u, j, nb) if valid else np.inf
            out.c_hat[u, j] = c
            out.useful[u, j] = valid and states.g_hat[u] + c + states.h_hat[v] < best
            if not out.useful[u, j]:
                out.c_plus_h[u, j], out.free[u, j] = np.inf, False
                if need_cost:
                    out.base_cost[u, j] = np.inf
                continue
            out.c_plus_h[u, j] = c + states.h_hat[v]
            if lazy:
                out.free[u, j], out.unchecked[u, j] = False, True
                continue
            key = min(ids[u], ids[v]) << ID_BITS | max(ids[u], ids[v])
            at = find(cache.keys, key)
            if at < 0:  # an unseen segment: checked once, by the pair's owner, which fills both slots
                jr = _reverse_slot(nb, states, best, u, v, n)
                if jr >= 0 and ids[v] < ids[u]:
                    continue
                ok = segment_clear(blocked.flat, blocked.h, blocked.w, cells[u, 0], cells[u, 1], cells[v, 0],
                                   cells[v, 1])
                new_keys[n_new], new_free[n_new] = key, ok
                n_new += 1
                out.free[u, j] = ok
                if jr >= 0:
                    out.free[v, jr] = ok
                if need_cost and ok:
                    n_jobs = _job(jobs, n_jobs, u, j, v, jr, BOTH if jr >= 0 else FORWARD)
                elif need_cost:
                    out.base_cost[u, j] = np.inf
                    if jr >= 0:
                        out.base_cost[v, jr] = np.inf
                continue
            ok = cache.values[at, FREE] > 0.0
            out.free[u, j] = ok
            if not need_cost:
                continue
            forward, backward = (LOW_TO_HIGH, HIGH_TO_LOW) if ids[u] < ids[v] else (HIGH_TO_LOW, LOW_TO_HIGH)
            if not ok or not np.isnan(cache.values[at, forward]):
                out.base_cost[u, j] = cache.values[at, forward] if ok else np.inf
                continue
            # Unpriced: when v -> u could help and is unpriced too, the pair's owner prices both directions.
            jr = _reverse_slot(nb, states, best, u, v, n)
            if jr >= 0 and np.isnan(cache.values[at, backward]):
                if ids[u] < ids[v]:
                    n_jobs = _job(jobs, n_jobs, u, j, v, jr, BOTH)
            else:
                n_jobs = _job(jobs, n_jobs, u, j, v, -1, FORWARD)
    return new_keys[:n_new], new_free[:n_new], jobs[:n_jobs]


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache `edge_pass`, on a two-state table of
    exactly the argument types the planners pass (another type would compile another version inside a
    planning budget)."""
    table = EdgeCache()
    idx, dist = np.array([[1], [0]], dtype=np.int64), np.ones((2, 1))
    values = np.full((2, 1), np.inf)
    edge_pass(np.arange(2, dtype=np.int64), Neighbours(idx, dist, dist, 1.0),
              States(np.zeros(2), np.zeros(2), np.arange(2, dtype=np.int64), np.array([[0.5, 0.5], [1.5, 0.5]])),
              Blocked(np.zeros(16, dtype=bool), 2, 2), Cache(table.keys, table.values), np.inf, True,
              Tables(np.zeros((2, 1), np.int64), values, np.zeros((2, 1), bool), np.zeros((2, 1), bool),
                     values.copy(), values.copy(), np.zeros((2, 1), bool)))


@njit(nogil=True, cache=True, inline="always")
def _job(jobs, count, u, j, v, jr, kind):
    jobs[count, 0], jobs[count, 1], jobs[count, 2], jobs[count, 3], jobs[count, 4] = u, j, v, jr, kind
    return count + 1


@njit(nogil=True, cache=True, inline="always")
def _valid(u, v, n):
    """A neighbour edge BIT* may use: a real neighbour, not u itself, not into the start, not out of the goal."""
    return v < n and v != u and v != 0 and u != 1


@njit(nogil=True, cache=True, inline="always")
def _heuristic(u, j, nb):
    return nb.per_metre * nb.dist[u, j] if nb.per_metre >= 0.0 else nb.c_hat_in[u, j]


@njit(nogil=True, cache=True)
def _reverse_slot(nb, states, best, u, v, n):
    """Column of u in v's row when v -> u is a valid edge that could help too, else -1."""
    if not _valid(v, u, n):
        return -1
    for jr in range(nb.idx.shape[1]):
        if nb.idx[v, jr] == u:
            return jr if states.g_hat[v] + _heuristic(v, jr, nb) + states.h_hat[u] < best else -1
    return -1
