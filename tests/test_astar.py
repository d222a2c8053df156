"""Grid A*: exact on its graph (against networkx over an independently built graph), collision-free,
smoothing never raises the cost, clear answers on unreachable, trivial and bad input."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from baseline_helpers import HeadingCost, path_is_free, random_grid
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav.energy import LengthCost
from rivernav.errors import RivernavError
from rivernav.maps import GridMap, load_map
from rivernav.planning.astar import AStar
from rivernav.planning.base import PlanningProblem, Status
from rivernav.planning.smoothing import shortcut_path


def reference_graph(grid: GridMap, clearance: float, cost) -> nx.DiGraph:
    """8-connected graph over free cells, each edge kept iff `segments_free` says its centre segment is free."""
    free = ~grid.blocked(clearance)
    g = nx.DiGraph()
    cells = [tuple(rc) for rc in np.argwhere(free)]
    for r, c in cells:
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr or dc) and 0 <= r + dr < free.shape[0] and 0 <= c + dc < free.shape[1]:
                    a, b = grid.cell_to_world([(r, c), (r + dr, c + dc)])
                    if grid.segments_free(a[None], b[None], clearance)[0]:
                        w = float(cost.segment_costs(a[None], b[None])[0])
                        if np.isfinite(w):
                            g.add_edge((r, c), (r + dr, c + dc), weight=w)
    return g


def centre_problem(grid, rng, clearance, cost):
    """A problem whose start and goal are cell centres of free cells, or None if there are none."""
    free = np.argwhere(~grid.blocked(clearance))
    if len(free) < 2:
        return None
    s, g = free[rng.choice(len(free), 2, replace=False)]
    start, goal = grid.cell_to_world([s, g])
    return PlanningProblem(grid, tuple(start), tuple(goal), cost=cost, clearance=clearance), tuple(s), tuple(g)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), land=st.floats(0.0, 0.45), clear=st.sampled_from([0.0, 10.0]),
       toy=st.booleans(), search=st.sampled_from(["dijkstra", "astar"]))
def test_raw_path_is_optimal_on_the_grid_graph(seed, land, clear, toy, search):
    rng = np.random.default_rng(seed)
    grid = random_grid(rng, 10, land)
    cost = HeadingCost(turn=0.0) if toy else LengthCost()
    made = centre_problem(grid, rng, clear, cost)
    if made is None:
        return
    problem, s, g = made
    result = AStar(search=search, smooth=False).plan(problem, budget=5.0)
    graph = reference_graph(grid, clear, cost)
    try:
        expected = nx.dijkstra_path_length(graph, s, g)
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        assert result.status is Status.UNREACHABLE and len(result.path) == 0
        return
    assert result.status is Status.SOLVED
    assert result.cost == pytest.approx(expected, rel=1e-9)
    assert result.cost == pytest.approx(cost.path_cost(result.path), rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), land=st.floats(0.0, 0.4), clear=st.sampled_from([0.0, 10.0]),
       turn=st.floats(0.0, 20.0))
def test_smoothing_never_raises_cost_and_stays_free(seed, land, clear, turn):
    rng = np.random.default_rng(seed)
    grid = random_grid(rng, 14, land)
    cost = HeadingCost(turn=turn)
    free = grid.blocked(clear)
    if (~free).sum() < 2:
        return
    start, goal = grid.sample_free(2, rng, clear)
    problem = PlanningProblem(grid, tuple(start), tuple(goal), cost=cost, clearance=clear)
    raw = AStar(smooth=False).plan(problem)
    if not raw.solved:
        return
    smooth = shortcut_path(raw.path, grid, cost, clear, window=4)  # a small window exercises the chunking
    assert np.array_equal(smooth[0], raw.path[0]) and np.array_equal(smooth[-1], raw.path[-1])
    assert cost.path_cost(smooth) <= raw.cost * (1 + 1e-9)
    assert grid.segments_free(smooth[:-1], smooth[1:], clear).all()
    assert path_is_free(grid, smooth, clear)


@pytest.mark.parametrize("search", ["dijkstra", "astar"])
def test_meander_path_is_free_exact_at_its_ends_and_shorter_than_raw(search):
    grid = load_map("meander")
    problem = PlanningProblem(grid, grid.default_start, grid.default_goal, clearance=30.0)
    result = AStar(search=search).plan(problem)
    raw = AStar(search=search, smooth=False).plan(problem)
    assert result.solved
    assert tuple(result.path[0]) == problem.start and tuple(result.path[-1]) == problem.goal
    assert path_is_free(grid, result.path, problem.clearance)
    assert result.cost == pytest.approx(LengthCost().path_cost(result.path)) == pytest.approx(result.length)
    # smoothing takes out the 8-heading zig-zag: on a long river that is several percent of length
    assert result.cost < 0.97 * raw.cost
    other = AStar(search="astar" if search == "dijkstra" else "dijkstra", smooth=False).plan(problem)
    assert raw.cost == pytest.approx(other.cost, rel=1e-9)  # both searches are exact on the same graph


def test_energy_like_cost_changes_the_route_and_infinite_edges_are_respected():
    # an open 30 x 30 water square: with turning dear, the smoothed route to the goal is one straight leg
    grid = GridMap(np.zeros((30, 30), bool), 10.0)
    cost = HeadingCost(east=0.5, turn=50.0)
    problem = PlanningProblem(grid, (15.0, 15.0), (285.0, 285.0), cost=cost)
    result = AStar().plan(problem)
    assert len(result.path) == 2 and result.cost == pytest.approx(cost.path_cost(result.path))
    # forbidding every westward component makes an eastern start unable to reach a western goal
    west = PlanningProblem(grid, (285.0, 15.0), (15.0, 15.0), cost=HeadingCost(forbid_west=True))
    for search in ("dijkstra", "astar"):
        assert AStar(search=search).plan(west).status is Status.UNREACHABLE
    east = PlanningProblem(grid, (15.0, 15.0), (285.0, 15.0), cost=HeadingCost(forbid_west=True))
    assert AStar().plan(east).solved


def test_unreachable_trivial_and_bad_input():
    occ = np.zeros((20, 20), bool)
    occ[:, 10] = True  # a dam across the river
    grid = GridMap(occ, 10.0)
    far = PlanningProblem(grid, (15.0, 15.0), (185.0, 15.0))
    result = AStar().plan(far, budget=1.0)
    assert result.status is Status.UNREACHABLE and not result.solved and result.elapsed < 1.0
    same = AStar().plan(PlanningProblem(grid, (15.0, 15.0), (15.0, 15.0)))
    assert same.solved and same.cost == 0.0 and same.path.shape == (1, 2)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(RivernavError, match="budget"):
            AStar().plan(far, budget=bad)
    with pytest.raises(RivernavError, match="search"):
        AStar(search="bfs")


def test_replanning_the_same_problem_returns_the_same_result_and_caches_the_graph():
    grid = load_map("river_bend")
    planner = AStar()
    first = planner.plan(PlanningProblem(grid, grid.default_start, grid.default_goal))
    again = planner.plan(PlanningProblem(grid, grid.default_start, grid.default_goal))
    assert np.array_equal(first.path, again.path)
    assert len(planner._graphs) == 1  # a fresh LengthCost instance is the same cost
