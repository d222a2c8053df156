"""MEO-BIT*: energy-optimal routes against BIT*'s length-optimal ones, and its threaded batch work."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import rivernav.planning.meo_bitstar as meo
from rivernav.energy import EnergyCost, LengthCost
from rivernav.flow import FlowField
from rivernav.planning import BITStar, BITStarConfig, Budget, MEOBITStar, PlanningProblem

BATCHES = 4  # equal work for every run below, whatever the machine's load


@pytest.fixture(scope="module")
def flow(bend):
    return FlowField.from_map(bend)  # default_start -> default_goal runs downstream


def mean_current(flow, path):
    """Mean current speed (m/s) along a path, sampled every metre."""
    pts = np.concatenate([a + np.linspace(0, 1, max(int(np.hypot(*(b - a))), 2))[:, None] * (b - a)
                          for a, b in zip(path[:-1], path[1:])])
    return float(np.hypot(*flow.velocity(pts).T).mean())


@pytest.fixture(scope="module")
def routes(bend, flow):
    """(BIT* length-optimal, MEO-BIT* energy-optimal) results, upstream and downstream."""
    energy = EnergyCost(flow)
    out = {}
    for way, (start, goal) in {"up": (bend.default_goal, bend.default_start),
                               "down": (bend.default_start, bend.default_goal)}.items():
        length_problem = PlanningProblem(bend, start, goal, cost=LengthCost())
        energy_problem = PlanningProblem(bend, start, goal, cost=energy)
        work = Budget(batches=BATCHES, seconds=60.0)
        out[way] = (BITStar(seed=0).plan(length_problem, work), MEOBITStar(seed=0).plan(energy_problem, work), energy)
    return out


def test_upstream_energy_is_no_higher_than_bit_stars(routes):
    bit, meo_result, energy = routes["up"]
    assert bit.solved and meo_result.solved
    assert meo_result.energy == pytest.approx(energy.path_cost(meo_result.path), rel=1e-9)
    assert meo_result.energy <= energy.path_cost(bit.path)


def test_upstream_hugs_the_banks_downstream_rides_the_current(routes, flow):
    bit_up, meo_up, _ = routes["up"]
    bit_down, meo_down, _ = routes["down"]
    assert mean_current(flow, meo_up.path) < mean_current(flow, bit_up.path)
    assert mean_current(flow, meo_down.path) > mean_current(flow, bit_down.path)
    # Going against the current costs more than going with it, on the energy-optimal routes.
    assert meo_up.energy > meo_down.energy


def test_one_and_two_workers_give_the_same_path(bend, monkeypatch):
    monkeypatch.setattr(meo, "MIN_PARALLEL_ROWS", 1)  # force every vectorised job through the executor
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal)
    one = MEOBITStar(seed=5, workers=1).plan(problem, Budget(batches=3, seconds=60.0))
    two = MEOBITStar(seed=5, workers=2).plan(problem, Budget(batches=3, seconds=60.0))
    assert one.solved
    np.testing.assert_array_equal(one.path, two.path)
    assert one.edges_checked == two.edges_checked


def test_a_plain_executor_plugs_in_and_is_left_running(bend, monkeypatch):
    monkeypatch.setattr(meo, "MIN_PARALLEL_ROWS", 1)
    problem = PlanningProblem(bend, bend.default_start, bend.default_goal)
    with ThreadPoolExecutor(2) as pool:
        result = MEOBITStar(seed=0, executor=pool).plan(problem, Budget(batches=2, seconds=60.0))
        assert result.solved
        assert pool.submit(lambda: 7).result() == 7  # the planner did not shut down what it does not own


def test_shared_jobs_come_back_in_order_and_a_worker_error_is_raised():
    planner = MEOBITStar(workers=3)
    ran_by = []

    def job(i):
        def run():
            time.sleep(0.002)  # long enough that the pool threads take some jobs
            ran_by.append(threading.get_ident())
            return i
        return run

    assert planner.work.share([job(i) for i in range(12)]) == list(range(12))
    assert len(set(ran_by)) > 1  # the executor's threads worked beside the calling one

    def fail():
        raise ValueError("boom")

    with pytest.raises(ValueError, match="boom"):
        planner.work.share([job(0), fail, job(2)] * 4)


def test_meo_bitstar_budgets_wall_time_by_default():
    assert MEOBITStar().clock == "wall" and BITStar().clock == "process"
    assert MEOBITStar(clock="process").clock == "process"
    assert MEOBITStar(config=BITStarConfig()).clock == "wall"  # a config without a clock keeps the planner's
    assert MEOBITStar(config=BITStarConfig(clock="process")).clock == "process"
    with pytest.raises(ValueError, match="workers"):
        MEOBITStar(workers=0)


@pytest.fixture(scope="module")
def upstream_energy(bend, flow):
    return PlanningProblem(bend, bend.default_goal, bend.default_start, cost=EnergyCost(flow), clearance=10.0)


def lookahead_plan(problem, workers, budgets, batch_size=150):
    planner = MEOBITStar(seed=3, workers=workers, lookahead=True, batch_size=batch_size)
    for batches in budgets:
        result = planner.plan(problem, Budget(batches=batches, seconds=120.0))
    planner.executor.shutdown()
    return result


@pytest.mark.parametrize("by_length", [False, True])
def test_lookahead_gives_the_same_route_on_one_and_two_workers_and_never_touches_land(upstream_energy, by_length,
                                                                                      monkeypatch):
    monkeypatch.setattr(meo, "MIN_PARALLEL_ROWS", 1)  # every chunked job through the executor, beside the search
    if by_length:  # an exact cost: BIT* would check its edges lazily in the search; a prepared batch checks them
        upstream_energy = PlanningProblem(upstream_energy.grid, upstream_energy.start, upstream_energy.goal,
                                          cost=LengthCost(), clearance=upstream_energy.clearance)
    one, two = (lookahead_plan(upstream_energy, w, [6]) for w in (1, 2))
    assert one.solved and one.batches == two.batches == 6
    np.testing.assert_array_equal(one.path, two.path)
    assert one.cost == two.cost and one.edges_checked == two.edges_checked and one.samples == two.samples
    assert one.cost_history[-1][1] == two.cost_history[-1][1]
    path, grid = one.path, upstream_energy.grid
    assert grid.segments_free(path[:-1], path[1:], upstream_energy.clearance).all()
    assert one.cost == pytest.approx(upstream_energy.cost.path_cost(path), rel=1e-12)
    assert one.extra["lookahead"] and one.extra["search_seconds"] > 0


def test_a_lookahead_plan_resumed_in_three_calls_is_the_plan_of_one(upstream_energy):
    whole, resumed = lookahead_plan(upstream_energy, 2, [6]), lookahead_plan(upstream_energy, 2, [2, 1, 3])
    assert resumed.batches == 6
    np.testing.assert_array_equal(whole.path, resumed.path)
    assert whole.cost == resumed.cost and whole.edges_checked == resumed.edges_checked


def test_a_prepared_batch_holds_the_tables_bit_star_builds_for_its_states(upstream_energy):
    """The tables prepared before the search (from the states' positions and ids) are the ones BIT*'s
    `NeighbourTables` builds from the tree once the batch is applied, and the prune really ran."""
    planner = MEOBITStar(seed=3, workers=2, lookahead=True, batch_size=150)
    planner.plan(upstream_energy, Budget(batches=4, seconds=120.0))
    search = planner._search
    prepared = planner._prepare(search)
    assert np.isfinite(prepared.c_best) and prepared.c_best == search.batch_costs[-2]
    before = len(search.tree)
    meo.Lookahead.apply(search, prepared, planner.config)
    rebuilt = meo.NeighbourTables(search.tree, upstream_energy, planner.config, search.sampler, search.cache,
                                  search.edge_costs.traits, prepared.c_best, planner.work)
    for name in ("knn", "c_hat", "useful", "free", "c_plus_h", "base_cost", "h_hat"):
        np.testing.assert_array_equal(getattr(prepared.tables, name), getattr(rebuilt, name), err_msg=name)
    assert rebuilt.checked == 0  # every edge the prepared pass checked was in the cache for the rebuild
    if prepared.keep is not None:
        assert len(search.tree) == prepared.keep.sum() + len(prepared.new_samples) < before + len(prepared.new_samples)


def test_a_helper_queued_behind_a_busy_pool_thread_is_not_waited_for():
    """While the lookahead's search holds the pool's only thread, a chunked job runs on the calling thread alone
    and returns at once (its queued helper is cancelled, not waited for)."""
    release = threading.Event()
    with ThreadPoolExecutor(1) as pool:
        busy = pool.submit(release.wait, 30.0)
        work = meo.ThreadedWork(pool, 2)
        tic = time.perf_counter()
        assert work.share([lambda i=i: i for i in range(5)]) == list(range(5))
        assert time.perf_counter() - tic < 5.0 and not busy.done()
        release.set()


def test_run_thread_speedup_reports_the_whole_plan_beside_the_batch_stage(monkeypatch):
    import rivernav.scheduler
    from rivernav.study.planner_runs import run_thread_speedup

    monkeypatch.setattr(rivernav.scheduler, "parallel_capacity", lambda: 1.5)  # the calibration has its own test
    runs = run_thread_speedup("quick", map_name="river_bend", batches=3, batch_size=100)
    assert {"workers", "repeat", "plan_s", "batch_s", "plain_plan_s", "box", "cost", "plain_cost"} <= set(runs.columns)
    assert sorted(runs.workers.unique()) == [1, 2] and (runs.plan_s > 0).all() and (runs.box == 1.5).all()
    for column in ("cost", "plain_cost"):  # same work, same route: the threads change only where it runs
        assert runs.groupby("repeat")[column].nunique().eq(1).all()
