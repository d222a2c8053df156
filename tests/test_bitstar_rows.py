"""BIT*'s fast first route: the compiled k-nearest search against scipy's k-d tree, rows filled by the search
against tables filled up front, and the planner with both giving the same routes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from rivernav import load_map
from rivernav.planning import BITStar, Budget, PlanningProblem
from rivernav.planning import bitstar_knn as knn
from rivernav.planning.batch_work import SerialWork
from rivernav.planning.bitstar_batch import LazyRows, NeighbourTables, TableOptions, nearest
from rivernav.planning.bitstar_loop import fill_row
from rivernav.planning.bitstar_search import DONE, CompiledQueues
from rivernav.planning.bitstar_tree import Tree
from rivernav.planning.sampling import jittered


def kd_tree(points, k, upper=np.inf):
    dist, idx = cKDTree(points).query(points, k=k, distance_upper_bound=upper)
    return dist.reshape(len(points), -1), idx.reshape(len(points), -1)


def by_distance_then_index(points, k, upper=np.inf):
    """The rule `bitstar_knn` implements, spelt out: squared distances as the k-d tree computes them, the k least
    below upper squared, ties by the lower index, missing slots (n, inf)."""
    n = len(points)
    dist, idx = np.full((n, k), np.inf), np.full((n, k), n)
    for i in range(n):
        d2 = (points[:, 0] - points[i, 0]) ** 2 + (points[:, 1] - points[i, 1]) ** 2
        order = np.lexsort((np.arange(n), d2))
        order = order[d2[order] < upper * upper][:k]
        dist[i, : len(order)], idx[i, : len(order)] = np.sqrt(d2[order]), order
    return dist, idx


def random_points(rng, kind, n):
    if kind == "uniform":
        return rng.random((n, 2)) * rng.uniform(1, 2e4) + rng.uniform(-1e4, 3e4, 2)
    if kind == "thin":  # a long narrow reach
        return np.column_stack((rng.random(n) * 2e4, 1e4 + rng.random(n) * 5.0))
    if kind == "clustered":
        centres = rng.random((4, 2)) * 1e4
        return centres[rng.integers(0, 4, n)] + rng.normal(size=(n, 2)) * rng.uniform(1, 200)
    return rng.random((n, 2)) * np.array([8000.0, 3000.0])  # "map": coordinates of a waterway map


@pytest.mark.parametrize("kind", ["uniform", "thin", "clustered", "map"])
def test_compiled_knn_equals_the_kd_tree_bit_for_bit(kind):
    """Random inputs (no equal distances): the same neighbours in the same order with the same float distances as
    scipy's cKDTree, for k-nearest and with a distance bound (misses: index n, distance inf)."""
    rng = np.random.default_rng(["uniform", "thin", "clustered", "map"].index(kind))
    for trial in range(40):
        n = int(rng.integers(2, 700))
        points = random_points(rng, kind, n)
        k = int(rng.integers(1, min(n, 50) + 1))
        upper = np.inf if trial % 3 else float(np.ptp(points[:, 0]) * rng.uniform(0.001, 0.2))
        want = kd_tree(points, k, upper)
        got = knn.query(points, k, upper)
        np.testing.assert_array_equal(got[1], want[1])
        np.testing.assert_array_equal(got[0], want[0])  # bit for bit, not approximately


def test_compiled_knn_on_degenerate_inputs_follows_its_tie_rule_and_the_kd_tree_distances():
    """Duplicates, a lattice (many equal distances), collinear and coincident points: every row holds the k-d
    tree's distances exactly; the neighbours are the k least by (distance, index), which is the k-d tree's set
    wherever the k-th distance is not tied with the next one."""
    rng = np.random.default_rng(7)
    lattice = np.stack(np.meshgrid(np.arange(12.0), np.arange(9.0)), -1).reshape(-1, 2) * 25.0
    cases = [
        lattice,
        np.repeat(rng.random((30, 2)) * 1e3, 3, axis=0),  # each point three times
        np.column_stack((np.arange(50.0) * 3.0, np.full(50, 7.0))),  # collinear, evenly spaced
        np.zeros((6, 2)),  # all in one place
        np.concatenate((rng.random((100, 2)) * 500, lattice[:40])),
    ]
    for points in cases:
        n = len(points)
        for k in sorted({1, 2, 5, min(n, 9), min(n, 25), n}):
            dist, idx = knn.query(points, k, np.inf)
            kd_dist, kd_idx = kd_tree(points, k)
            ref_dist, ref_idx = by_distance_then_index(points, k)
            np.testing.assert_array_equal(idx, ref_idx)
            np.testing.assert_array_equal(dist, ref_dist)
            np.testing.assert_array_equal(dist, kd_dist)
            all_dist, _ = kd_tree(points, min(k + 1, n))
            untied = (all_dist[:, -1] > dist[:, -1]) if k < n else np.ones(n, bool)
            for row in np.flatnonzero(untied):
                assert set(idx[row]) == set(kd_idx[row])


