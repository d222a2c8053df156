"""BIT*: convergence to the reference optimum, informed sampling, queues, caches, turning costs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav import GridMap, RivernavError
from rivernav.energy import EnergyCost, LengthCost
from rivernav.flow import FlowField
from rivernav.planning import BITStar, Budget, InformedSampler, PlanningProblem, Status, reference_optimum
from rivernav.planning.bitstar_batch import EdgeCosts, cost_traits, neighbour_count, turn_angle
from rivernav.planning.bitstar_search import DONE, CompiledQueues
from rivernav.planning.edge_cache import EdgeCache, find


@pytest.fixture(scope="module")
def bend_problem(bend):
    return PlanningProblem(bend, bend.default_start, bend.default_goal)


def fine_free(grid, path, clearance):
    for a, b in zip(path[:-1], path[1:]):
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / (grid.resolution / 20))) + 1)
        if not grid.is_free(a + np.linspace(0, 1, n)[:, None] * (b - a), clearance).all():
            return False
    return True


def test_converges_to_within_one_percent_of_the_reference_optimum(bend_problem):
    optimum, _ = reference_optimum(bend_problem)
    result = BITStar(seed=0).plan(bend_problem, budget=1.0)
    assert result.solved
    # Never below the optimum (that would mean a path clipping land), and within 1 % of it.
    assert optimum * (1 - 1e-9) <= result.cost <= 1.01 * optimum


def test_rgg_neighbour_count_matches_ompl():
    # Peers' note: k = ceil(1.1 (e + e/2) log n) is about 31 at n = 1000 in 2-D.
    assert neighbour_count(1000, 1.1) == 31
    assert neighbour_count(10_000, 1.1) > neighbour_count(1000, 1.1)


def test_radius_neighbourhoods_also_solve(bend_problem):
    result = BITStar(seed=1, neighbours="radius").plan(bend_problem, budget=0.5)
    assert result.solved and fine_free(bend_problem.grid, result.path, 0.0)


def test_later_batches_sample_only_the_informed_set(bend_problem):
    snaps = []
    planner = BITStar(seed=2, batch_size=200, observer=snaps.append)
    planner.plan(bend_problem, Budget(batches=6, seconds=30.0))
    assert len(snaps) == 6
    sampler = InformedSampler(bend_problem.grid, 0.0, LengthCost(), bend_problem.start, bend_problem.goal,
                              np.random.default_rng(0))
    informed = [s for s in snaps if np.isfinite(s.c_best_at_start)]
    assert informed, "a solution should exist after the first batch on river_bend"
    for snap in informed:  # every new sample lies in the informed set of the batch that drew it
        assert len(snap.new_samples) == 200
        assert (sampler.focal_sum(snap.new_samples) < snap.c_best_at_start).all()
    costs = [s.c_best for s in snaps]
    assert all(b <= a for a, b in zip(costs, costs[1:]))


@settings(max_examples=15, deadline=None)
@given(st.floats(1.01, 1.6), st.integers(0, 2**31 - 1))
def test_informed_sampler_is_exact_and_its_prefilter_loses_no_cell(bend, factor, seed):
    start, goal = np.array(bend.default_start), np.array(bend.default_goal)
    rng = np.random.default_rng(seed)
    sampler = InformedSampler(bend, 20.0, LengthCost(), start, goal, rng)
    c_best = factor * float(np.hypot(*(goal - start)))
    pts = sampler.sample(300, rng, c_best)
    assert len(pts) == 300
    assert bend.is_free(pts, 20.0).all()
    assert (np.hypot(*(pts - start).T) + np.hypot(*(pts - goal).T) < c_best).all()
    # Brute force: any free point inside the ellipse must lie in a candidate cell.
    probe = bend.sample_free(4000, rng, 20.0)
    inside = np.hypot(*(probe - start).T) + np.hypot(*(probe - goal).T) < c_best
    rc = bend.world_to_cell(probe[inside])
    assert np.isin(rc[:, 0] * bend.shape[1] + rc[:, 1], sampler.candidates(c_best)).all()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 10**6), st.booleans()), min_size=1, max_size=60))
def test_edge_cache_finds_what_was_stored_and_nothing_else(entries):
    cache = EdgeCache()
    cache.keys, cache.values = np.full(4, -1), np.full((4, 3), np.nan)  # tiny: the adds below grow it several times
    a = np.array([e[0] for e in entries])
    b = np.array([e[1] for e in entries])
    keys = cache.key(a, b)
    _, first = np.unique(keys, return_index=True)
    half = first[: len(first) // 2 + 1]
    for part in np.array_split(half, 3):
        cache.add_checked(keys[part], np.array([entries[i][2] for i in part], dtype=bool))
    cache.set_costs(keys[half], cache.column(a[half], b[half]), a[half] + 0.5)  # each edge priced one way
    assert len(cache) == len(half) == (cache.keys >= 0).sum() <= len(cache.keys) // 2
    stored = {k: (entries[i][2], cache.column(a[i], b[i]), a[i] + 0.5) for k, i in zip(keys[half].tolist(), half)}
    for k in cache.key(b, a).tolist():  # undirected: (b, a) is the edge (a, b)
        at = find(cache.keys, k)
        assert (at >= 0) == (k in stored)
        if at >= 0:
            free, column, cost = stored[k]
            assert cache.values[at, 0] == free and cache.values[at, column] == cost
            assert np.isnan(cache.values[at, 3 - column])  # the other direction stays unpriced


@pytest.mark.parametrize("energy", [False, True])
@pytest.mark.parametrize("warm", [False, True])
def test_batch_tables_match_an_edge_by_edge_reference(bend, energy, warm):
    """The compiled edge pass (ownership of pairs, caches, pricing) against the plain definitions: in a
    first batch (no solution: every edge could help, both directions of most pairs) and a third one."""
    cost = EnergyCost(FlowField.from_map(bend, mean_current=1.0)) if energy else LengthCost()
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, cost=cost, clearance=10.0)
    planner = BITStar(seed=4, batch_size=150)
    planner.lazy_checks = False  # every useful edge resolved by the pass (lazy tables: the next test)
    planner.search_prices = False  # and priced by it (prices left to the search: tests/test_episode_speed.py)
    if warm:
        # a finite c_best, and caches holding earlier batches
        assert planner.plan(problem, Budget(batches=2, seconds=60.0)).solved
        search = planner._search
    else:
        search = planner._new_search(problem)
        planner._add_samples(search, planner._draw(search, 150))
    batch = planner._tables(search)  # the batch's implicit graph
    X, n = search.tree.X, len(search.tree)
    u, j = np.indices(batch.raw_idx.shape).reshape(2, -1)
    v = batch.raw_idx.ravel()
    valid = (v < n) & (v != u) & (v != 0) & (u != 1)
    np.testing.assert_array_equal(batch.knn.ravel(), np.where(valid, v, 0))
    c_hat = cost.lower_bound(X[u[valid]], X[v[valid]])
    np.testing.assert_allclose(batch.c_hat.ravel()[valid], c_hat, rtol=1e-12)
    assert np.isinf(batch.c_hat.ravel()[~valid]).all()
    g_hat = cost.lower_bound(np.repeat(X[:1], n, 0), X)
    useful = np.zeros(len(u), bool)
    useful[valid] = g_hat[u[valid]] + c_hat + batch.h_hat[v[valid]] < search.best.cost
    assert 0 < useful.sum() < valid.sum() if warm else useful.sum() == valid.sum()
    np.testing.assert_array_equal(batch.useful.ravel(), useful)
    c_plus_h = np.full(len(u), np.inf)
    c_plus_h[useful] = batch.c_hat.ravel()[useful] + batch.h_hat[v[useful]]
    np.testing.assert_array_equal(batch.c_plus_h.ravel(), c_plus_h)
    free = np.zeros(len(u), bool)
    free[useful] = bend.segments_free(X[u[useful]], X[v[useful]], problem.clearance)
    np.testing.assert_array_equal(batch.free.ravel(), free)
    if energy:
        priced = batch.base_cost.ravel()
        np.testing.assert_allclose(priced[free], cost.segment_costs(X[u[free]], X[v[free]]), rtol=1e-9)
        assert np.isinf(priced[~free]).all()
    else:
        assert batch.base_cost is batch.c_hat


@pytest.mark.parametrize("warm", [False, True])
def test_lazy_tables_leave_collision_results_to_the_search_which_resolves_them_exactly(bend, warm):
    """Lazy tables leave every useful edge's collision result to the compiled search; what it reads from the
    cache or checks equals the exact segment check, and it checks (and logs) only edges the cache lacks."""
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, clearance=10.0)
    planner = BITStar(seed=4, batch_size=150)
    planner.lazy_rows = False  # tables filled up front (rows filled by the search: tests/test_bitstar_rows.py)
    if warm:
        assert planner.plan(problem, Budget(batches=2)).solved
        search = planner._search
        planner._add_samples(search, planner._draw(search, 150))
    else:
        search = planner._new_search(problem)
        planner._add_samples(search, planner._draw(search, 150))
    batch = planner._tables(search)
    X, ids = search.tree.X, search.tree.ids
    u, j = np.indices(batch.raw_idx.shape)
    exact = np.zeros(batch.knn.shape, bool)
    exact[batch.useful] = bend.segments_free(X[u[batch.useful]], X[batch.knn[batch.useful]], problem.clearance)
    np.testing.assert_array_equal(batch.unchecked, batch.useful)
    assert not batch.free.any() and batch.checked == 0
    keys_before = search.cache.keys[search.cache.keys >= 0].copy()
    queues = CompiledQueues(search.tree, batch, search.edge_costs)
    while queues.run(search.best.cost) != DONE:
        search.best.cost = float(search.tree.g[1])  # as BITStar._improve does
    resolved = batch.useful & ~batch.unchecked
    assert 0 < resolved.sum() < batch.useful.sum() / 3  # the search read a small share of the table
    np.testing.assert_array_equal(batch.free[resolved], exact[resolved])
    keys, free = queues.finish()
    assert len(keys) == len(np.unique(keys))  # each undirected edge checked once
    edge_keys = EdgeCache.key(ids[u[resolved]], ids[batch.knn[resolved]])
    unseen = ~np.isin(edge_keys, keys_before)
    assert unseen.sum() < len(edge_keys) if warm else unseen.all()
    assert dict(zip(keys.tolist(), free.tolist())) == dict(zip(edge_keys[unseen].tolist(),
                                                               exact[resolved][unseen].tolist()))
    assert np.isfinite(search.tree.g[1])  # and the search reached the goal


def test_an_observer_changes_nothing_but_what_is_recorded(bend):
    """Observed, a batch is searched by the same compiled loop: the same path, cost, edges checked, pops and tree;
    the queue it records at the first pop is the best queued edges in key order (f = g + c^ + h^ not decreasing)."""
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, clearance=10.0)
    snaps = []
    watched = BITStar(seed=1, batch_size=120, observer=snaps.append).plan(problem, Budget(batches=4))
    unwatched = BITStar(seed=1, batch_size=120).plan(problem, Budget(batches=4))
    assert watched.cost == unwatched.cost and np.array_equal(watched.path, unwatched.path)
    assert watched.edges_checked == unwatched.edges_checked
    first = snaps[0].queued_edges
    assert len(snaps) == 4 and 0 < len(first) <= 500 and snaps[0].edges_popped > 0
    # With the straight-line heuristic from the start (the only vertex when batch 0's first edge is popped),
    # an edge's key is |start - tail| + |tail - head| + |head - goal|: in key order, best first.
    start, goal = np.asarray(problem.start), np.asarray(problem.goal)
    f = (np.hypot(*(first[:, 0] - start).T) + np.hypot(*(first[:, 1] - first[:, 0]).T)
         + np.hypot(*(first[:, 1] - goal).T))
    assert (np.diff(f) >= -1e-9 * f[1:]).all()


def test_a_turn_priced_through_the_cost_plans_what_the_rate_times_angle_shortcut_plans(bend):
    """A turning cost whose rate BIT* is not told: the compiled loop asks the cost for every turned edge and for a
    rewired vertex's children (`ASK_COST`, `ASK_CHILDREN`), and finds the route the rate x angle shortcut finds."""
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, cost=TurnLinearCost(200.0))
    results = []
    for told in (True, False):
        planner = BITStar(seed=4, batch_size=120)
        planner.setup(problem)
        if not told:
            edge_costs = planner._search.edge_costs
            planner._search.edge_costs = EdgeCosts(edge_costs.cost, edge_costs.traits._replace(turn_rate=None))
        results.append(planner.plan(problem, Budget(batches=4)))
    assert results[0].solved and np.array_equal(results[0].path, results[1].path)
    assert results[1].cost == pytest.approx(results[0].cost, rel=1e-12)


