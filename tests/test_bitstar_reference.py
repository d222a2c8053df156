"""The readable BIT* (`ReferenceBITStar`) against the fast one: same problems solved, no land touched, the same
cost within 1 %, the same answer for the same seed, and its queues ordered by the paper's keys."""

from __future__ import annotations

import heapq

import numpy as np
import pytest

from rivernav import GridMap, RivernavError, load_map
from rivernav.energy import EnergyCost
from rivernav.flow import FlowField
from rivernav.planning import BITStar, Budget, PlanningProblem, ReferenceBITStar, Status
from rivernav.planning.bitstar_reference import can_improve, edge_key, vertex_key


def gap_wall() -> GridMap:
    """A 60 x 60 pond (10 m cells) cut by a wall with one gap near its east end: the route must bend to it."""
    land = np.zeros((60, 60), dtype=bool)
    land[[0, -1], :] = land[:, [0, -1]] = True
    land[28:32, :48] = True
    land[28:32, 54:] = True
    return GridMap.from_array(land, 10.0, name="gap wall")


def problem_on(name: str, clearance: float = 0.0) -> PlanningProblem:
    if name == "gap wall":
        return PlanningProblem(gap_wall(), (60.0, 500.0), (60.0, 100.0), clearance=clearance)
    grid = load_map(name)
    return PlanningProblem(grid, grid.default_start, grid.default_goal, clearance=clearance)


def assert_valid(problem: PlanningProblem, result) -> None:
    """Solved, from start to goal, every segment free by the map's own exact check, cost as the cost says."""
    assert result.status is Status.SOLVED
    path = result.path
    np.testing.assert_allclose(path[0], problem.start)
    np.testing.assert_allclose(path[-1], problem.goal)
    assert problem.grid.segments_free(path[:-1], path[1:], problem.clearance).all()
    assert result.cost == pytest.approx(problem.cost.path_cost(path), rel=1e-12)


@pytest.mark.parametrize("name, clearance", [("gap wall", 0.0), ("gap wall", 15.0), ("river_bend", 25.0),
                                             ("meander", 0.0), ("achao", 0.0), ("chonchi", 0.0), ("calbuco", 0.0)])
def test_solves_what_the_fast_bitstar_solves_and_never_touches_land(name, clearance):
    problem = problem_on(name, clearance)
    fast = BITStar(seed=1, batch_size=100).plan(problem, Budget(batches=8, seconds=60.0))
    reference = ReferenceBITStar(seed=1).plan(problem, Budget(batches=8, seconds=60.0))
    assert fast.solved
    assert_valid(problem, reference)
    assert reference.batches == 8


@pytest.mark.parametrize("name, batches", [("river_bend", 20), ("meander", 20), ("gap wall", 12), ("achao", 12),
                                           ("chonchi", 12), ("calbuco", 12)])
def test_length_within_one_percent_of_the_fast_bitstar(name, batches):
    problem = problem_on(name)
    budget = Budget(batches=batches, seconds=120.0)
    fast = BITStar(seed=0, batch_size=100).plan(problem, budget)
    reference = ReferenceBITStar(seed=0).plan(problem, budget)
    assert_valid(problem, reference)
    assert abs(reference.cost / fast.cost - 1) < 0.01


@pytest.mark.parametrize("name", ["river_bend", "gap wall"])
def test_the_fast_bitstar_searches_as_the_reference_until_their_prunes_part(name):
    """The compiled search against the readable one: on the same samples (one seeded stream, drawn in the same
    order), with the same k nearest, keys, cheap tests, rewiring and propagation, the first three batches end
    with the same best cost, the same number of edges popped and the same tree, bit for bit. (Later batches may
    part: BITStar prunes only when at least 5 % of the states can go, the reference whenever c_best improves.)"""
    problem = problem_on(name)
    for seed in range(3):
        runs = []
        for cls in (BITStar, ReferenceBITStar):
            snaps = []
            cls(seed=seed, batch_size=100, observer=snaps.append).plan(problem, Budget(batches=3))
            runs.append(snaps)
        for fast, reference in zip(*runs, strict=True):
            assert (fast.c_best, fast.edges_popped) == (reference.c_best, reference.edges_popped), (seed, fast.batch)
            assert np.array_equal(*(np.unique(s.tree_edges.reshape(-1, 4), axis=0) for s in (fast, reference)))
        assert np.isfinite(runs[0][-1].c_best)


