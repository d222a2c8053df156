"""One BIT* batch: the neighbourhoods, heuristic costs and collision results precomputed for the batch's
fixed set of states, and the vertex and edge queues that search it (see `bitstar.py` for the algorithm).
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from rivernav.energy import LengthCost

# Rows of heavy batch work (an energy edge cost integrates ~20 current samples, a collision check walks
# ~20 cells, a k-NN query visits ~40 neighbours) worth a parallel chunk of their own: ~0.3-1 ms of GIL-free
# work against ~0.1 ms to hand a chunk to a worker. Our choice, from those figures.
HEAVY_ROWS = 512


class EdgeCache:
    """Values (collision results, edge costs) of edges already computed, keyed by their end states' stable ids."""

    def __init__(self, dtype=bool, directed: bool = False):
        self.keys = np.empty(0, dtype=np.int64)
        self.free = np.empty(0, dtype=dtype)
        self.directed = directed

    def key(self, ids_a: np.ndarray, ids_b: np.ndarray) -> np.ndarray:
        if not self.directed:
            ids_a, ids_b = np.minimum(ids_a, ids_b), np.maximum(ids_a, ids_b)
        return ids_a.astype(np.int64) << 31 | ids_b.astype(np.int64)

    def lookup(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(known, free) for each key; `free` is meaningful only where known."""
        known, free = np.zeros(len(keys), bool), np.zeros(len(keys), self.free.dtype)
        if len(self.keys) == 0 or len(keys) == 0:
            return known, free
        order = np.argsort(keys)  # sorted needles make searchsorted several times faster
        pos = np.minimum(np.searchsorted(self.keys, keys[order]), len(self.keys) - 1)
        known[order] = self.keys[pos] == keys[order]
        free[order] = self.free[pos]
        return known, np.where(known, free, 0).astype(self.free.dtype)

    def add(self, keys: np.ndarray, free: np.ndarray) -> None:
        """Merge new (unseen) keys into the sorted store: sort only the new ones, O(n) insert for the rest."""
        order = np.argsort(keys, kind="stable")
        keys, free = keys[order], np.asarray(free, dtype=self.free.dtype)[order]
        at = np.searchsorted(self.keys, keys)
        self.keys, self.free = np.insert(self.keys, at, keys), np.insert(self.free, at, free)


def cost_traits(cost, probe_points: np.ndarray) -> tuple[bool, bool, float | None]:
    """(lower bound is the true cost, cost charges for turning, turning cost per radian if it is exactly linear).

    Probed once, through the protocol only: turning = segment_costs(a, b, prev) - segment_costs(a, b)
    at four angles and two places. When it is rate x angle everywhere probed (as for `EnergyCost`), BIT*
    adds the turn in scalar arithmetic at pop time instead of an ~1 ms vectorised call for one edge.
    """
    plain_length = type(cost) is LengthCost  # a subclass may override segment_costs
    exact = plain_length or bool(getattr(cost, "lower_bound_is_exact", False))
    if plain_length:
        return exact, False, None
    angles = np.array([np.pi / 6, np.pi / 2, 5 * np.pi / 6, np.pi])
    a = np.repeat(probe_points[:2], len(angles), axis=0)
    out = np.column_stack((np.cos(angles), np.sin(angles)))
    # 1 m legs: short enough to stay in the water around the start and goal, long enough that the heading
    # of a leg is exact to ~1e-12 rad at map coordinates of ~1e4 m (1 mm legs gave a rate off by ~1e-9).
    out = np.tile(out, (2, 1)) * 1.0
    b, prev = a + out, a - np.tile([[1.0, 0.0]], (len(a), 1))
    with np.errstate(all="ignore"):
        turn = cost.segment_costs(a, b, prev) - cost.segment_costs(a, b)
    if np.allclose(turn, 0.0, atol=1e-12):
        return exact, False, None
    rate = turn / np.tile(angles, 2)
    linear = np.isfinite(rate).all() and np.allclose(rate, rate[0], rtol=1e-6)
    return exact, True, float(rate[0]) if linear else None


def turn_angle(prev, a, b) -> float:
    """Heading change in radians at a between prev -> a and a -> b (scalar arithmetic, for one edge)."""
    ix, iy = a[0] - prev[0], a[1] - prev[1]
    ox, oy = b[0] - a[0], b[1] - a[1]
    return abs(math.atan2(ix * oy - iy * ox, ix * ox + iy * oy))


def neighbour_count(n: int, rewire_factor: float) -> int:
    """k-nearest RGG constant in 2-D: k = ceil(rf (e + e/d) log n) (Karaman and Frazzoli 2011; OMPL)."""
    return int(math.ceil(rewire_factor * (math.e + math.e / 2) * math.log(max(n, 2))))


def neighbour_radius(n: int, rewire_factor: float, area: float) -> float:
    """r-disc RGG radius in 2-D over the informed *water* area (OMPL uses the whole map's, too large here)."""
    return rewire_factor * 2.0 * math.sqrt(1.5) * math.sqrt(area / math.pi) * math.sqrt(math.log(max(n, 2)) / n)


class _Batch:
    """Precomputed neighbour tables (n x k) and the two queues of one BIT* batch."""

    def __init__(self, planner, search):
        self.planner, self.search = planner, search
        self.c_best_at_start = search.best_cost
        n = len(search.X)
        self.expanded = np.zeros(n, dtype=bool)
        self.vq: list = []
        self.eq: list = []
        self.popped = 0
        self.queue_peak = 0
        self.first_queue = np.empty((0, 2, 2))
        self.new_samples = np.empty((0, 2))
        self.record = planner.observer is not None
        self.children: list[set] = [set() for _ in range(n)]
        for c in np.flatnonzero(search.parent >= 0):
            self.children[search.parent[c]].add(int(c))

    @classmethod
    def build(cls, planner, search) -> _Batch:
        batch = cls(planner, search)
        batch._neighbours()
        batch._edge_tables()
        return batch

    # ----- precomputation: one vectorised pass over the batch's states ---------------------------------
    def _neighbours(self) -> None:
        search, cfg = self.search, self.planner.config
        X, n = search.X, len(search.X)
        if cfg.neighbours == "k":
            k, radius = min(neighbour_count(n, cfg.rewire_factor), n - 1), np.inf
        else:
            k = min(cfg.max_radius_neighbours, n - 1)
            radius = neighbour_radius(n, cfg.rewire_factor, search.sampler.informed_area(search.best_cost))
        dist, idx = self.planner._knn(X, k, radius)
        dist, idx = dist.reshape(n, -1), idx.reshape(n, -1)
        rows = np.arange(n)[:, None]
        valid = (idx < n) & (idx != rows) & (idx != 0)  # no edge back into the start
        valid[1] = False  # the goal ends paths; edges out of it cannot help a solution
        self.knn = np.where(valid, idx, 0)
        self.valid = valid
        self._dist = dist

    def _edge_tables(self) -> None:
        search, planner = self.search, self.planner
        problem, X, n = search.problem, search.X, len(search.X)
        cost = problem.cost
        exact, self.turning, self.turn_rate = cost_traits(cost, X[:2])
        goal = np.repeat(X[1:2], n, 0)
        self.h_hat = planner._map(cost.lower_bound, X, goal)
        g_hat = planner._map(cost.lower_bound, np.repeat(X[0:1], n, 0), X)
        u_idx, j_idx = np.nonzero(self.valid)
        v_idx = self.knn[u_idx, j_idx]
        # A bound proportional to straight-line length (LengthCost's, EnergyCost's) comes from the lengths the
        # k-d tree already measured: no pass over the ~10^5 edges.
        per_metre = 1.0 if type(cost) is LengthCost else getattr(cost, "lower_bound_per_metre", None)
        if per_metre is not None:
            c_hat_flat = per_metre * self._dist[u_idx, j_idx]
        else:
            c_hat_flat = planner._map(cost.lower_bound, X[u_idx], X[v_idx])
        self.c_hat = np.full(self.knn.shape, np.inf)
        self.c_hat[u_idx, j_idx] = c_hat_flat
        # Edges that could still improve the solution: g(u) >= g^(u), so others never pass the first test.
        useful = g_hat[u_idx] + c_hat_flat + self.h_hat[v_idx] < search.best_cost
        u_idx, j_idx, v_idx = u_idx[useful], j_idx[useful], v_idx[useful]
        self.useful = np.zeros(self.knn.shape, dtype=bool)
        self.useful[u_idx, j_idx] = True
        self.free = np.zeros(self.knn.shape, dtype=bool)
        self.free[u_idx, j_idx] = self._collision_free(X, u_idx, v_idx)
        # c^(u, v) + h^(v) per useful edge (inf elsewhere): expansion adds g(u) and compares with c_best.
        self.c_plus_h = np.full(self.knn.shape, np.inf)
        self.c_plus_h[u_idx, j_idx] = c_hat_flat[useful] + self.h_hat[v_idx]
        if exact:
            self.base_cost = self.c_hat
        else:
            # Only edges that are collision-free need a true cost: the expensive part for an energy cost.
            self.base_cost = np.full(self.knn.shape, np.inf)
            free = self.free[u_idx, j_idx]
            self.base_cost[u_idx[free], j_idx[free]] = self._base_costs(X, u_idx[free], v_idx[free])

    def _base_costs(self, X: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """True cost of each edge u[i] -> v[i] without turning, computed once per directed edge, in one batch."""
        search, cost = self.search, self.search.problem.cost
        keys = search.cost_cache.key(search.ids[u], search.ids[v])
        known, value = self.planner._map(search.cost_cache.lookup, keys)  # sorts and searches: GIL-free, by rows
        todo = np.flatnonzero(~known)
        if len(todo) == 0:
            return value
        ids, cache, run = search.ids, search.cost_cache, self.planner._map
        # Most edges to cost come with their reverse (k-nearest neighbourhoods overlap). A cost that prices
        # both directions from one pass over the segment (EnergyCost.segment_costs_both: about the price of
        # one direction, measured) gets each such pair once, from its lower-id end.
        both = getattr(cost, "segment_costs_both", None)
        paired = np.zeros(len(todo), bool)
        if both is not None:
            paired = np.isin(cache.key(ids[v[todo]], ids[u[todo]]), keys[todo])
        pairs, singles = todo[paired & (ids[u[todo]] < ids[v[todo]])], todo[~paired]
        with np.errstate(invalid="ignore"):
            fresh_keys = [keys[singles]]
            fresh = [run(cost.segment_costs, X[u[singles]], X[v[singles]], min_rows=HEAVY_ROWS)]
            if len(pairs):
                forward, backward = run(both, X[u[pairs]], X[v[pairs]], min_rows=HEAVY_ROWS)
                fresh_keys += [keys[pairs], cache.key(ids[v[pairs]], ids[u[pairs]])]
                fresh += [forward, backward]
        cache.add(np.concatenate(fresh_keys), np.concatenate(fresh))
        value[todo] = run(cache.lookup, keys[todo])[1]
        return value

    def _collision_free(self, X: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Collision result of each edge u[i] -> v[i], checking each unseen undirected edge once, in one batch."""
        search = self.search
        keys = search.cache.key(search.ids[u], search.ids[v])
        known, free = self.planner._map(search.cache.lookup, keys)
        new_keys, first, inverse = np.unique(keys[~known], return_index=True, return_inverse=True)
        if len(new_keys):
            todo = np.flatnonzero(~known)[first]
            grid, clearance = search.problem.grid, search.problem.clearance
            check = lambda a, b: grid.segments_free(a, b, clearance)  # noqa: E731
            result = self.planner._map(check, X[u[todo]], X[v[todo]], min_rows=HEAVY_ROWS)
            search.edges_checked += len(new_keys)
            search.cache.add(new_keys, result)
            free[~known] = result[inverse.ravel()]
        return free

    # ----- the queues ------------------------------------------------------------------------------------
    def push_vertex(self, v: int) -> None:
        """(Re)queue a vertex whose cost-to-come is new, so it is expanded (again) with its current cost."""
        g = self.search.g[v]
        key = g + self.h_hat[v]
        if key < self.search.best_cost:
            heapq.heappush(self.vq, (key, g, v))
            self.expanded[v] = False

    def expand(self, v: int) -> None:
        """Queue v's outgoing edges that could help: to samples, and (if v is new) rewiring edges to vertices."""
        search = self.search
        self.expanded[v] = True
        gv = search.g[v]
        f = gv + self.c_plus_h[v]
        ok = f < search.best_cost
        if not ok.any():
            return
        nb = self.knn[v]
        g_nb = search.g[nb]
        if search.expanded_before[v]:
            ok &= g_nb == np.inf
        else:
            c_hat = self.c_hat[v]
            ok &= (g_nb == np.inf) | ((gv + c_hat < g_nb) & (search.parent[nb] != v) & (nb != search.parent[v]))
        c_hat = self.c_hat[v]
        eq = self.eq
        for j in ok.nonzero()[0].tolist():
            heapq.heappush(eq, (f[j], gv + c_hat[j], gv, v, j))
        if len(eq) > self.queue_peak:
            self.queue_peak = len(eq)

    def next_edge(self) -> tuple[int, int] | None:
        """The best queued edge (u, column of v in u's neighbour row), or None when the batch is done.

        Vertices are expanded while their key is no worse than the best edge's (the 2015 paper's rule);
        entries queued under an old cost-to-come are stale and skipped.
        """
        g, vq, eq, expanded = self.search.g, self.vq, self.eq, self.expanded
        while True:
            while vq and (not eq or vq[0][0] <= eq[0][0]):
                key, gv, v = heapq.heappop(vq)
                if gv != g[v] or expanded[v]:
                    continue
                if key >= self.search.best_cost:
                    vq.clear()
                    break
                self.expand(v)
            if not eq:
                return None
            key, _, gu, u, j = heapq.heappop(eq)
            if gu != g[u]:
                continue
            if key >= self.search.best_cost:
                eq.clear()
                vq.clear()
                return None
            if self.record and self.popped == 0:
                self._record_queue()
            self.popped += 1
            return u, j

    def true_cost(self, u: int, j: int) -> float:
        """c(u, v), with the turn at u from its current parent when the cost charges for turning."""
        search = self.search
        p = search.parent[u]
        if not self.turning or p < 0:
            return float(self.base_cost[u, j])
        X = search.X
        v = self.knn[u, j]
        if self.turn_rate is not None:
            return float(self.base_cost[u, j]) + self.turn_rate * turn_angle(X[p], X[u], X[v])
        with np.errstate(invalid="ignore"):
            return float(search.problem.cost.segment_costs(X[u : u + 1], X[v : v + 1], X[p : p + 1])[0])

    def propagate(self, v: int) -> None:
        """v was rewired: re-cost the edges to its children (turning at v) and pass the change down the subtree."""
        search = self.search
        g, X, parent = search.g, search.X, search.parent
        kids = sorted(self.children[v])
        p = parent[v]
        if kids and self.turning and self.turn_rate is not None:  # base + rate x angle, as `true_cost` adds it
            for c in kids:
                turn = self.turn_rate * turn_angle(X[p], X[v], X[c]) if p >= 0 else 0.0
                search.edge_cost[c] = search.edge_base[c] + turn
        elif kids and self.turning:
            with np.errstate(invalid="ignore"):
                here, before = np.repeat(X[v : v + 1], len(kids), 0), np.repeat(X[p : p + 1], len(kids), 0)
                search.edge_cost[kids] = search.problem.cost.segment_costs(here, X[kids], before)
        frontier = [v]
        while frontier:
            nxt = []
            for p in frontier:
                kids = list(self.children[p])
                if not kids:
                    continue
                g[kids] = g[p] + search.edge_cost[kids]
                for c in kids:
                    self.push_vertex(c)
                nxt.extend(kids)
            frontier = nxt

    def _record_queue(self) -> None:
        best = heapq.nsmallest(500, self.eq)
        X = self.search.X
        self.first_queue = np.array([[X[u], X[self.knn[u, j]]] for _, _, _, u, j in best]).reshape(-1, 2, 2)

