"""BIT*'s search of one batch as one compiled loop (`search_loop`): the vertex and edge queues as array heaps, the
cheap tests, the collision result, rewiring and propagation, without a Python round trip per vertex or edge.

A vertex queue ordered by (g(v) + h^(v), g(v), v) feeds an edge queue ordered by (g(u) + c^(u, v) + h^(v),
g(u) + c^(u, v), g(u), u, j); both are binary heaps over arrays. A heap pops a least entry, and equal entries
are identical, so the order of pops, and with it the tree, the path and every cost, depends on the entries
alone, never on the order they were pushed in. An edge is named by (u, j): the column j of v in u's
neighbour row. The algorithm, in plain Python one step per method, is `bitstar_reference.ReferenceBITStar`.

The loop returns (`search_loop`'s statuses) when the tree reaches the goal more cheaply (IMPROVED: the caller
stamps the time and keeps the path), every `pops` pops (PAUSED: the caller checks its clock), when a heap is
full (GROW), and at three points inside an edge's step where the caller's Python is needed: the first edge
popped when the caller records the queue (RECORD, for the teaching figures), and, for a cost whose turn is
not rate x angle (`rate` NaN), the true cost of an edge whose tail has a parent (ASK_COST) and the costs of a
rewired vertex's edges to its children (ASK_CHILDREN). Each return is at a point where the search resumes
exactly: the step left pending is noted in the counters (STAGE, PENDING) and finished first on the next call.

The tree's children are linked lists (first child, next and previous sibling, `bitstar_tree.link_children`) kept
with the parents.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from rivernav.maps.raster import segment_clear
from rivernav.planning.bitstar_knn import Buckets, query_one
from rivernav.planning.bitstar_tree import link, unlink
from rivernav.planning.edge_cache import FREE, HIGH_TO_LOW, ID_BITS, LOW_TO_HIGH, find
from rivernav.planning.search_prices import price_edge

DONE, IMPROVED, PAUSED, GROW, RECORD, ASK_COST, ASK_CHILDREN = range(7)  # why the loop returned
GO = -1  # an edge's step ran to its end (no return to Python needed)
# Stages of a step left pending at a return (counters[STAGE]): NONE, or PROCESS (the popped edge is still to be
# processed, after RECORD), COST or CHILDREN (the step waits for the answer to ASK_COST or ASK_CHILDREN).
NONE, PROCESS, COST, CHILDREN = range(4)
# Slots of the counters array kept between calls; RECORDS: 1 while the first popped edge is to be recorded;
# PENDING_U, PENDING_J: the pending step's edge (u, j), or (v, 0) for CHILDREN.
VQ, EQ, POPPED, PEAK, LOG, NEW, STARTED, PATH, PRICED, STAGE, PENDING_U, PENDING_J, RECORDS = range(13)
COUNTERS = 13


class TreeArrays(NamedTuple):
    """`bitstar_tree.Tree`'s arrays the loop reads and writes, and the children as linked lists."""

    X: np.ndarray
    g: np.ndarray
    parent: np.ndarray
    edge_cost: np.ndarray
    edge_base: np.ndarray
    expanded_before: np.ndarray
    first_child: np.ndarray  # (n,) first child of each state (-1: none)
    next_sibling: np.ndarray  # (n,) next child of the same parent (-1: none)
    prev_sibling: np.ndarray  # (n,) previous child of the same parent (-1: the first)


class BatchArrays(NamedTuple):
    """The batch's tables (`bitstar_batch.NeighbourTables`) and what lazy checks need."""

    knn: np.ndarray
    c_hat: np.ndarray
    c_plus_h: np.ndarray
    free: np.ndarray
    base_cost: np.ndarray
    h_hat: np.ndarray
    unchecked: np.ndarray  # (n, k) collision result still unknown; (0, 0): all known
    ids: np.ndarray  # stable ids (cache keys of lazily checked edges)
    cache_keys: np.ndarray  # the `EdgeCache` table, read for unchecked edges
    cache_values: np.ndarray
    cells: np.ndarray  # positions in cell coordinates
    blocked: np.ndarray  # padded blocked grid, flat
    h: int
    w: int
    # Rows filled by the search (`bitstar_batch.LazyRows`): a state's row is filled when the search first
    # expands it; rows (0,): every row was filled before the search (`NeighbourTables`).
    rows: np.ndarray  # (n,) the row is filled
    g_hat: np.ndarray  # (n,) lower bound from the start (the useful test)
    raw_dist: np.ndarray  # (n, k) the neighbours' distances, nearest first
    raw_idx: np.ndarray  # (n, k) the neighbours (n: none)
    grid: Buckets  # the states in a bucket grid (`bitstar_knn`)
    best0: float  # c_best at the batch's start (the useful test)
    per_metre: float  # c^ = per_metre x distance
    upper: float  # neighbours closer than this only (inf: k-nearest)
    # Prices left to the search (`search_prices`): the kernel's inputs (`search_prices.kernel`), or NO_KERNEL.
    pricing: tuple