def test_energy_within_one_percent_of_the_fast_bitstar():
    grid = load_map("river_bend")
    cost = EnergyCost(FlowField.from_map(grid, mean_current=1.0))
    problem = PlanningProblem(grid, grid.default_goal, grid.default_start, cost=cost, clearance=20.0)  # upstream
    budget = Budget(batches=10, seconds=120.0)
    fast = BITStar(seed=0, batch_size=100).plan(problem, budget)
    reference = ReferenceBITStar(seed=0).plan(problem, budget)
    assert_valid(problem, reference)
    assert reference.energy == reference.cost
    assert abs(reference.cost / fast.cost - 1) < 0.01


def test_same_seed_same_path_other_seed_other_path():
    problem = problem_on("river_bend")
    runs = [ReferenceBITStar(seed=s).plan(problem, Budget(batches=5)) for s in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0].path, runs[1].path)
    assert runs[0].cost == runs[1].cost
    assert not np.array_equal(runs[0].path, runs[2].path)


def test_plan_resumes_where_it_stopped():
    problem = problem_on("river_bend")
    planner = ReferenceBITStar(seed=2)
    first = planner.plan(problem, Budget(batches=3))
    second = planner.plan(problem, Budget(batches=3))
    once = ReferenceBITStar(seed=2).plan(problem, Budget(batches=6))
    assert second.batches == 6 and second.cost <= first.cost
    assert second.cost == once.cost


def test_edge_key_is_ordered_lexicographically():
    # Equal first elements: the cheaper cost-to-come through the edge goes first, then the cheaper g_T(u).
    keys = [edge_key(5.0, 3.0, 2.0), edge_key(4.0, 3.0, 3.0), edge_key(3.0, 5.0, 2.0), edge_key(2.0, 1.0, 7.0)]
    assert [k[0] for k in keys] == [10.0] * 4
    queue = []
    for i, key in enumerate(keys):
        heapq.heappush(queue, (key, i))
    assert [heapq.heappop(queue)[1] for _ in keys] == [3, 1, 2, 0]  # by g_T + c^ (3, 7, 8, 8), then g_T (3 < 5)
    assert edge_key(1.0, 1.0, 1.0) < edge_key(0.0, 0.0, 3.5)  # the estimated solution cost decides first
    assert vertex_key(2.0, 3.0) == 5.0


def test_pruning_keeps_only_what_can_beat_the_best_cost():
    assert can_improve(9.99, 10.0) and not can_improve(10.0, 10.0) and not can_improve(11.0, 10.0)
    f_hat = np.array([8.0, 10.0, 12.0])
    np.testing.assert_array_equal(can_improve(f_hat, 10.0), [True, False, False])


class RecordingBITStar(ReferenceBITStar):
    """Records the key (recomputed from the current tree) of every edge the search pops, batch by batch."""

    def _new_batch(self):
        super()._new_batch()
        self.popped_keys = getattr(self, "popped_keys", []) + [[]]

    def _process_edge(self, u, x, c_hat, clock):
        self.popped_keys[-1].append(edge_key(self.g[u], c_hat, self.h[x]))
        super()._process_edge(u, x, c_hat, clock)


def test_edges_leave_the_queue_in_key_order():
    """With a consistent heuristic (straight-line length) an edge that enters the queue is never better than
    the one just popped, so within a batch the popped estimated costs never decrease."""
    planner = RecordingBITStar(seed=0)
    result = planner.plan(problem_on("river_bend"), Budget(batches=4))
    assert result.solved
    for keys in planner.popped_keys:
        f = np.array([k[0] for k in keys])
        assert len(f) > 10
        assert (np.diff(f) >= -1e-9 * f[1:]).all()


def test_vertices_are_expanded_in_key_order():
    seen = []

    class Recording(ReferenceBITStar):
        def _expand_next_vertex(self):
            key, v, g = self.vertex_queue[0]
            if g == self.g[v] and not self.expanded[v]:
                seen.append((key, self.batches))
            super()._expand_next_vertex()

    Recording(seed=0).plan(problem_on("gap wall"), Budget(batches=1))
    keys = np.array([k for k, _ in seen])
    assert len(keys) > 20 and (np.diff(keys) >= -1e-9 * keys[1:]).all()


def test_bad_settings_are_refused():
    with pytest.raises(RivernavError, match="batch_size"):
        ReferenceBITStar(batch_size=0)
    with pytest.raises(RivernavError, match="rewire_factor"):
        ReferenceBITStar(rewire_factor=0.0)
    with pytest.raises(RivernavError, match="seed"):
        ReferenceBITStar(seed=-1)
