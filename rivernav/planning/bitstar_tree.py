"""BIT*'s states and the tree over them, and the best solution found so far.

`Tree` owns one row per state (index 0 the start, 1 the goal, then vertices and samples): position,
cost-to-come, parent, the tree edge's true and turn-free cost, a stable id, and whether it was expanded in an
earlier batch. It keeps the rows aligned when samples are added or pruned; the compiled search
(`bitstar_loop`) rewires vertices and propagates a cost change down a subtree in these arrays, with the children
as linked lists (`link_children`, `link`, `unlink`). A state is a vertex while its cost-to-come is finite, a
sample while it is inf.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit


class Tree:
    """The states of one BIT* search and the tree rooted at the start (state 0)."""

    def __init__(self, start, goal):
        self.X = np.array([start, goal], dtype=float)  # (n, 2) positions
        self.g = np.array([0.0, np.inf])  # cost-to-come in the tree (inf: a sample)
        self.parent = np.array([-1, -1], dtype=np.int64)  # parent index (-1: none)
        self.edge_cost = np.zeros(2)  # true cost of the tree edge parent -> state (turning at the parent included)
        self.edge_base = np.zeros(2)  # the same edge's cost without the turn (to re-cost it when the parent moves)
        self.ids = np.array([0, 1], dtype=np.int64)  # stable id of each state, for the cross-batch collision cache
        self.expanded_before = np.zeros(2, dtype=bool)  # expanded in an earlier batch (BIT*'s V_old)
        self.next_id = 2

    def __len__(self) -> int:
        return len(self.X)

    @property
    def children(self) -> list[set]:
        """The tree's children of each state, from `parent` (for inspection and tests)."""
        kids: list[set] = [set() for _ in range(len(self.parent))]
        for c in np.flatnonzero(self.parent >= 0).tolist():
            kids[self.parent[c]].add(c)
        return kids

    def in_tree(self) -> np.ndarray:
        """True for each state that is a vertex (reached by the tree)."""
        return np.isfinite(self.g)

    def add_samples(self, points: np.ndarray) -> None:
        """Append `points` as samples (not in the tree), with new stable ids."""
        points = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        m = len(points)
        size = len(self.X) + m
        # The new arrays are made here and filled by one compiled call: an array made inside compiled code costs a
        # Python call of numba's to hand back, several times what `np.empty` costs.
        grown = (np.empty((size, 2)), np.empty(size), np.empty(size, np.int64), np.empty(size), np.empty(size),
                 np.empty(size, np.int64), np.empty(size, np.bool_))
        _grow(self.X, self.g, self.parent, self.edge_cost, self.edge_base, self.ids, self.expanded_before, points,
              self.next_id, *grown)
        self.X, self.g, self.parent, self.edge_cost, self.edge_base, self.ids, self.expanded_before = grown
        self.next_id += m

    def mark_expanded(self, expanded: np.ndarray) -> None:
        """Vertices expanded in the batch that just ended belong to V_old from now on."""
        self.expanded_before |= expanded & np.isfinite(self.g)

    def prune(self, keep_state: np.ndarray, keep_vertex: np.ndarray) -> None:
        """Keep only the states in keep_state; vertices outside keep_vertex, or whose chain of parents leaves
        it, become samples. The start stays the root."""
        keep_vertex = connected_to_root(self.parent, keep_vertex)
        order = np.flatnonzero(keep_state)
        remap = np.full(len(self.X), -1)
        remap[order] = np.arange(len(order))
        self.X, self.ids = self.X[order], self.ids[order]
        vertex = keep_vertex[order]
        self.g = np.where(vertex, self.g[order], np.inf)
        self.parent = np.where(vertex, remap[np.maximum(self.parent[order], 0)], -1)
        self.parent[0] = -1
        self.edge_cost = np.where(vertex, self.edge_cost[order], 0.0)
        self.edge_base = np.where(vertex, self.edge_base[order], 0.0)
        self.expanded_before = self.expanded_before[order] & vertex

    def path_to(self, v: int) -> np.ndarray:
        """Positions from the start to v along the tree (a copy)."""
        return extract_path(self.X, self.parent, v)

    def edges(self) -> np.ndarray:
        """(E, 2, 2) parent -> child segments of the tree."""
        child = np.flatnonzero(np.isfinite(self.g) & (self.parent >= 0))
        return np.stack((self.X[self.parent[child]], self.X[child]), axis=1)


@njit(cache=True)
def _grow(X, g, parent, edge_cost, edge_base, ids, expanded, points, next_id, X2, g2, parent2, cost2, base2, ids2,
          expanded2):
    """Fill the tree's arrays grown by len(points) rows (X2, ...): the old rows, then `points` as samples (ids from
    next_id), in one compiled call."""
    n, m = len(X), len(points)
    X2[:n], g2[:n], parent2[:n], cost2[:n], base2[:n], ids2[:n], expanded2[:n] = (
        X, g, parent, edge_cost, edge_base, ids, expanded)
    X2[n:], g2[n:], parent2[n:], cost2[n:], base2[n:], expanded2[n:] = points, np.inf, -1, 0.0, 0.0, False
    for i in range(m):
        ids2[n + i] = next_id + i


@njit(nogil=True, cache=True)
def link_children(parent, first, nxt, prev):
    """Fill (first child, next sibling, previous sibling) per state (-1: none) from `parent`."""
    first[:], nxt[:], prev[:] = -1, -1, -1
    for v in range(len(parent)):
        p = parent[v]
        if p >= 0:
            link(first, nxt, prev, p, v)


@njit(nogil=True, cache=True, inline="always")
def link(first, nxt, prev, p, v):
    """Make v the first child of p in the child lists."""
    head = first[p]
    nxt[v], prev[v] = head, -1
    if head >= 0:
        prev[head] = v
    first[p] = v


@njit(nogil=True, cache=True, inline="always")
def unlink(first, nxt, prev, p, v):
    """Take v out of p's child list."""
    if prev[v] >= 0:
        nxt[prev[v]] = nxt[v]
    else:
        first[p] = nxt[v]
    if nxt[v] >= 0:
        prev[nxt[v]] = prev[v]
    nxt[v], prev[v] = -1, -1



def extract_path(X: np.ndarray, parent: np.ndarray, v: int) -> np.ndarray:
    """Positions X from the root to v following `parent` (-1: the root), a copy."""
    return _path(X, np.asarray(parent, dtype=np.int64), v)


@njit(cache=True)
def _path(X, parent, v):
    m, u = 1, v
    while parent[u] >= 0:
        u, m = parent[u], m + 1
    out = np.empty((m, 2))
    for i in range(m - 1, -1, -1):
        out[i] = X[v]
        v = parent[v]
    return out


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the tree's loops, with exactly the
    argument types `Tree` passes."""
    tree = Tree((0.5, 0.5), (1.5, 0.5))
    tree.add_samples(np.zeros((1, 2)))
    tree.path_to(1)


def connected_to_root(parent: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """keep, minus every vertex whose chain of parents back to the root (index 0) leaves `keep`."""
    ok = keep.copy()
    while True:
        has_parent = parent >= 0
        nxt = ok & (~has_parent | ok[np.maximum(parent, 0)])
        nxt[0] = keep[0]
        if np.array_equal(nxt, ok):
            return ok
        ok = nxt


@dataclass
class Incumbent:
    """The best solution so far: c_best, its path, and the history of its improvements."""

    cost: float = np.inf
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    settled: bool = True  # cost is cost.path_cost(path), not yet only the tree's g(goal)
    time_to_first: float = np.inf
    history: list = field(default_factory=list)  # (seconds, cost) at each improvement
