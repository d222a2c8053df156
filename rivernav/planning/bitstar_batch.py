"""BIT*'s implicit graph for one batch: the neighbour tables of the batch's fixed set of states, with their
heuristic costs, collision results and turn-free true costs precomputed, and the cost helper that adds the
turn at an edge's tail (see `bitstar.py` for the algorithm, `bitstar_loop` for the search of the tables).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from rivernav.energy import LengthCost
from rivernav.planning import bitstar_knn
from rivernav.planning.batch_edges import BOTH, Blocked, Cache, Neighbours, States, Tables, edge_pass
from rivernav.planning.bitstar_tree import link_children
from rivernav.planning.search_prices import HEAD, TAIL

# Rows of heavy batch work worth a parallel block of their own (our choice): 128 rows of k-NN queries or of
# the edge pass are several times the work a pool thread spends waking and taking a block (figures in
# benchmarks/results/bitstar_history.md).
EDGE_ROWS = 128


class CostTraits(NamedTuple):
    """What BIT* needs to know of a cost beyond the protocol (see `cost_traits`)."""

    exact: bool  # the lower bound is the true cost
    turning: bool  # the cost charges for turning (depends on the point before a segment)
    turn_rate: float | None  # turning cost per radian when it is exactly linear in the angle, else None


def cost_traits(cost, probe_points: np.ndarray) -> CostTraits:
    """(lower bound is the true cost, cost charges for turning, turning cost per radian if it is exactly linear).

    Exactness is the cost's own trait `lower_bound_is_exact` (a bound of a and b alone that equals the cost
    leaves nothing to charge for turning). Turning is probed once, through the protocol only: turning =
    segment_costs(a, b, prev) - segment_costs(a, b) at four angles and two places. When it is rate x angle
    everywhere probed (as for `EnergyCost`), BIT* adds the turn in scalar arithmetic at pop time instead of
    a vectorised call for one edge.
    """
    if getattr(cost, "lower_bound_is_exact", False):
        return CostTraits(True, False, None)
    angles = np.array([np.pi / 6, np.pi / 2, 5 * np.pi / 6, np.pi])
    a = np.repeat(probe_points[:2], len(angles), axis=0)
    out = np.column_stack((np.cos(angles), np.sin(angles)))
    # 1 m legs: short enough to stay in the water around the start and goal, long enough that the heading
    # of a leg is exact to ~1e-12 rad at map coordinates of ~1e4 m (millimetre legs lose ~1e-9 of the rate).
    out = np.tile(out, (2, 1)) * 1.0
    b, prev = a + out, a - np.tile([[1.0, 0.0]], (len(a), 1))
    with np.errstate(all="ignore"):
        turn = cost.segment_costs(a, b, prev) - cost.segment_costs(a, b)
    if np.allclose(turn, 0.0, atol=1e-12):
        return CostTraits(False, False, None)
    rate = turn / np.tile(angles, 2)
    linear = np.isfinite(rate).all() and np.allclose(rate, rate[0], rtol=1e-6)
    return CostTraits(False, True, float(rate[0]) if linear else None)


def turn_angle(prev, a, b) -> float:
    """Heading change in radians at a between prev -> a and a -> b (scalar arithmetic, for one edge)."""
    ix, iy = a[0] - prev[0], a[1] - prev[1]
    ox, oy = b[0] - a[0], b[1] - a[1]
    return abs(math.atan2(ix * oy - iy * ox, ix * ox + iy * oy))


def z_order(points: np.ndarray) -> np.ndarray:
    """Indices of points along a Z-order (Morton) curve: consecutive ones are close in the plane.

    Blocks of rows in this order are compact patches of the map: a block's neighbours are mostly its own
    rows (cache-friendly), and every patch gets its share of a batch's new, uniformly spread samples, which
    carry most of the unchecked edges (blocks in index order would leave those all to the last block).
    """
    lo, span = points.min(axis=0), np.ptp(points, axis=0).max() or 1.0
    q = ((points - lo) / span * 65535).astype(np.uint64)
    return np.argsort(_spread_bits(q[:, 0]) | _spread_bits(q[:, 1]) << np.uint64(1), kind="stable")


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """The 16 low bits of x moved to the even bit positions (bit i -> bit 2i)."""
    for shift, mask in ((8, 0x00FF00FF), (4, 0x0F0F0F0F), (2, 0x33333333), (1, 0x55555555)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def neighbour_count(n: int, rewire_factor: float) -> int:
    """k-nearest RGG constant in 2-D: k = ceil(rf (e + e/d) log n) (Karaman and Frazzoli 2011; OMPL)."""
    return int(math.ceil(rewire_factor * (math.e + math.e / 2) * math.log(max(n, 2))))


def neighbour_radius(n: int, rewire_factor: float, area: float) -> float:
    """r-disc RGG radius in 2-D over the informed *water* area (OMPL uses the whole map's, too large here)."""
    return rewire_factor * 2.0 * math.sqrt(1.5) * math.sqrt(area / math.pi) * math.sqrt(math.log(max(n, 2)) / n)




class EdgeCosts:
    """True edge costs c(u, v) from the turn-free ones, adding the turn at u from u's parent p when the
    cost charges for turning (BIT*'s cost helper)."""

    def __init__(self, cost, traits: CostTraits):
        self.cost, self.traits = cost, traits
        self.turning, self.turn_rate = traits.turning, traits.turn_rate

    def edge(self, X: np.ndarray, p: int, u: int, v: int, base: float) -> float:
        """c(u, v) with u's parent p (-1: none), given its turn-free cost `base`."""
        if not self.turning or p < 0:
            return float(base)
        if self.turn_rate is not None:  # rate x angle in scalar arithmetic, not a vectorised call for one edge
            return float(base) + self.turn_rate * turn_angle(X[p], X[u], X[v])
        with np.errstate(invalid="ignore"):
            return float(self.cost.segment_costs(X[u : u + 1], X[v : v + 1], X[p : p + 1])[0])

    def children(self, X: np.ndarray, p: int, v: int, kids: list, base: np.ndarray):
        """Costs of the edges v -> kids with v's parent p (base: turn-free costs by state), or None when the
        cost charges no turning (the costs do not change)."""
        if not self.turning:
            return None
        if self.turn_rate is not None:  # base + rate x angle, as `edge` adds it
            return [base[c] + (self.turn_rate * turn_angle(X[p], X[v], X[c]) if p >= 0 else 0.0) for c in kids]
        with np.errstate(invalid="ignore"):
            here, before = np.repeat(X[v : v + 1], len(kids), 0), np.repeat(X[p : p + 1], len(kids), 0)
            return self.cost.segment_costs(here, X[kids], before)


def nearest(work, points: np.ndarray, k: int, radius: float, also=None) -> tuple[np.ndarray, np.ndarray]:
    """(distances, indices) of each point's k nearest others (within radius; itself in the first of k + 1
    columns) on `work` (a `BatchWork`), by `bitstar_knn` (what a k-d tree query answers, ties by index);
    `also` (a callable) runs beside the bucket grid's build."""
    points = np.ascontiguousarray(points, dtype=float)
    grid = work.share([lambda: bitstar_knn.build(points, bitstar_knn.PER_CELL)] + ([also] if also else []))[0]
    upper = float(radius) if np.isfinite(radius) else np.inf
    return work.map(lambda q: bitstar_knn.query_rows(grid, q, k + 1, upper), points, min_rows=EDGE_ROWS)


def neighbourhood(config, sampler, n: int, best: float) -> tuple[int, float]:
    """(k, radius) of a batch over n states: k-nearest (radius inf) or r-disc (at most `max_radius_neighbours`)."""
    if config.neighbours == "k":
        return min(neighbour_count(n, config.rewire_factor), n - 1), np.inf
    radius = neighbour_radius(n, config.rewire_factor, sampler.informed_area(best))
    return min(config.max_radius_neighbours, n - 1), radius


class TableOptions(NamedTuple):
    """How `NeighbourTables` leaves work to the search (see its docstring): collision results (`lazy`), prices
    (`pricing`, a `search_prices.kernel`), and the rows carried from the previous batch (`memo`, a `KnnMemo`)."""

    lazy: bool = False
    pricing: tuple | None = None
    memo: object = None


FILLED = TableOptions()  # every collision result and price made up front, the rows queried afresh


class NeighbourTables:
    """One batch's implicit graph: n x k neighbour tables over the batch's states, from one k-nearest query
    and one compiled pass (`batch_edges.edge_pass`) by blocks of rows on a `BatchWork`.

    knn[u, j]: u's j-th neighbour v (0 in an invalid slot); c_hat: the heuristic edge cost (inf: invalid);
    useful: the edge could still improve c_best; free: collision-free; c_plus_h: c^ + h^(v); base_cost: the
    turn-free true cost (the c_hat array itself when the lower bound is exact); h_hat (n,): lower bound to
    the goal. raw_idx, raw_dist: the k-nearest query's answer. The `options` (`TableOptions`): lazy (only for an
    exact lower bound): the collision
    results of useful edges are left `unchecked`, for the search to look up or check when it reads them;
    ids, cells, blocked and the cache are what it does that with. pricing (`search_prices.kernel`, for a cost
    that is priced): the prices are left to the compiled search, which makes each when it first needs it; the
    tables and the cache hold marks (how to price the edge) where they would hold the prices. memo (a
    `knn_memo.KnnMemo`, k-nearest only): the rows carried from the previous batch's (the same rows).
    """

    def __init__(self, tree, problem, config, sampler, cache, traits: CostTraits, best: float, work,
                 options: TableOptions = FILLED):
        self.tree, self.problem, self.cache, self.traits, self.best, self.work = (
            tree, problem, cache, traits, best, work)
        self.lazy = options.lazy and traits.exact
        self.pricing = None if traits.exact else options.pricing
        self.memo = options.memo if config.neighbours == "k" else None  # `KnnMemo`: rows carried between batches
        self.checked = 0  # edges collision-checked for these tables (new to the cache)
        self._neighbours(config, sampler)
        self._edge_tables()

    def _neighbours(self, config, sampler) -> None:
        X, n = self.tree.X, len(self.tree.X)
        k, radius = neighbourhood(config, sampler, n, self.best)
        if self.memo is not None:
            self.cache.flush()
            dist, idx = self.memo.rows(X, k + 1)
        else:
            dist, idx = nearest(self.work, X, k, radius, also=self.cache.flush)
        self.raw_dist, self.raw_idx = dist.reshape(n, -1), idx.reshape(n, -1).astype(np.int64, copy=False)

    def _edge_tables(self) -> None:
        """The tables from `edge_pass`, by blocks of rows, each block also pricing the edge costs it found
        missing."""
        tree, problem, work = self.tree, self.problem, self.work
        X, n, cost = tree.X, len(tree.X), problem.cost
        exact = self.traits.exact
        self.h_hat, g_hat = self._bounds(X)
        # A bound proportional to straight-line length (LengthCost's, EnergyCost's) comes from the lengths the
        # k-nearest query already measured: no pass over the ~10^5 edges.
        per_metre = getattr(cost, "lower_bound_per_metre", None)
        c_hat_in = self.raw_dist if per_metre is not None else self._lower_bounds(X)
        nb = Neighbours(self.raw_idx, self.raw_dist, c_hat_in, -1.0 if per_metre is None else float(per_metre))
        shape = self.raw_idx.shape
        out = Tables(np.empty(shape, np.int64), np.empty(shape), np.empty(shape, bool), np.empty(shape, bool),
                     np.empty(shape), np.empty((0, 0) if exact else shape),  # exact: the bound is the cost
                     np.empty(shape if self.lazy else (0, 0), bool))
        self.knn, self.c_hat, self.useful, self.free, self.c_plus_h, self.base_cost, self.unchecked = out
        padded = problem.grid.padded_south_up(problem.clearance)
        self.blocked = blocked = Blocked(padded.flat, padded.h, padded.w)
        self.ids = ids = tree.ids.astype(np.int64, copy=False)
        self.cells = problem.grid.to_cell_coords(X)
        states = States(g_hat, self.h_hat, ids, self.cells)
        cache = self.cache
        table = Cache(cache.keys, cache.values)
        order = []  # the Z-order of the rows, computed once if the work is split into blocks

        def block(lo: int, hi: int):
            if hi - lo == n:
                rows = np.arange(n)
            else:
                if not order:
                    order.append(z_order(X))
                rows = order[0][lo:hi]
            new_keys, new_free, jobs = edge_pass(rows, nb, states, blocked, table, self.best, not exact, out)
            return new_keys, new_free, *self._price(X, ids, jobs)

        assert not cache.pending, "the edge cache must be flushed before an edge pass reads it"
        parts = work.blocks(block, n, min_rows=EDGE_ROWS)
        new_keys, new_free, priced, columns, costs = (np.concatenate(p) for p in zip(*parts))
        cache.stage(new_keys, new_free, priced, columns, costs)  # read-only while blocks run; stored next batch
        self.checked = len(new_keys)
        if exact:
            self.base_cost = self.c_hat

    def _bounds(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(h^ to the goal, g^ from the start) of every state; for a bound proportional to length (one value per
        pair of points), the carried states' (`knn_memo`) are the previous batch's, so only the new ones are asked."""
        memo, cost, work, n = self.memo, self.problem.cost, self.work, len(X)
        per_metre = getattr(cost, "lower_bound_per_metre", None)
        known = memo is not None and per_metre is not None and memo.bounds is not None and memo.carried_from > 0
        m = memo.carried_from if known and len(memo.bounds[0]) == memo.carried_from else 0
        if m == n:
            h, g = memo.bounds
        else:
            h_new = work.map(cost.lower_bound, X[m:], np.repeat(X[1:2], n - m, 0))
            g_new = work.map(cost.lower_bound, np.repeat(X[0:1], n - m, 0), X[m:])
            h, g = (h_new, g_new) if m == 0 else (np.concatenate((memo.bounds[0], h_new)),
                                                  np.concatenate((memo.bounds[1], g_new)))
        if memo is not None:
            memo.bounds = (h, g)
        return h, g

    def _lower_bounds(self, X: np.ndarray) -> np.ndarray:
        """c^ of every neighbour edge through the cost's `lower_bound` (for costs not proportional to length)."""
        rows = np.repeat(np.arange(len(X)), self.raw_idx.shape[1])
        cols = np.minimum(self.raw_idx.ravel(), len(X) - 1)  # misses (index n) are invalid slots anyway
        return self.work.map(self.problem.cost.lower_bound, X[rows], X[cols]).reshape(self.raw_idx.shape)

    def _price(self, X: np.ndarray, ids: np.ndarray, jobs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Turn-free costs of the edges `edge_pass` found unpriced, written into base_cost; (keys, columns, costs)
        for the cache.

        A cost that prices both directions from one pass over the segment (`segment_costs_both`) gets all
        jobs in one call; its forward half is exactly `segment_costs`.
        """
        if len(jobs) == 0:
            return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
        u, j, v, jr, kind = jobs.T
        cost, pair = self.problem.cost, kind == BOTH
        both = getattr(cost, "segment_costs_both", None)
        with np.errstate(invalid="ignore"):
            if self.pricing is not None:  # left to the search: how to price each (a FORWARD job's, a BOTH job's)
                forward, backward = np.full(len(jobs), TAIL), np.full(len(jobs), HEAD)
            elif both is not None:
                forward, backward = both(X[u], X[v])
            else:
                forward, backward = cost.segment_costs(X[u], X[v]), np.full(len(jobs), np.nan)
                backward[pair] = cost.segment_costs(X[v[pair]], X[u[pair]])
        self.base_cost[u, j] = forward
        self.base_cost[v[pair], jr[pair]] = backward[pair]
        cache = self.cache
        keys = cache.key(ids[u], ids[v])
        columns = np.concatenate((cache.column(ids[u], ids[v]), cache.column(ids[v[pair]], ids[u[pair]])))
        return np.concatenate((keys, keys[pair])), columns, np.concatenate((forward, backward[pair]))


class LazyRows:
    """One batch's implicit graph with each state's row filled by the compiled search when it first expands the
    state (`bitstar_loop.fill_row`), as OMPL's BIT* finds a vertex's neighbours when it expands it; for a
    cost whose lower bound is exact and proportional to length (c^ = per_metre x distance), searched in one
    thread. A filled row equals `NeighbourTables`'s lazy row (k nearest from `bitstar_knn`, the useful test
    against the batch's starting c_best, collision results left to the search), so the search pops, connects
    and checks what it would on tables filled up front; rows of states it never expands are never computed.

    The arrays are `NeighbourTables`'s (knn, c_hat = base_cost, c_plus_h, free, unchecked, h_hat, raw_idx,
    raw_dist), valid on the rows where `rows` is True; g_hat, the bucket `grid`, `best`, `per_metre` and `upper`
    are what a row is filled from.
    """

    lazy = True
    checked = 0  # the search checks every edge it reads (`CompiledQueues.finish` returns them)

    def __init__(self, tree, problem, config, sampler, cache, traits: CostTraits, best: float):
        X, n, cost = tree.X, len(tree.X), problem.cost
        k, self.upper = neighbourhood(config, sampler, n, best)
        self.tree, self.problem, self.cache, self.traits, self.best = tree, problem, cache, traits, best
        self.per_metre = float(cost.lower_bound_per_metre)
        cache.flush()
        # LengthCost's bound is np.hypot of the difference: computed in the same pass (the same libm hypot, the
        # same floats); any other cost's bounds come from its own `lower_bound`, both in one call.
        length = isinstance(cost, LengthCost) and cost.lower_bound_is_exact
        # The (n, k) tables unfilled, made by NumPy in three blocks (an array made inside compiled code costs a
        # Python call of numba's to hand back, several times what `np.empty` costs).
        shape = (n, k + 1)
        self.knn, self.raw_idx = np.empty((2, *shape), np.int64)
        self.c_hat, self.c_plus_h, self.raw_dist = np.empty((3, *shape))
        self.free, self.unchecked = np.zeros((2, *shape), np.bool_)
        self.rows, self.cells, bounds = np.zeros(n, np.bool_), np.empty((n, 2)), np.empty(2 * n)
        a, b = np.empty((2, 0 if length else 2 * n, 2))
        self.links = np.empty((3, n), np.int64)  # the tree's child lists, for the search (`CompiledQueues`)
        self.grid = _row_inputs(X, tree.parent, float(problem.grid.resolution), length, self.cells, bounds, a, b,
                                self.links)
        self.base_cost = self.c_hat
        if not length:
            bounds = cost.lower_bound(a, b)  # to the goal, then from the start
        self.h_hat, self.g_hat = bounds[:n], bounds[n:]
        padded = problem.grid.padded_south_up(problem.clearance)
        self.blocked = Blocked(padded.flat, padded.h, padded.w)
        self.ids = tree.ids

    @property
    def useful(self) -> np.ndarray:
        """(n, k) the edge could still improve c_best (False on rows not filled)."""
        return self.rows[:, None] & (self.c_plus_h < np.inf)


def _row_inputs(X, parent, resolution: float, length: bool, cells, bounds, a, b, links) -> bitstar_knn.Buckets:
    """What `LazyRows`'s rows are filled from, in one compiled call (`_fill_inputs`) into arrays made here: the bucket
    grid (returned), the positions in cell units (`GridMap.to_cell_coords`: X / resolution) into `cells`, and h^ (to
    the goal) then g^ (from the start) into `bounds` as LengthCost gives them (`length`: hypot of b - a) or else
    the point pairs to ask the cost for them into a and b; and, in the same call, the tree's child lists from
    `parent` into `links` (`bitstar_tree.link_children`: first child, next and previous sibling)."""
    n = len(X)
    order, start = np.empty((2, 2 * n + 8), np.int64)  # a grid of about n / PER_CELL cells has fewer than 2 n + 8
    origin = np.empty(2)
    side, nx, ny, slack = _fill_inputs(X, parent, bitstar_knn.PER_CELL, resolution, length, cells, bounds, a, b,
                                       order, start, origin, *links)
    if nx == 0:  # more cells than `start` holds (not expected, see above): the grid made by `build`
        return bitstar_knn.build(X, bitstar_knn.PER_CELL)
    return bitstar_knn.Buckets(X, order[:n], start[: nx * ny + 1], origin, side, nx, ny, slack)


@njit(cache=True)
def _fill_inputs(X, parent, per_cell, resolution, length, cells, bounds, a, b, order, start, origin, first, nxt, prev):
    """`_row_inputs`'s compiled part; returns `bitstar_knn.build_into`'s (side, nx, ny, slack)."""
    link_children(parent, first, nxt, prev)
    n = len(X)
    for i in range(n):
        cells[i, 0], cells[i, 1] = X[i, 0] / resolution, X[i, 1] / resolution
        if length:
            bounds[i] = math.hypot(X[1, 0] - X[i, 0], X[1, 1] - X[i, 1])
            bounds[n + i] = math.hypot(X[i, 0] - X[0, 0], X[i, 1] - X[0, 1])
        else:
            a[i], b[i], a[n + i], b[n + i] = X[i], X[1], X[0], X[i]
    return bitstar_knn.build_into(X, per_cell, order, start, origin)


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache `_fill_inputs`, with exactly the argument
    types `LazyRows` passes."""
    X = np.array([[0.5, 0.5], [1.5, 0.5]])
    for length in (False, True):
        a, b = np.empty((2, 0 if length else 4, 2))
        _row_inputs(X, np.full(2, -1, np.int64), 1.0, length, np.empty((2, 2)), np.empty(4), a, b,
                    np.empty((3, 2), np.int64))


def rows_by_search(traits: CostTraits, cost) -> bool:
    """Whether a batch's rows can be filled by the search (`LazyRows`): an exact lower bound proportional to length."""
    return traits.exact and getattr(cost, "lower_bound_per_metre", None) is not None
