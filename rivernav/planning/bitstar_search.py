"""BIT*'s search of one batch as one compiled loop: the queues of `bitstar_queues` and the edge processing
of `bitstar.BITStar._process_edge`, step for step, without a Python round trip per vertex or edge.

The loop is the same algorithm as the Python search, on the same tables: a vertex queue ordered by
(g(v) + h^(v), g(v), v) feeding an edge queue ordered by (g(u) + c^(u, v) + h^(v), g(u) + c^(u, v), g(u),
u, j), the same cheap tests in the same order, the same rewiring and propagation down the subtree. Both
queues are binary heaps over arrays; a heap pops a least entry, and equal entries are identical, so the
order of pops, and with it the tree, the path and every cost, equals the Python search's (a test compares
them). It serves costs whose turn, if any, is rate x angle (`bitstar_batch.CostTraits.turn_rate`); others
and observed runs (which record the first queue) use the Python search.

The loop returns to Python when the tree reaches the goal more cheaply (the caller stamps the time and
keeps the path), every `PAUSE_POPS` pops (the caller checks its clock), and when a heap is
full (the caller grows it); each return is at a point where the search resumes exactly.

**Lazy collision checks.** Lazy tables (`batch_edges.Tables.unchecked`) leave every collision result to
the loop: when it first reads one, it looks the edge up in the cross-batch cache (`edge_cache`) or, if
the cache does not hold it, checks it exactly (`raster.segment_clear`) and logs the result for the cache,
as OMPL's BIT* checks an edge only when the search reaches it; both directions' slots are filled. A
batch then reads the few hundred to few thousand edges its search pops, not the 10^4-10^6 its table holds.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from rivernav.maps.raster import segment_clear
from rivernav.planning.bitstar_knn import PER_CELL, Buckets, build, query_one
from rivernav.planning.edge_cache import FREE, HIGH_TO_LOW, ID_BITS, LOW_TO_HIGH, EdgeCache, find
from rivernav.planning.search_prices import NO_KERNEL, price_edge

DONE, IMPROVED, PAUSED, GROW = 0, 1, 2, 3  # why the loop returned
PAUSE_POPS = 256  # edges popped between two clock checks (~0.05-0.2 ms of compiled search)
# Slots of the counters array kept between calls
VQ, EQ, POPPED, PEAK, LOG, NEW, STARTED, PATH, PRICED = range(9)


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
    counts: np.ndarray  # int64 counters (VQ, EQ, POPPED, PEAK, LOG: connections made, NEW, STARTED, PATH)
    path: np.ndarray  # (n,) at IMPROVED: the states from the start to the goal, counts[PATH] of them
    price_keys: np.ndarray  # (n k,) cache keys of the edges the search priced (`search_prices`), (0,): none
    price_cols: np.ndarray  # (n k,) the cache column (direction) of each
    price_vals: np.ndarray  # (n k,) the price


NEW_KEYS, NEW_FREE, EXPANDED, COUNTS, PATH_AT, PRICE_KEYS = (Heaps._fields.index(f) for f in (
    "new_keys", "new_free", "expanded", "counts", "path", "price_keys"))


class CompiledQueues:
    """One batch searched by `search_loop`; the attributes `bitstar.BITStar` reads of `SearchQueues`.

    The loop's arguments are kept as the plain tuples `search_plain` takes (`TreeArrays`, `BatchArrays` in three
    parts, `Heaps`), made once per batch: the named tuples are made inside the compiled call.
    """

    def __init__(self, tree, tables, turn_rate: float | None, turning: bool):
        self.tree, self.tables = tree, tables
        self.turning, self.turn_rate = turning, 0.0 if turn_rate is None else float(turn_rate)
        n, k = tables.knn.shape
        lazy = tables.unchecked.shape[0] > 0
        links = getattr(tables, "links", None)  # `LazyRows` fills the child lists in the call that makes its rows
        if links is not None:
            tables.links = None  # taken: a second search of these rows makes its own
        else:
            links = np.empty((3, n), np.int64)
            link_children(tree.parent, *links)
        first, nxt, prev = links
        self.heaps = new_heaps(n, k, lazy, getattr(tables, "pricing", None) is not None)
        self.counts, self.expanded = self.heaps[COUNTS], self.heaps[EXPANDED]
        blocked, cache = tables.blocked, tables.cache
        rows_head, grid, rows_tail = _row_fields(tables)
        rows_tail += (getattr(tables, "pricing", None) or NO_KERNEL,)
        self._plain = ((tree.X, tree.g, tree.parent, tree.edge_cost, tree.edge_base, tree.expanded_before, first, nxt,
                        prev),
                       (tables.knn, tables.c_hat, tables.c_plus_h, tables.free, tables.base_cost, tables.h_hat,
                        tables.unchecked, tables.ids, cache.keys, cache.values, tables.cells, blocked.flat, blocked.h,
                        blocked.w) + rows_head, grid, rows_tail, self.heaps)
        self.first_queue = np.empty((0, 2, 2))

    @property
    def batch(self) -> BatchArrays:
        """The batch's arrays as the loop names them (made when asked for: tests, inspection)."""
        _, head, grid, tail, _ = self._plain
        return BatchArrays(*head, Buckets(*grid), *tail)

    def improved_path(self) -> np.ndarray:
        """After `run` returned IMPROVED: the positions from the start to the goal (what `Tree.path_to(1)` gives),
        from the path the loop wrote as it returned."""
        return self.tree.X[self.heaps[PATH_AT][: self.counts[PATH]]]

    @property
    def popped(self) -> int:
        return int(self.counts[POPPED])

    @property
    def queue_peak(self) -> int:
        return int(self.counts[PEAK])

    def run(self, best: float, pops: int = PAUSE_POPS) -> int:
        """Search on until DONE, IMPROVED (g(goal) below `best`) or PAUSED (after `pops` pops); grows full arrays."""
        while True:
            status = search_plain(*self._plain, best, self.turning, self.turn_rate, pops)
            if status != GROW:
                return status
            self._grow()

    def _grow(self) -> None:
        vq_f, vq_i, eq_f, eq_i, *rest = self.heaps
        c = self.counts
        n, k = self.tables.knn.shape
        vq_f, vq_i = _room(vq_f, c[VQ], n + 1), _room(vq_i, c[VQ], n + 1)
        eq_f, eq_i = _room(eq_f, c[EQ], k), _room(eq_i, c[EQ], k)
        self.heaps = (vq_f, vq_i, eq_f, eq_i, *rest)
        self._plain = self._plain[:4] + (self.heaps,)

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """After the batch: the tree told its parents changed (its children sets are rebuilt when asked for);
        (keys, results) of the lazily checked edges, for the cache."""
        c, new_keys, new_free = self.counts, self.heaps[NEW_KEYS], self.heaps[NEW_FREE]
        if c[LOG]:
            self.tree.children_changed()
        return new_keys[: c[NEW]].copy(), new_free[: c[NEW]].copy()

    def prices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """After the batch: (keys, columns, prices) of the edges the search priced (`search_prices`), for the cache."""
        keys, columns, values = self.heaps[PRICE_KEYS : PRICE_KEYS + 3]
        m = self.counts[PRICED]
        return keys[:m].copy(), columns[:m].copy(), values[:m].copy()


