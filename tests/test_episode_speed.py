"""The episode-cost cuts (issue 27) change no result: each is checked against the code path it replaces."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from rivernav import load_map
from rivernav.energy import EnergyCost
from rivernav.flow import FlowField
from rivernav.planning import Budget, PlanningProblem
from rivernav.planning.bitstar import BITStar
from rivernav.planning.meo_bitstar import MEOBITStar
from rivernav.planning.search_prices import HEAD, TAIL, kernel, price_edge
from rivernav.track_time import _track_times


@pytest.fixture(scope="module")
def chonchi_energy():
    grid = load_map("chonchi")
    return grid, EnergyCost(FlowField.from_map(grid, mean_current=1.0))


def test_prices_made_by_the_search_are_bit_for_bit_the_up_front_ones(chonchi_energy):
    grid, cost = chonchi_energy
    rng = np.random.default_rng(3)
    a = grid.sample_free(300, rng, 0.0)
    b = a + rng.normal(0.0, 400.0, a.shape)  # some off the map or over land: still water, still priced alike
    b[:5] = a[:5]  # zero length
    forward, backward = cost.segment_costs_both(a, b)
    pricing = kernel(cost)
    X = np.concatenate((a, b))
    n = len(a)
    tail = np.array([price_edge(pricing, X, i, n + i, TAIL) for i in range(n)])
    head = np.array([price_edge(pricing, X, n + i, i, HEAD) for i in range(n)])  # b -> a from a's pass
    assert tail.tobytes() == forward.tobytes()
    assert head.tobytes() == backward.tobytes()
    # and the kernel's own loop, directly
    timer = cost._timer
    times = _track_times(timer.uv, timer.land, timer.h, timer.w, timer.resolution, timer.speed, timer.spacing,
                         np.ascontiguousarray(a), np.ascontiguousarray(b), True)
    assert (cost.power * times[0]).tobytes() == tail.tobytes()


def test_no_kernel_for_costs_priced_up_front():
    grid = load_map("chonchi")
    assert kernel(EnergyCost(None)) is None  # still water: no track timer
    assert kernel(EnergyCost(FlowField.from_map(grid, mean_current=0.5))) is not None


def _plan_by_batch(problem, seed: int, workers: int, batches: int) -> list:
    planner = MEOBITStar(seed=seed, workers=workers)
    out = []
    for _ in range(batches):
        r = planner.plan(problem, Budget(batches=1))
        path = hashlib.sha256(np.ascontiguousarray(r.path).tobytes()).hexdigest()[:16]
        out.append((r.cost.hex() if r.solved else None, path, r.edges_checked, r.samples, len(r.cost_history)))
    return out


@pytest.mark.parametrize("name, seed, clearance, workers", [("chonchi", 0, 0.0, 1), ("achao", 1, 20.0, 2),
                                                            ("calbuco", 2, 0.0, 1)])
def test_search_prices_give_the_plan_of_up_front_prices_batch_by_batch(name, seed, clearance, workers, monkeypatch):
    grid = load_map(name)
    problem = PlanningProblem(grid, grid.default_start, grid.default_goal,
                              cost=EnergyCost(FlowField.from_map(grid, mean_current=0.5)), clearance=clearance)
    priced = _plan_by_batch(problem, seed, workers, 6)
    monkeypatch.setattr(BITStar, "search_prices", False)
    assert priced == _plan_by_batch(problem, seed, workers, 6)
    assert priced[-1][0] is not None


def test_a_navigator_plans_every_replan_with_one_energy_cost_and_the_routes_of_a_fresh_one(monkeypatch):
    from rivernav import energy
    from rivernav.env import RiverEnv
    from rivernav.env.policies import WaypointFollower
    from rivernav.hybrid import HybridNavigator, NavigatorConfig

    grid = load_map("chonchi")
    nav = HybridNavigator(WaypointFollower(0.2), env=RiverEnv(), config=NavigatorConfig(plan_batches=3))
    nav.planner = lambda seed=0: MEOBITStar(seed=seed, workers=1)
    assert nav._cost(grid) is nav._cost(grid)  # one cost (one track timer) for the plan and its replans
    shared = [nav.plan(grid, grid.default_start, grid.default_goal, seed=s) for s in (0, 1)]
    monkeypatch.setattr(energy, "shared_energy_cost", lambda flow: EnergyCost(flow))  # a fresh one per plan
    monkeypatch.setattr("rivernav.hybrid.shared_energy_cost", energy.shared_energy_cost)
    assert nav._cost(grid) is not nav._cost(grid)
    for s, route in zip((0, 1), shared):
        assert route.tobytes() == nav.plan(grid, grid.default_start, grid.default_goal, seed=s).tobytes()


def test_carried_rows_are_bit_for_bit_a_fresh_query_batch_after_batch():
    from rivernav.planning.bitstar_knn import PER_CELL, build, query_rows
    from rivernav.planning.knn_memo import DEPTH_MARGIN, KnnMemo

    rng = np.random.default_rng(7)
    memo = KnnMemo()
    X = rng.uniform(0, 1000, (202, 2))
    k1 = 20
    for batch in range(12):
        if batch == 6:  # a prune: states dropped, the rest in order, then new samples: queried afresh
            X = X[rng.random(len(X)) < 0.8]
        new = rng.uniform(0, 1000, (150, 2))
        new[:10] = np.round(new[:10] / 50) * 50  # repeated points and exact ties at grid corners
        new[10:15] = X[:5]  # samples on top of old states: zero distances tied by index
        X = np.concatenate((X, new))
        k1 += 1 if batch % 3 == 0 else 0  # k grows; past the depth the rows are queried afresh
        dist, idx = memo.rows(X, k1)
        want_dist, want_idx = query_rows(build(X, PER_CELL), X, k1, np.inf)
        assert dist.tobytes() == want_dist.tobytes() and idx.tobytes() == want_idx.tobytes(), batch
    assert memo.carried >= 8 and memo.fresh >= 2  # most batches carried; the first and the prune afresh
    assert DEPTH_MARGIN > 0


@pytest.mark.parametrize("name, seed, workers", [("achao", 0, 1), ("calbuco", 1, 2)])
def test_carried_rows_give_the_plan_of_fresh_queries_batch_by_batch(name, seed, workers, monkeypatch):
    grid = load_map(name)
    problem = PlanningProblem(grid, grid.default_start, grid.default_goal,
                              cost=EnergyCost(FlowField.from_map(grid, mean_current=0.5)))
    from rivernav.planning import bitstar_batch

    bounds = []
    own = bitstar_batch.NeighbourTables._bounds
    monkeypatch.setattr(bitstar_batch.NeighbourTables, "_bounds",
                        lambda self, X: bounds.append(self.memo.carried_from if self.memo else 0) or own(self, X))
    carried = _plan_by_batch(problem, seed, workers, 8)
    assert sum(m > 0 for m in bounds) >= 4  # most batches carried rows and bounds
    monkeypatch.setattr(BITStar, "carry_rows", False)  # neither rows nor bounds carried
    assert carried == _plan_by_batch(problem, seed, workers, 8)