def test_nearest_on_a_batch_work_answers_as_one_query():
    """The planners' `nearest` (grid built once, rows queried by blocks) answers what one query answers."""
    rng = np.random.default_rng(3)
    points = rng.random((900, 2)) * 4000.0

    class Blocks(SerialWork):
        def blocks(self, fn, n, min_rows=None):
            cuts = [0, 1, 130, 131, 600, n]
            return [fn(lo, hi) for lo, hi in zip(cuts[:-1], cuts[1:])]

    for radius in (np.inf, 150.0):
        whole = knn.query(points, 21, radius)
        blocks = nearest(Blocks(), points, 20, radius)
        np.testing.assert_array_equal(blocks[0], whole[0])
        np.testing.assert_array_equal(blocks[1], whole[1])


def first_batch(problem, seed, batch_size=200, warm=0):
    planner = BITStar(seed=seed, batch_size=batch_size)
    if warm:
        planner.plan(problem, Budget(batches=warm))
        search = planner._search
    else:
        search = planner._new_search(problem)
    planner._add_samples(search, planner._draw(search, batch_size))
    return planner, search


@pytest.fixture(scope="module")
def chonchi():
    grid = load_map("chonchi")
    return PlanningProblem(grid, grid.default_start, grid.default_goal)


@pytest.mark.parametrize("warm", [0, 3])
def test_rows_filled_one_by_one_equal_the_tables_filled_up_front(chonchi, warm):
    """Every row `fill_row` fills equals `NeighbourTables`'s lazy table row: neighbours, distances, c^, c^ + h^,
    the useful test against the batch's starting c_best, collision results left unchecked."""
    planner, search = first_batch(chonchi, seed=2, warm=warm)
    full = NeighbourTables(search.tree, chonchi, planner.config, search.sampler, search.cache,
                           search.edge_costs.traits, search.best.cost, SerialWork(), TableOptions(lazy=True))
    rows = LazyRows(search.tree, chonchi, planner.config, search.sampler, search.cache, search.edge_costs.traits,
                    search.best.cost)
    queues = CompiledQueues(search.tree, rows, search.edge_costs)
    for u in np.random.default_rng(0).permutation(len(search.tree)):
        fill_row(queues.batch, u)
    assert rows.rows.all()
    for name in ("raw_idx", "raw_dist", "knn", "c_hat", "c_plus_h", "unchecked", "free", "useful", "h_hat"):
        np.testing.assert_array_equal(getattr(rows, name), getattr(full, name), err_msg=name)
    assert rows.useful.sum() < rows.useful.size if warm else rows.useful.any()


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_a_search_filling_rows_pops_connects_and_checks_what_it_would_on_full_tables(chonchi, seed):
    """One batch searched on rows filled as it expands and on tables filled up front: the same tree, pops, best
    cost and lazily checked edges (in the same order); the rows it filled equal the full tables' rows, collision
    results included; and it filled a small share of them."""
    runs = []
    for lazy_rows in (False, True):
        planner, search = first_batch(chonchi, seed)
        planner.lazy_rows = lazy_rows
        tables = planner._tables(search)
        assert isinstance(tables, LazyRows) == lazy_rows
        queues = CompiledQueues(search.tree, tables, search.edge_costs)
        best = np.inf
        while queues.run(best) != DONE:
            best = float(search.tree.g[1])
        keys, free = queues.finish()
        runs.append((search.tree, tables, queues, best, keys, free))
    (tree_a, full, qa, best_a, keys_a, free_a), (tree_b, rows, qb, best_b, keys_b, free_b) = runs
    assert np.isfinite(best_a) and best_a == best_b
    np.testing.assert_array_equal(tree_a.parent, tree_b.parent)
    np.testing.assert_array_equal(tree_a.g, tree_b.g)
    assert qa.popped == qb.popped and qa.queue_peak == qb.queue_peak
    np.testing.assert_array_equal(keys_a, keys_b)
    np.testing.assert_array_equal(free_a, free_b)
    filled = rows.rows
    assert qb.expanded[~filled].sum() == 0 and 0 < filled.sum() < len(filled) / 2
    for name in ("knn", "c_hat", "c_plus_h", "unchecked", "free"):
        np.testing.assert_array_equal(getattr(rows, name)[filled], getattr(full, name)[filled], err_msg=name)


