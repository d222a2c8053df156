"""The reference optimum for length: the shortest collision-free path, from a visibility graph.

Under the map's rule the blocked region (land plus clearance) is a union of grid cells, so the
shortest path between two points is a polyline that bends only at convex corners of that region
(the classic visibility-graph result). A convex corner is a grid vertex where exactly one of the
four cells around it is blocked. A path may not touch a blocked cell, so each corner is moved
`CORNER_OFFSET` cells diagonally into its free side; the path found is feasible and its length is
within ~1e-6 cells per bend of the infimum, exact for any "within 1 %" comparison.

Work, vectorised: (1) keep only pairs of corners whose joining line is tangent at both ends (a
shortest path never bends at a corner it could cut), (2) reject most remaining pairs with a cheap
test at a few sampled points, (3) check the survivors exactly with `grid.segments_free`, (4) run
scipy's Dijkstra over corners plus start and goal. The answer ignores `problem.cost`: it is the
length optimum, the yardstick for every planner's path length.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from rivernav.errors import RivernavError
from rivernav.maps import GridMap
from rivernav.planning.base import PlanningProblem

# How far (cells) each corner moves into its free cell. Our choice: far above raster.CORNER_EPS
# (1e-9 cells, where a segment starts to count as touching the corner) and far below any length
# difference we report.
CORNER_OFFSET = 1e-6
# Points per candidate segment in the cheap sampled rejection before the exact check.
REJECTION_SAMPLES = 8
# Candidate pairs per vectorised batch: bounds memory (a few tens of MB) on large maps.
PAIR_BATCH = 200_000


def convex_corners(grid: GridMap, clearance: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Corner points (K, 2) in metres, offset into free water, and the (K, 2) sign of each one's blocked cell."""
    blocked = np.pad(grid.blocked(clearance), 1, constant_values=True).astype(np.int8)
    quads = {(-1, 1): blocked[:-1, :-1], (1, 1): blocked[:-1, 1:], (-1, -1): blocked[1:, :-1], (1, -1): blocked[1:, 1:]}
    count = sum(quads.values())
    i, j = np.nonzero(count == 1)  # vertex at x = j, top edge of row i: y = H - i (cells)
    side = np.zeros((len(i), 2))
    for (qx, qy), q in quads.items():
        hit = q[i, j] == 1
        side[hit] = (qx, qy)
    vertex = np.column_stack((j, grid.shape[0] - i)).astype(float)
    return (vertex - CORNER_OFFSET * side) * grid.resolution, side


def _tangent(direction: np.ndarray, side: np.ndarray) -> np.ndarray:
    """The line along `direction` through a corner leaves its blocked cell on one side (touching allowed)."""
    return direction[:, 0] * direction[:, 1] * side[:, 0] * side[:, 1] <= 0


def _visible(grid: GridMap, a: np.ndarray, b: np.ndarray, clearance: float) -> np.ndarray:
    """Exact visibility for many segments: a cheap sampled rejection first, then `segments_free`."""
    ok = np.ones(len(a), dtype=bool)
    for t in (np.arange(REJECTION_SAMPLES) + 0.5) / REJECTION_SAMPLES:
        ok[ok] = grid.is_free(a[ok] + t * (b[ok] - a[ok]), clearance)
    ok[ok] = grid.segments_free(a[ok], b[ok], clearance)
    return ok


def _corner_edges(grid: GridMap, pts: np.ndarray, side: np.ndarray, clearance: float):
    """Visible, doubly tangent corner pairs (i < j) and their lengths."""
    k = len(pts)
    rows, cols = np.triu_indices(k, 1)
    keep_i, keep_j = [np.empty(0, dtype=np.int64)], [np.empty(0, dtype=np.int64)]  # k < 2: no pairs at all
    for lo in range(0, len(rows), PAIR_BATCH):
        i, j = rows[lo : lo + PAIR_BATCH], cols[lo : lo + PAIR_BATCH]
        d = pts[j] - pts[i]
        cand = _tangent(d, side[i]) & _tangent(d, side[j])
        i, j = i[cand], j[cand]
        vis = _visible(grid, pts[i], pts[j], clearance)
        keep_i.append(i[vis])
        keep_j.append(j[vis])
    i, j = np.concatenate(keep_i), np.concatenate(keep_j)
    return i, j, np.hypot(*(pts[j] - pts[i]).T)


def _end_edges(grid: GridMap, point: np.ndarray, pts: np.ndarray, side: np.ndarray, clearance: float):
    """Corners visible from an end point (start or goal) along a line tangent at the corner."""
    d = pts - point
    cand = np.flatnonzero(_tangent(d, side))
    vis = _visible(grid, np.repeat(point[None], len(cand), axis=0), pts[cand], clearance)
    idx = cand[vis]
    return idx, np.hypot(*(pts[idx] - point).T)


def reference_optimum(problem: PlanningProblem) -> tuple[float, np.ndarray]:
    """(length in metres, path (N, 2)) of the shortest collision-free path at the problem's clearance.

    (inf, empty path) when the goal cannot be reached; (0, [start]) when start equals goal.
    """
    grid, clearance = problem.grid, problem.clearance
    start, goal = np.asarray(problem.start, float), np.asarray(problem.goal, float)
    if problem.trivial:
        return 0.0, start[None].copy()
    if not problem.reachable:
        return np.inf, np.empty((0, 2))
    if grid.segments_free(start[None], goal[None], clearance)[0]:
        return float(np.hypot(*(goal - start))), np.vstack((start, goal))
    pts, side = convex_corners(grid, clearance)
    k = len(pts)
    s_node, g_node = k, k + 1
    i, j, w = _corner_edges(grid, pts, side, clearance)
    si, sw = _end_edges(grid, start, pts, side, clearance)
    gi, gw = _end_edges(grid, goal, pts, side, clearance)
    src = np.concatenate((i, np.full(len(si), s_node), np.full(len(gi), g_node)))
    dst = np.concatenate((j, si, gi))
    weight = np.concatenate((w, sw, gw))
    graph = coo_matrix((weight, (src, dst)), shape=(k + 2, k + 2)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=s_node, return_predecessors=True)
    if not np.isfinite(dist[g_node]):
        # Connected water but no corner path: only possible if the map rule and the corner model disagree.
        raise RivernavError("reference_optimum found no visibility path in connected water; please report this map")
    nodes = [g_node]
    while nodes[-1] != s_node:
        nodes.append(int(pred[nodes[-1]]))
    all_pts = np.vstack((pts, start, goal))
    path = all_pts[nodes[::-1]]
    return float(dist[g_node]), path