class Heaps(NamedTuple):
    """The queues and the log of checked edges, kept between calls (the caller grows the queues on GROW)."""

    vq_f: np.ndarray  # (cap, 2) key, g
    vq_i: np.ndarray  # (cap, 1) v
    eq_f: np.ndarray  # (cap, 3) f, g + c^, g
    eq_i: np.ndarray  # (cap, 2) u, j
    new_keys: np.ndarray  # (n k,) cache keys of lazily checked edges
    new_free: np.ndarray  # (n k,) their results
    expanded: np.ndarray  # (n,) expanded in this batch
    counts: np.ndarray  # (COUNTERS,) int64 counters (VQ, EQ, POPPED, PEAK, LOG: connections made, NEW, ...)
    path: np.ndarray  # (n,) at IMPROVED: the states from the start to the goal, counts[PATH] of them
    price_keys: np.ndarray  # (n k,) cache keys of the edges the search priced (`search_prices`), (0,): none
    price_cols: np.ndarray  # (n k,) the cache column (direction) of each
    price_vals: np.ndarray  # (n k,) the price
    answer: np.ndarray  # (1,) the caller's answer to ASK_COST: the edge's true cost


NEW_KEYS, NEW_FREE, EXPANDED, COUNTS, PATH_AT, PRICE_KEYS, ANSWER = (Heaps._fields.index(f) for f in (
    "new_keys", "new_free", "expanded", "counts", "path", "price_keys", "answer"))
GRID = BatchArrays._fields.index("grid")


@njit(nogil=True, cache=True, inline="always")
def _less(f, i, a, b):
    """Entry a before entry b: their float columns, then their int columns, compared in order (a tuple's
    order: (key, g, v) for vertices, (f, g + c^, g, u, j) for edges). Written out for the queues' 1-3 float
    and 1-2 int columns (a loop over the columns costs twice as much per comparison)."""
    nf = f.shape[1]
    if f[a, 0] != f[b, 0]:
        return f[a, 0] < f[b, 0]
    if nf > 1 and f[a, 1] != f[b, 1]:
        return f[a, 1] < f[b, 1]
    if nf > 2 and f[a, 2] != f[b, 2]:
        return f[a, 2] < f[b, 2]
    if i[a, 0] != i[b, 0]:
        return i[a, 0] < i[b, 0]
    return i.shape[1] > 1 and i[a, 1] < i[b, 1]


@njit(nogil=True, cache=True, inline="always")
def _swap(f, i, a, b):
    """Swap entries a and b (the queues' 1-3 float and 1-2 int columns, as `_less` reads them)."""
    nf = f.shape[1]
    f[a, 0], f[b, 0] = f[b, 0], f[a, 0]
    if nf > 1:
        f[a, 1], f[b, 1] = f[b, 1], f[a, 1]
    if nf > 2:
        f[a, 2], f[b, 2] = f[b, 2], f[a, 2]
    i[a, 0], i[b, 0] = i[b, 0], i[a, 0]
    if i.shape[1] > 1:
        i[a, 1], i[b, 1] = i[b, 1], i[a, 1]


@njit(nogil=True, cache=True)
def _sift_up(f, i, at):
    while at > 0:
        up = (at - 1) >> 1
        if not _less(f, i, at, up):
            return
        _swap(f, i, at, up)
        at = up


@njit(nogil=True, cache=True)
def _pop(f, i, size):
    """Move the least of `size` heap entries to row `size - 1` (the heap shrinks by one)."""
    _swap(f, i, 0, size - 1)
    size -= 1
    at = 0
    while True:
        low, left = at, 2 * at + 1
        if left < size and _less(f, i, left, low):
            low = left
        if left + 1 < size and _less(f, i, left + 1, low):
            low = left + 1
        if low == at:
            return
        _swap(f, i, at, low)
        at = low