def test_a_zero_per_metre_bound_is_taken_as_zero(bend):
    """A cost may declare lower_bound_per_metre = 0 (an admissible, useless bound): c^ must be 0, not the length."""

    class ZeroBound(LengthCost):
        lower_bound_per_metre = 0.0

        def lower_bound(self, a, b):
            return np.zeros(len(np.atleast_2d(a)))

    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, cost=ZeroBound())
    planner = BITStar(seed=1, batch_size=60)
    search = planner._new_search(problem)
    planner._add_samples(search, planner._draw(search, 60))
    batch = planner._tables(search)
    valid = np.isfinite(batch.c_hat)
    assert valid.sum() > 100 and (batch.c_hat[valid] == 0.0).all()
    assert planner.plan(problem, Budget(batches=3, seconds=5.0)).solved  # and the search still works with it


def test_turn_angle_and_cost_traits():
    assert turn_angle((0, 0), (1, 0), (2, 0)) == pytest.approx(0.0)
    assert turn_angle((0, 0), (1, 0), (1, 1)) == pytest.approx(math.pi / 2)
    assert turn_angle((0, 0), (1, 0), (0, 0)) == pytest.approx(math.pi)
    pts = np.array([[10.0, 10.0], [50.0, 20.0]])
    assert cost_traits(LengthCost(), pts) == (True, False, None)
    assert cost_traits(TurnSquaredCost(), pts) == (False, True, None)  # nonlinear turning: no scalar shortcut
    exact, turning, rate = cost_traits(TurnLinearCost(3.0), pts)
    assert (exact, turning) == (False, True) and rate == pytest.approx(3.0)