_NO_GRID = (np.zeros((1, 2)), np.zeros(1, np.int64), np.zeros(2, np.int64), np.zeros(2), 1.0, 1, 1, 0.0)
_NO_ROWS = ((np.zeros(0, bool), np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0), np.int64)), _NO_GRID,
            (np.inf, 1.0, np.inf))


def _row_fields(tables) -> tuple:
    """The `BatchArrays` fields of rows filled by the search (`LazyRows`) as `search_plain` takes them (the fields
    before the grid, the grid, the fields after), or placeholders (tables filled)."""
    if getattr(tables, "rows", None) is None:
        return _NO_ROWS
    return ((tables.rows, tables.g_hat, tables.raw_dist, tables.raw_idx), tuple(tables.grid),
            (tables.best, tables.per_metre, tables.upper))


def _room(a: np.ndarray, used: int, extra: int) -> np.ndarray:
    """`a`, or a copy twice as long, so that `used + extra` rows fit."""
    if used + extra <= len(a):
        return a
    out = np.empty((max(2 * len(a), used + extra),) + a.shape[1:], a.dtype)
    out[:used] = a[:used]
    return out


def new_heaps(n: int, k: int, lazy: bool, priced: bool = False) -> tuple:
    """The `Heaps` arrays of a batch over n states with k columns (made by NumPy: an array made inside compiled
    code costs a Python call of numba's to hand back, several times what `np.empty` costs); `priced`: the search
    prices edges (`search_prices`)."""
    cap, log, prices = 2 * n + 64, n * k if lazy else 0, n * k if priced else 0
    return (np.empty((cap, 2)), np.empty((cap, 1), np.int64), np.empty((4 * cap, 3)), np.empty((4 * cap, 2), np.int64),
            np.empty(log, np.int64), np.empty(log, np.bool_), np.zeros(n, np.bool_), np.zeros(9, np.int64),
            np.empty(n, np.int64), np.empty(prices, np.int64), np.empty(prices, np.int64), np.empty(prices))