@njit(nogil=True, cache=True)
def _push_vertex(t, b, hp, v, best):
    g = t.g[v]
    key = g + b.h_hat[v]
    if key < best:
        at = hp.counts[VQ]
        hp.vq_f[at, 0], hp.vq_f[at, 1], hp.vq_i[at, 0] = key, g, v
        hp.counts[VQ] = at + 1
        _sift_up(hp.vq_f, hp.vq_i, at)
        hp.expanded[v] = False


@njit(nogil=True, cache=True)
def _expand(t, b, hp, v, best):
    """Queue v's outgoing edges that could help (to samples, and rewiring edges if v is new), its row filled first if
    need be."""
    if b.rows.shape[0] > 0 and not b.rows[v]:
        fill_row(b, v)
    hp.expanded[v] = True
    gv = t.g[v]
    k = b.knn.shape[1]
    helps = False
    for j in range(k):
        if gv + b.c_plus_h[v, j] < best:
            helps = True
            break
    if not helps:
        return
    old = t.expanded_before[v]
    for j in range(k):
        f = gv + b.c_plus_h[v, j]
        if not f < best:
            continue
        w = b.knn[v, j]
        gw = t.g[w]
        if old:
            ok = gw == np.inf
        else:
            ok = gw == np.inf or (gv + b.c_hat[v, j] < gw and t.parent[w] != v and w != t.parent[v])
        if ok:
            at = hp.counts[EQ]
            hp.eq_f[at, 0], hp.eq_f[at, 1], hp.eq_f[at, 2] = f, gv + b.c_hat[v, j], gv
            hp.eq_i[at, 0], hp.eq_i[at, 1] = v, j
            hp.counts[EQ] = at + 1
            _sift_up(hp.eq_f, hp.eq_i, at)
    if hp.counts[EQ] > hp.counts[PEAK]:
        hp.counts[PEAK] = hp.counts[EQ]


@njit(nogil=True, cache=True, inline="always")
def _turn(X, p, a, c):
    ix, iy = X[a, 0] - X[p, 0], X[a, 1] - X[p, 1]
    ox, oy = X[c, 0] - X[a, 0], X[c, 1] - X[a, 1]
    return abs(math.atan2(ix * oy - iy * ox, ix * ox + iy * oy))


@njit(nogil=True, cache=True)
def _free(b, hp, u, j, v):
    """The edge's collision result: from the table, else from the cache, else checked now and logged (both
    directions' slots filled)."""
    if b.unchecked.shape[0] == 0 or not b.unchecked[u, j]:
        return b.free[u, j]
    key = min(b.ids[u], b.ids[v]) << ID_BITS | max(b.ids[u], b.ids[v])
    at = find(b.cache_keys, key)
    if at >= 0:
        ok = b.cache_values[at, FREE] > 0.0
    else:
        ok = segment_clear(b.blocked, b.h, b.w, b.cells[u, 0], b.cells[u, 1], b.cells[v, 0], b.cells[v, 1])
        new = hp.counts[NEW]
        hp.new_keys[new], hp.new_free[new] = key, ok
        hp.counts[NEW] = new + 1
    b.free[u, j], b.unchecked[u, j] = ok, False
    if b.rows.shape[0] > 0 and not b.rows[v]:
        return ok  # v's row is not filled yet: it takes the result when it is (`fill_row`)
    for jr in range(b.knn.shape[1]):
        if b.knn[v, jr] == u and b.unchecked[v, jr]:
            b.free[v, jr], b.unchecked[v, jr] = ok, False
    return ok


@njit(nogil=True, cache=True)
def fill_row(b, u):
    """Fill u's row as `batch_edges.edge_pass` fills a lazy table's (k nearest from the bucket grid, c^, the
    useful test against the batch's starting c_best, collision results left unchecked), and take the
    collision result of each edge whose reverse the search has already resolved (what `_free` would have
    written into this row had it been filled then)."""
    b.rows[u] = True
    n, k = b.knn.shape
    dist, index = b.raw_dist[u], b.raw_idx[u]
    query_one(b.grid, b.grid.points[u, 0], b.grid.points[u, 1], k, b.upper * b.upper, dist, index)
    for j in range(k):
        v = index[j]
        dist[j] = math.sqrt(dist[j])
        valid = v < n and v != u and v != 0 and u != 1
        b.knn[u, j] = v if valid else 0
        c = b.per_metre * dist[j] if valid else np.inf
        b.c_hat[u, j] = c
        b.free[u, j], b.unchecked[u, j] = False, False
        if not (valid and b.g_hat[u] + c + b.h_hat[v] < b.best0):
            b.c_plus_h[u, j] = np.inf
            continue
        b.c_plus_h[u, j] = c + b.h_hat[v]
        b.unchecked[u, j] = True
        if b.rows[v]:
            for jr in range(k):
                if b.knn[v, jr] == u and b.c_plus_h[v, jr] < np.inf and not b.unchecked[v, jr]:
                    b.free[u, j], b.unchecked[u, j] = b.free[v, jr], False