def test_pruning_the_tree_keeps_its_rows_aligned_and_its_edges_whole(bend_problem):
    """Tree.prune drops states and turns cut-off vertices into samples; every kept row keeps its own id,
    position and (for vertices) cost, and the children sets, parents and costs-to-come still agree."""
    planner = BITStar(seed=2, batch_size=150)
    assert planner.plan(bend_problem, Budget(batches=3)).solved
    tree = planner._search.tree
    before = {i: (tuple(x), g) for i, x, g in zip(tree.ids.tolist(), tree.X, tree.g)}
    keep_state = np.ones(len(tree), bool)
    keep_state[2::3] = False  # drops vertices too, so some subtrees lose their way to the root
    keep_state[:2] = True
    was_vertex = tree.in_tree()
    tree.prune(keep_state, was_vertex & keep_state)
    assert len(tree) == keep_state.sum() == len(tree.g) == len(tree.parent) == len(tree.children)
    vertex = tree.in_tree()
    assert 1 < vertex.sum() < was_vertex.sum()
    for i, x, g, v in zip(tree.ids.tolist(), tree.X, tree.g, vertex):
        assert before[i][0] == tuple(x) and (not v or before[i][1] == g)
    child = np.flatnonzero(tree.parent >= 0)
    assert vertex[child].all() and vertex[tree.parent[child]].all()  # samples hang off nothing
    assert set(np.flatnonzero(vertex).tolist()) - {0} == set(child.tolist())  # every vertex but the root has a parent
    np.testing.assert_allclose(tree.g[child], tree.g[tree.parent[child]] + tree.edge_cost[child], rtol=1e-12)
    assert {(p, c) for p, kids in enumerate(tree.children) for c in kids} == set(zip(tree.parent[child], child))