@pytest.mark.parametrize("name", ["achao", "chonchi", "calbuco"])
def test_the_planner_gives_the_same_routes_with_rows_filled_by_the_search(name):
    """Whole plans (several batches, pruning, the edge cache) with and without rows filled by the search: the same
    path, cost, edges checked and history of costs."""
    grid = load_map(name)
    for clearance in (0.0, 20.0):
        problem = PlanningProblem(grid, grid.default_start, grid.default_goal, clearance=clearance)
        for seed in (0, 3):
            results = []
            for lazy_rows in (False, True):
                planner = BITStar(seed=seed)
                planner.lazy_rows = lazy_rows
                results.append(planner.plan(problem, Budget(batches=4)))
            a, b = results
            assert a.solved and a.cost == b.cost and np.array_equal(a.path, b.path)
            assert a.edges_checked == b.edges_checked
            assert [c for _, c in a.cost_history] == [c for _, c in b.cost_history]
            assert problem.grid.segments_free(b.path[:-1], b.path[1:], clearance).all()


def test_reachable_reads_the_water_bodies_as_the_grid_does(bend):
    """`PlanningProblem.reachable` (two label lookups) equals `GridMap.connected` for the same two points."""
    rng = np.random.default_rng(0)
    for clearance in (0.0, 100.0):  # at 100 m the bend is four bodies of water
        points = bend.sample_free(40, rng, clearance=clearance)
        goal = points[::-1]
        want = bend.connected(points, goal, clearance)
        got = [PlanningProblem(bend, tuple(a), tuple(b), clearance=clearance).reachable for a, b in zip(points, goal)]
        assert got == want.tolist()
        assert not want.all() if clearance else want.all()


def test_compiled_jitter_places_points_as_the_numpy_arithmetic_does(bend):
    """`sampling.jittered` (one compiled loop) against the NumPy expressions it replaces, bit for bit, including
    jitter one ulp below 1 (the point must stay strictly inside its cell)."""
    h, w = bend.shape
    res = float(bend.resolution)
    rng = np.random.default_rng(5)
    pick = rng.integers(0, len(bend.free_cells(0.0)), 3000)
    cells = bend.free_cells(0.0)[pick]
    jitter = rng.random((3000, 2))
    jitter[:100] = np.nextafter(1.0, 0.0)
    jitter[100:200] = 0.0
    rows, cols = np.divmod(cells, w)
    x = np.minimum((cols + jitter[:, 0]) * res, (cols + 1) * res * (1 - 1e-12))
    y = np.minimum((h - rows - jitter[:, 1]) * res, (h - rows) * res * (1 - 1e-12))
    got = jittered(bend.free_cells(0.0), pick, jitter, h, w, res)
    np.testing.assert_array_equal(got, np.column_stack((x, y)))
    np.testing.assert_array_equal(bend.world_to_cell(got), np.column_stack((rows, cols)))  # inside its own cell


