"""The reference optimum equals the analytic answer on hand-made maps, and its pruning loses nothing."""

from __future__ import annotations

import numpy as np
import pytest
from baseline_helpers import path_is_free, random_grid
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from rivernav.maps import GridMap
from rivernav.planning.astar import AStar
from rivernav.planning.base import PlanningProblem
from rivernav.planning.reference import convex_corners, reference_optimum


def island_map(size=40, lo=15, hi=25) -> GridMap:
    """A square island of cells lo..hi-1 in a size x size lake at 1 m: it spans [lo, hi] in x and y."""
    occ = np.zeros((size, size), bool)
    occ[size - hi : size - lo, lo:hi] = True
    return GridMap(occ, 1.0, name="island")


def test_empty_map_gives_the_straight_line():
    grid = GridMap(np.zeros((30, 30), bool), 5.0)
    problem = PlanningProblem(grid, (7.0, 12.0), (141.0, 99.0))
    length, path = reference_optimum(problem)
    assert length == pytest.approx(np.hypot(134.0, 87.0), rel=1e-12)
    assert np.array_equal(path, [[7.0, 12.0], [141.0, 99.0]])


def test_square_island_goes_round_two_corners():
    problem = PlanningProblem(island_map(), (5.0, 20.0), (35.0, 20.0))
    length, path = reference_optimum(problem)
    # over the top (or bottom) corners (15, 25) and (25, 25): two slanted legs and the island's side
    assert length == pytest.approx(2 * np.hypot(10.0, 5.0) + 10.0, abs=1e-4)
    assert len(path) == 4 and path_is_free(problem.grid, path, 0.0)


def test_square_island_with_clearance_one_cell():
    # clearance 1 m blocks the island's 4-neighbours (distance 1) but not its diagonal ones (sqrt 2):
    # the inflated island is a 12 x 12 square with its corner cells missing, so the path bends at
    # (15, 26) and (25, 26).
    problem = PlanningProblem(island_map(), (5.0, 20.0), (35.0, 20.0), clearance=1.0)
    length, path = reference_optimum(problem)
    assert length == pytest.approx(2 * np.hypot(10.0, 6.0) + 10.0, abs=1e-4)
    assert path_is_free(problem.grid, path, 1.0)


def test_unreachable_and_trivial():
    occ = np.zeros((10, 10), bool)
    occ[:, 5] = True
    grid = GridMap(occ, 1.0)
    assert reference_optimum(PlanningProblem(grid, (1.5, 1.5), (8.5, 1.5)))[0] == np.inf
    length, path = reference_optimum(PlanningProblem(grid, (1.5, 1.5), (1.5, 1.5)))
    assert length == 0.0 and path.shape == (1, 2)


def brute_force_length(problem: PlanningProblem) -> float:
    """Visibility graph over every convex corner and both ends with every pair checked (no pruning)."""
    pts, _ = convex_corners(problem.grid, problem.clearance)
    nodes = np.vstack((pts, problem.start, problem.goal))
    i, j = np.triu_indices(len(nodes), 1)
    ok = problem.grid.segments_free(nodes[i], nodes[j], problem.clearance)
    w = np.hypot(*(nodes[j[ok]] - nodes[i[ok]]).T)
    graph = coo_matrix((w, (i[ok], j[ok])), shape=(len(nodes),) * 2).tocsr()
    return float(dijkstra(graph, directed=False, indices=len(nodes) - 2)[len(nodes) - 1])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), land=st.floats(0.05, 0.4), clear=st.sampled_from([0.0, 10.0]))
def test_matches_unpruned_visibility_graph_and_bounds_astar(seed, land, clear):
    rng = np.random.default_rng(seed)
    grid = random_grid(rng, 12, land)
    if (~grid.blocked(clear)).sum() < 2:
        return
    start, goal = grid.sample_free(2, rng, clear)
    problem = PlanningProblem(grid, tuple(start), tuple(goal), clearance=clear)
    length, path = reference_optimum(problem)
    if not problem.reachable:
        assert length == np.inf
        return
    assert length == pytest.approx(brute_force_length(problem), rel=1e-9)
    assert length == pytest.approx(np.hypot(*np.diff(path, axis=0).T).sum(), rel=1e-12)
    assert path_is_free(grid, path, clear)
    assert np.hypot(*(goal - start)) <= length * (1 + 1e-12)
    assert length <= AStar().plan(problem).length * (1 + 1e-9)  # any feasible path is at least as long