def test_length_traits_belong_to_length_itself():
    """LengthCost declares its bound exact and one per metre; a subclass that redefines a method loses both."""
    pts = np.array([[10.0, 10.0], [50.0, 20.0]])
    assert LengthCost().lower_bound_per_metre == 1.0 and LengthCost().lower_bound_is_exact

    class Doubled(LengthCost):
        def segment_costs(self, a, b, prev=None):
            return 2.0 * super().segment_costs(a, b)

    assert Doubled().lower_bound_per_metre is None and not Doubled().lower_bound_is_exact
    assert cost_traits(Doubled(), pts) == (False, False, None)


class TurnLinearCost:
    """Length plus `rate` metres per radian of heading change (a stub turning cost)."""

    name = "length+turn"
    unit = "m"

    def __init__(self, rate=50.0):
        self.rate = rate

    def lower_bound(self, a, b):
        return LengthCost().segment_costs(a, b)

    def segment_costs(self, a, b, prev=None):
        base = LengthCost().segment_costs(a, b)
        if prev is None:
            return base
        a, b, prev = (np.asarray(x, float).reshape(-1, 2) for x in (a, b, prev))
        d_in, d_out = a - prev, b - a
        angle = np.abs(np.arctan2(d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0], (d_in * d_out).sum(1)))
        return base + self.rate * self.turn(np.nan_to_num(angle))

    def turn(self, angle):
        return angle

    def path_cost(self, path):
        path = np.asarray(path, float)
        if len(path) < 2:
            return 0.0
        prev = np.vstack((np.full((1, 2), np.nan), path[:-2]))
        return float(self.segment_costs(path[:-1], path[1:], prev).sum())