def child_lists(parent: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tree's children as linked lists: (first child, next sibling, previous sibling) per state."""
    links = np.empty((3, len(parent)), np.int64)
    link_children(parent, *links)
    return tuple(links)


@njit(nogil=True, cache=True)
def link_children(parent, first, nxt, prev):
    """Fill (first child, next sibling, previous sibling) per state (-1: none) from `parent`."""
    first[:], nxt[:], prev[:] = -1, -1, -1
    for v in range(len(parent)):
        p = parent[v]
        if p >= 0:
            _link(first, nxt, prev, p, v)


@njit(nogil=True, cache=True, inline="always")
def _link(first, nxt, prev, p, v):
    head = first[p]
    nxt[v], prev[v] = head, -1
    if head >= 0:
        prev[head] = v
    first[p] = v


@njit(nogil=True, cache=True, inline="always")
def _unlink(first, nxt, prev, p, v):
    if prev[v] >= 0:
        nxt[prev[v]] = nxt[v]
    else:
        first[p] = nxt[v]
    if nxt[v] >= 0:
        prev[nxt[v]] = prev[v]
    nxt[v], prev[v] = -1, -1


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
    """Queue v's outgoing edges that could help (`SearchQueues.expand`), its row filled first if need be."""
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
def _propagate(t, b, hp, v, best, turning, rate):
    """v was rewired: re-cost the edges to its children (turning at v) and pass the change down the subtree."""
    if turning:
        p = t.parent[v]
        c = t.first_child[v]
        while c >= 0:
            t.edge_cost[c] = t.edge_base[c] + (rate * _turn(t.X, p, v, c) if p >= 0 else 0.0)
            c = t.next_sibling[c]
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
def _process_edge(t, b, hp, u, j, best, turning, rate):
    """`BITStar._process_edge`: the cheap tests, then the collision result, then add or rewire v."""
    v = b.knn[u, j]
    g = t.g
    if g[u] + b.c_hat[u, j] >= g[v]:
        return
    base = b.base_cost[u, j]
    if base < 0.0:  # a mark: priced now (`search_prices`)
        base = _price_now(t, b, hp, u, j, v, base)
    p = t.parent[u]
    c_true = base + rate * _turn(t.X, p, u, v) if turning and p >= 0 else base
    if g[u] + c_true + b.h_hat[v] >= best or g[u] + c_true >= g[v]:
        return
    if not _free(b, hp, u, j, v):
        return
    was_vertex = g[v] < np.inf
    old = t.parent[v]
    t.parent[v], t.edge_cost[v], t.edge_base[v] = u, c_true, base
    g[v] = g[u] + c_true
    if was_vertex:
        _unlink(t.first_child, t.next_sibling, t.prev_sibling, old, v)
    _link(t.first_child, t.next_sibling, t.prev_sibling, u, v)
    hp.counts[LOG] += 1
    if was_vertex:
        _propagate(t, b, hp, v, best, turning, rate)
    _push_vertex(t, b, hp, v, best)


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
    """Run the batch's search (see the module docstring); returns DONE, IMPROVED, PAUSED or GROW."""
    n, k = b.knn.shape
    c = hp.counts
    if c[STARTED] == 0:
        c[STARTED] = 1
        for v in range(n):
            if t.g[v] < np.inf:
                _push_vertex(t, b, hp, v, best)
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
        _process_edge(t, b, hp, u, j, best, turning, rate)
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


GRID = BatchArrays._fields.index("grid")


@njit(nogil=True, cache=True)
def search_plain(t, b_head, grid, b_tail, hp, best, turning, rate, pops):
    """`search_loop` with its named tuples passed as plain ones and named again inside: numba types a call's plain
    tuples of arrays about twice as fast as named ones, and the loop is called at every improvement."""
    b = BatchArrays(*(b_head + (Buckets(*grid),) + b_tail))
    return search_loop(TreeArrays(*t), b, Heaps(*hp), best, turning, rate, pops)


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the loop, with exactly the argument
    types the planner passes, on a start, a goal and one sample in a free 4 x 4 grid: tables filled before
    the search (collision results known, then left unchecked) and rows filled by the search."""
    X = np.array([[0.5, 0.5], [3.5, 0.5], [2.0, 0.5]])
    knn = np.array([[2, 1], [0, 2], [1, 0]], dtype=np.int64)
    c_hat = np.hypot(*(X[knn] - X[:, None, :]).transpose(2, 0, 1))
    h_hat = np.hypot(*(X - X[1]).T)
    child_lists(np.full(3, -1, np.int64))
    for mode in ("known", "unchecked", "rows"):
        t = TreeArrays(X, np.array([0.0, np.inf, np.inf]), np.full(3, -1, np.int64), np.zeros(3), np.zeros(3),
                       np.zeros(3, bool), *child_lists(np.full(3, -1, np.int64)))
        unchecked = np.zeros((0, 0), bool) if mode == "known" else np.ones((3, 2), bool)
        head, grid, tail = _NO_ROWS
        # Prices left to the search in the first mode: marks in its table (`search_prices`), priced on a 2 x 2 grid
        pricing = (np.zeros((36, 2)), np.zeros(36, bool), 2, 2, 1.0, 1.0, 0.5, 1.0) if mode == "known" else NO_KERNEL
        rows = (*head, Buckets(*grid), *tail, pricing)
        if mode == "rows":
            rows = (np.zeros(3, bool), np.hypot(*(X - X[0]).T), np.empty((3, 2)), np.empty((3, 2), np.int64),
                    build(X, PER_CELL), np.inf, 1.0, np.inf, NO_KERNEL)
        table, c = EdgeCache(), c_hat.copy()
        base = np.where(knn == 1, -1.0, c) if mode == "known" else c
        b = BatchArrays(knn.copy(), c, c + h_hat[knn], np.ones((3, 2), bool), base, h_hat, unchecked,
                        np.arange(3, dtype=np.int64), table.keys, table.values, X.copy(), np.zeros(36, bool), 4, 4,
                        *rows)
        hp = Heaps(np.empty((16, 2)), np.empty((16, 1), np.int64), np.empty((16, 3)), np.empty((16, 2), np.int64),
                   np.empty(6, np.int64), np.empty(6, bool), np.zeros(3, bool),
                   np.zeros(9, np.int64), np.empty(3, np.int64), np.empty(6, np.int64), np.empty(6, np.int64),
                   np.empty(6))
        best = np.inf
        while search_loop(t, b, hp, best, mode == "unchecked", 0.5, 8) != DONE:
            best = t.g[1]
        search_plain(tuple(t), tuple(b[:GRID]), tuple(b.grid), tuple(b[GRID + 1:]), tuple(hp), best, False, 0.0, 1)