@njit(nogil=True, cache=True)
def _recost_children(t, v, rate):
    """v was rewired: the edges to its children re-costed with the turn at v (base + rate x angle)."""
    p = t.parent[v]
    c = t.first_child[v]
    while c >= 0:
        t.edge_cost[c] = t.edge_base[c] + (rate * _turn(t.X, p, v, c) if p >= 0 else 0.0)
        c = t.next_sibling[c]


@njit(nogil=True, cache=True)
def _descend(t, b, hp, v, best):
    """Pass v's new cost-to-come down its subtree (the edges keep their costs), requeueing every state it reaches."""
    stack = [v]
    while len(stack) > 0:
        p = stack.pop()
        c = t.first_child[p]
        while c >= 0:
            t.g[c] = t.g[p] + t.edge_cost[c]
            _push_vertex(t, b, hp, c, best)
            stack.append(c)
            c = t.next_sibling[c]


@njit(nogil=True, cache=True)
def _pause(hp, stage, u, j, status):
    """Leave the step of edge (u, j) pending at `stage` and return `status` to the caller."""
    c = hp.counts
    c[STAGE], c[PENDING_U], c[PENDING_J] = stage, u, j
    return status


@njit(nogil=True, cache=True)
def _process_edge(t, b, hp, u, j, best, turning, rate):
    """The first cheap test, the edge's price and true cost (the turn at u from u's parent), then `_add_edge`; GO, or
    ASK_COST for a turn that is not rate x angle (`rate` NaN)."""
    v = b.knn[u, j]
    if t.g[u] + b.c_hat[u, j] >= t.g[v]:
        return GO
    base = b.base_cost[u, j]
    if base < 0.0:  # a mark: priced now (`search_prices`)
        base = _price_now(t, b, hp, u, j, v, base)
    p = t.parent[u]
    if not (turning and p >= 0):
        return _add_edge(t, b, hp, u, j, base, base, best, turning, rate)
    if math.isnan(rate):
        return _pause(hp, COST, u, j, ASK_COST)
    return _add_edge(t, b, hp, u, j, base, base + rate * _turn(t.X, p, u, v), best, turning, rate)


@njit(nogil=True, cache=True)
def _add_edge(t, b, hp, u, j, base, c_true, best, turning, rate):
    """The tests with the true cost, then the collision result, then add or rewire v (u its parent); GO, or
    ASK_CHILDREN for a rewired vertex with children and a turn that is not rate x angle."""
    v = b.knn[u, j]
    g = t.g
    if g[u] + c_true + b.h_hat[v] >= best or g[u] + c_true >= g[v]:
        return GO
    if not _free(b, hp, u, j, v):
        return GO
    was_vertex = g[v] < np.inf
    old = t.parent[v]
    t.parent[v], t.edge_cost[v], t.edge_base[v] = u, c_true, base
    g[v] = g[u] + c_true
    if was_vertex:
        unlink(t.first_child, t.next_sibling, t.prev_sibling, old, v)
    link(t.first_child, t.next_sibling, t.prev_sibling, u, v)
    hp.counts[LOG] += 1
    if was_vertex:
        if turning and math.isnan(rate) and t.first_child[v] >= 0:
            return _pause(hp, CHILDREN, v, 0, ASK_CHILDREN)
        if turning:
            _recost_children(t, v, rate)
        _descend(t, b, hp, v, best)
    _push_vertex(t, b, hp, v, best)
    return GO