def test_tree_rows_grow_and_paths_follow_parents_as_defined():
    """`Tree.add_samples` (one compiled call) appends samples with fresh ids, and `path_to` and `children` follow the
    parents from the root, as the plain definitions do."""
    tree = Tree((0.0, 0.0), (9.0, 9.0))
    pts = np.random.default_rng(1).random((7, 2)) * 9
    tree.add_samples(pts)
    tree.add_samples(np.empty((0, 2)))
    tree.add_samples(pts[:3] + 0.5)
    assert len(tree) == 12 and tree.next_id == 12
    np.testing.assert_array_equal(tree.X, np.concatenate(([[0.0, 0.0], [9.0, 9.0]], pts, pts[:3] + 0.5)))
    np.testing.assert_array_equal(tree.ids, np.arange(12))
    assert np.isinf(tree.g[1:]).all() and (tree.parent == -1).all() and not tree.expanded_before.any()
    chain = [0, 4, 7, 2, 1]
    for parent, child in zip(chain[:-1], chain[1:]):  # as the compiled search connects a state
        tree.parent[child], tree.g[child], tree.edge_cost[child] = parent, tree.g[parent] + 1.0, 1.0
    np.testing.assert_array_equal(tree.path_to(1), tree.X[chain])
    np.testing.assert_array_equal(tree.path_to(0), tree.X[:1])
    assert tree.children[4] == {7} and tree.children[0] == {4}


def test_rows_positions_and_bounds_are_what_the_grid_and_the_cost_give(chonchi):
    """`LazyRows` computes cell positions and both lower bounds in one pass: equal to `GridMap.to_cell_coords` and
    to the cost's `lower_bound` called for each bound apart."""
    planner, search = first_batch(chonchi, seed=0)
    rows = planner._tables(search)
    X, n = search.tree.X, len(search.tree)
    np.testing.assert_array_equal(rows.cells, chonchi.grid.to_cell_coords(X))
    np.testing.assert_array_equal(rows.h_hat, chonchi.cost.lower_bound(X, np.repeat(X[1:2], n, 0)))
    np.testing.assert_array_equal(rows.g_hat, chonchi.cost.lower_bound(np.repeat(X[:1], n, 0), X))


class DoubleLength:
    """An exact cost that is not LengthCost: twice the length (its bound from its own `lower_bound`)."""

    name, unit = "double length", "m"
    lower_bound_per_metre = 2.0
    lower_bound_is_exact = True

    def segment_costs(self, a, b, prev=None):
        return 2.0 * np.hypot(*(np.asarray(b, float) - np.asarray(a, float)).T)

    def lower_bound(self, a, b):
        return self.segment_costs(a, b)

    def path_cost(self, path):
        path = np.asarray(path, float)
        return float(self.segment_costs(path[:-1], path[1:]).sum())


def test_rows_of_another_exact_cost_take_its_bounds_and_plan_as_full_tables_do(bend):
    """An exact cost other than LengthCost: the rows take h^ and g^ from the cost itself, c^ = per_metre x distance,
    and the planner's route is the one it finds on tables filled up front."""
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal, cost=DoubleLength())
    planner, search = first_batch(problem, seed=1, batch_size=120)
    rows = planner._tables(search)
    assert isinstance(rows, LazyRows)
    X, n = search.tree.X, len(search.tree)
    np.testing.assert_array_equal(rows.h_hat, problem.cost.lower_bound(X, np.repeat(X[1:2], n, 0)))
    results = []
    for lazy_rows in (False, True):
        planner = BITStar(seed=1, batch_size=120)
        planner.lazy_rows = lazy_rows
        results.append(planner.plan(problem, Budget(batches=3)))
    assert results[0].solved and results[0].cost == results[1].cost
    np.testing.assert_array_equal(results[0].path, results[1].path)


def test_the_generator_seeded_with_the_planner_starts_each_new_search_afresh(bend):
    """The generator made with the planner serves its first search only: a second problem, or a seed changed after
    construction, plans what a new planner with that seed plans."""
    a = PlanningProblem(bend, bend.default_start, bend.default_goal)
    b = PlanningProblem(bend, bend.default_start, bend.default_goal, clearance=10.0)
    budget = Budget(batches=2)
    planner = BITStar(seed=3, batch_size=80)
    first, second = planner.plan(a, budget), planner.plan(b, budget)
    np.testing.assert_array_equal(first.path, BITStar(seed=3, batch_size=80).plan(a, budget).path)
    np.testing.assert_array_equal(second.path, BITStar(seed=3, batch_size=80).plan(b, budget).path)
    changed = BITStar(seed=3, batch_size=80)
    changed.seed = 5
    np.testing.assert_array_equal(changed.plan(a, budget).path, BITStar(seed=5, batch_size=80).plan(a, budget).path)