class TurnSquaredCost(TurnLinearCost):
    def turn(self, angle):
        return angle**2


@pytest.mark.parametrize("cost", [TurnLinearCost(200.0), TurnSquaredCost(200.0)], ids=["linear", "squared"])
def test_turning_costs_are_reported_exactly_and_never_get_worse(bend, cost):
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, cost=cost)
    result = BITStar(seed=4).plan(problem, budget=0.6)
    assert result.solved and fine_free(bend, result.path, 0.0)
    assert result.cost == pytest.approx(cost.path_cost(result.path), rel=1e-9)
    costs = [c for _, c in result.cost_history]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    # Turning is charged: the turn-aware optimum is no shorter than the length optimum.
    assert result.length >= reference_optimum(problem)[0] * (1 - 1e-9)


def test_straight_shot_is_found_in_the_first_batch():
    # 5 samples + start + goal: every state is every other's neighbour, so the direct edge is queued first.
    grid = GridMap.from_array(np.zeros((30, 30), bool), 10.0, name="lake")
    problem = PlanningProblem(grid, (15.0, 15.0), (285.0, 270.0))
    result = BITStar(seed=0, batch_size=5).plan(problem, Budget(batches=1, seconds=5.0))
    assert result.status is Status.SOLVED and len(result.path) == 2
    assert result.cost == pytest.approx(np.hypot(270.0, 255.0))


@pytest.mark.parametrize("bad", [dict(batch_size=0), dict(rewire_factor=0), dict(neighbours="grid"),
                                 dict(prune_fraction=1.5), dict(clock="sundial"), dict(stall_batches=0)])
def test_bad_options_are_refused(bad):
    with pytest.raises(RivernavError):
        BITStar(**bad)