@njit(nogil=True, cache=True)
def _resume(t, b, hp, best, turning, rate):
    """Finish the step left pending at the last return (the caller has answered what it asked); GO or a status."""
    c = hp.counts
    stage, u, j = c[STAGE], c[PENDING_U], c[PENDING_J]
    c[STAGE] = NONE
    if stage == PROCESS:
        return _process_edge(t, b, hp, u, j, best, turning, rate)
    if stage == COST:
        return _add_edge(t, b, hp, u, j, b.base_cost[u, j], hp.answer[0], best, turning, rate)
    _descend(t, b, hp, u, best)  # CHILDREN: the caller re-costed u's edges to its children
    _push_vertex(t, b, hp, u, best)
    return GO


@njit(nogil=True, cache=True)
def _price_now(t, b, hp, u, j, v, mark):
    """Price u -> v as `mark` says, into its slot and the log for the cache."""
    price = price_edge(b.pricing, t.X, u, v, mark)
    b.base_cost[u, j] = price
    at = hp.counts[PRICED]
    hp.price_keys[at] = min(b.ids[u], b.ids[v]) << ID_BITS | max(b.ids[u], b.ids[v])
    hp.price_cols[at] = LOW_TO_HIGH if b.ids[u] < b.ids[v] else HIGH_TO_LOW
    hp.price_vals[at] = price
    hp.counts[PRICED] = at + 1
    return price


@njit(nogil=True, cache=True)
def search_loop(t, b, hp, best, turning, rate, pops):
    """Run the batch's search (see the module docstring); returns DONE, IMPROVED, PAUSED, GROW, RECORD, ASK_COST
    or ASK_CHILDREN."""
    n, k = b.knn.shape
    c = hp.counts
    if c[STARTED] == 0:
        c[STARTED] = 1
        for v in range(n):
            if t.g[v] < np.inf:
                _push_vertex(t, b, hp, v, best)
    if c[STAGE] != NONE:
        status = _resume(t, b, hp, best, turning, rate)
        if status != GO:
            return status
        if t.g[1] < best * (1 - 1e-12):
            _write_path(t.parent, hp.path, c)
            return IMPROVED
    for _ in range(pops):
        while c[VQ] > 0 and (c[EQ] == 0 or hp.vq_f[0, 0] <= hp.eq_f[0, 0]):
            if c[EQ] + k > len(hp.eq_f):
                return GROW
            _pop(hp.vq_f, hp.vq_i, c[VQ])
            c[VQ] -= 1
            key, gv, v = hp.vq_f[c[VQ], 0], hp.vq_f[c[VQ], 1], hp.vq_i[c[VQ], 0]
            if gv != t.g[v] or hp.expanded[v]:
                continue
            if key >= best:
                c[VQ] = 0
                break
            _expand(t, b, hp, v, best)
        if c[EQ] == 0:
            return DONE
        if c[VQ] + n + 1 > len(hp.vq_f):
            return GROW
        _pop(hp.eq_f, hp.eq_i, c[EQ])
        c[EQ] -= 1
        key, gu, u, j = hp.eq_f[c[EQ], 0], hp.eq_f[c[EQ], 2], hp.eq_i[c[EQ], 0], hp.eq_i[c[EQ], 1]
        if gu != t.g[u]:
            continue
        if key >= best:
            c[EQ], c[VQ] = 0, 0
            return DONE
        c[POPPED] += 1
        if c[RECORDS] == 1:  # the queue as it is after the first pop, for the caller to record
            c[RECORDS] = 0
            return _pause(hp, PROCESS, u, j, RECORD)
        status = _process_edge(t, b, hp, u, j, best, turning, rate)
        if status != GO:
            return status
        if t.g[1] < best * (1 - 1e-12):
            _write_path(t.parent, hp.path, c)
            return IMPROVED
    return PAUSED


@njit(nogil=True, cache=True)
def _write_path(parent, path, c):
    """The goal's path in the tree (state indices from the start to the goal) into path[:c[PATH]]."""
    m, v = 1, 1
    while parent[v] >= 0:
        v, m = parent[v], m + 1
    v = 1
    for i in range(m - 1, -1, -1):
        path[i] = v
        v = parent[v]
    c[PATH] = m



@njit(nogil=True, cache=True)
def search_plain(t, b_head, grid, b_tail, hp, best, turning, rate, pops):
    """`search_loop` with its named tuples passed as plain ones and named again inside: numba types a call's plain
    tuples of arrays about twice as fast as named ones, and the loop is called at every improvement."""
    b = BatchArrays(*(b_head + (Buckets(*grid),) + b_tail))
    return search_loop(TreeArrays(*t), b, Heaps(*hp), best, turning, rate, pops)
