"""BIT*'s search of one batch, as the planner drives it: `CompiledQueues` hands one batch's tree and tables to the
compiled loop (`bitstar_loop.search_loop`) and answers what the loop returns for (see its docstring): it grows the
heaps when they are full, records the queue at the first pop for an observer (the teaching figures), and prices
the turns of a cost whose turn is not rate x angle through the cost's own `segment_costs` (`bitstar_batch.EdgeCosts`).
Every cost and every observed or unobserved run is searched by the same loop; the readable search, one step of the
paper per method, is `bitstar_reference.ReferenceBITStar` (the test oracle and the teaching view).

**Lazy collision checks.** Lazy tables (`batch_edges.Tables.unchecked`) leave every collision result to
the loop: when it first reads one, it looks the edge up in the cross-batch cache (`edge_cache`) or, if
the cache does not hold it, checks it exactly (`raster.segment_clear`) and logs the result for the cache,
as OMPL's BIT* checks an edge only when the search reaches it; both directions' slots are filled. A
batch then reads the few hundred to few thousand edges its search pops, not the 10^4-10^6 its table holds.
"""

from __future__ import annotations

import numpy as np

from rivernav.planning.bitstar_knn import PER_CELL, Buckets, build
from rivernav.planning.bitstar_loop import (
    ANSWER,
    ASK_CHILDREN,
    ASK_COST,
    COUNTERS,
    COUNTS,
    DONE,
    EQ,
    EXPANDED,
    GRID,
    GROW,
    IMPROVED,
    NEW,
    NEW_FREE,
    NEW_KEYS,
    PATH,
    PATH_AT,
    PAUSED,
    PEAK,
    PENDING_J,
    PENDING_U,
    POPPED,
    PRICE_KEYS,
    PRICED,
    RECORD,
    RECORDS,
    VQ,
    BatchArrays,
    Heaps,
    TreeArrays,
    search_loop,
    search_plain,
)
from rivernav.planning.bitstar_tree import link_children
from rivernav.planning.edge_cache import EdgeCache
from rivernav.planning.search_prices import NO_KERNEL

__all__ = ["DONE", "IMPROVED", "PAUSED", "CompiledQueues", "child_lists", "new_heaps", "warm_up"]

PAUSE_POPS = 256  # edges popped between two clock checks (~0.05-0.2 ms of compiled search)
FIRST_QUEUE = 500  # best queued edges an observed batch records at its first pop (enough to draw the queue's front)


class CompiledQueues:
    """One batch searched by the compiled loop: what `bitstar.BITStar` reads of a batch's search (`popped`,
    `queue_peak`, `expanded`, `first_queue`, `improved_path`, `finish`, `prices`).

    `edge_costs` (`bitstar_batch.EdgeCosts`) says whether the cost turns and how; `record`: the batch keeps the
    best queued edges at its first pop (`first_queue`, for an observer). The loop's arguments are kept as the plain
    tuples `search_plain` takes (`TreeArrays`, `BatchArrays` in three parts, `Heaps`), made once per batch: the
    named tuples are made inside the compiled call.
    """

    def __init__(self, tree, tables, edge_costs, record: bool = False):
        self.tree, self.tables, self.edge_costs = tree, tables, edge_costs
        rate = edge_costs.turn_rate
        self.turning = edge_costs.turning
        self.turn_rate = (np.nan if self.turning else 0.0) if rate is None else float(rate)  # NaN: ask the cost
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
        self.counts[RECORDS] = int(record)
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
        """Search on until DONE, IMPROVED (g(goal) below `best`) or PAUSED (after `pops` pops), answering what the loop
        returns for on the way (full heaps, the queue to record, a turn to price)."""
        answers = {GROW: self._grow, RECORD: self._record_queue, ASK_COST: self._answer_cost,
                   ASK_CHILDREN: self._answer_children}
        while True:
            status = search_plain(*self._plain, best, self.turning, self.turn_rate, pops)
            if status not in answers:
                return status
            answers[status]()

    def _record_queue(self) -> None:
        """The best `FIRST_QUEUE` queued edges after the first pop, best first, as segments (`BatchSnapshot`)."""
        m = self.counts[EQ]
        f, i = self.heaps[2][:m], self.heaps[3][:m]
        best = np.lexsort((i[:, 1], i[:, 0], f[:, 2], f[:, 1], f[:, 0]))[:FIRST_QUEUE]
        u, j = i[best, 0], i[best, 1]
        X = self.tree.X
        self.first_queue = np.stack((X[u], X[self.tables.knn[u, j]]), axis=1).reshape(-1, 2, 2)

    def _answer_cost(self) -> None:
        """The true cost of the pending edge u -> v with u's parent, from the cost itself (`EdgeCosts.edge`)."""
        u, j = self.counts[PENDING_U], self.counts[PENDING_J]
        tree, v = self.tree, self.tables.knn[u, j]
        self.heaps[ANSWER][0] = self.edge_costs.edge(tree.X, tree.parent[u], u, v, self.tables.base_cost[u, j])

    def _answer_children(self) -> None:
        """The rewired vertex's edges to its children re-costed with the turn at it (`EdgeCosts.children`)."""
        v, tree = self.counts[PENDING_U], self.tree
        first, nxt = self._plain[0][6], self._plain[0][7]
        kids, c = [], first[v]
        while c >= 0:
            kids.append(int(c))
            c = nxt[c]
        kids.sort()
        tree.edge_cost[kids] = self.edge_costs.children(tree.X, tree.parent[v], v, kids, tree.edge_base)

    def _grow(self) -> None:
        vq_f, vq_i, eq_f, eq_i, *rest = self.heaps
        c = self.counts
        n, k = self.tables.knn.shape
        vq_f, vq_i = _room(vq_f, c[VQ], n + 1), _room(vq_i, c[VQ], n + 1)
        eq_f, eq_i = _room(eq_f, c[EQ], k), _room(eq_i, c[EQ], k)
        self.heaps = (vq_f, vq_i, eq_f, eq_i, *rest)
        self._plain = self._plain[:4] + (self.heaps,)

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """After the batch: (keys, results) of the lazily checked edges, for the cache."""
        c, new_keys, new_free = self.counts, self.heaps[NEW_KEYS], self.heaps[NEW_FREE]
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
            np.empty(log, np.int64), np.empty(log, np.bool_), np.zeros(n, np.bool_), np.zeros(COUNTERS, np.int64),
            np.empty(n, np.int64), np.empty(prices, np.int64), np.empty(prices, np.int64), np.empty(prices),
            np.zeros(1))


def child_lists(parent: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tree's children as linked lists: (first child, next sibling, previous sibling) per state."""
    links = np.empty((3, len(parent)), np.int64)
    link_children(parent, *links)
    return tuple(links)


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
                   np.zeros(COUNTERS, np.int64), np.empty(3, np.int64), np.empty(6, np.int64),
                   np.empty(6, np.int64), np.empty(6), np.zeros(1))
        best = np.inf
        while search_loop(t, b, hp, best, mode == "unchecked", 0.5, 8) != DONE:
            best = t.g[1]
        search_plain(tuple(t), tuple(b[:GRID]), tuple(b.grid), tuple(b[GRID + 1:]), tuple(hp), best, False, 0.0, 1)
