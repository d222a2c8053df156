"""The paper's planner comparison and the thread speed-up of MEO-BIT*, sized by a profile (`rivernav.study.profiles`).

`run_planner_comparison`: length, energy and time of every planner of `rivernav.planning.registry` on each
map, down- and upstream, over seeds; one job per (map, planner, seed) (`planner_jobs`, `planner_job`).
`run_planner_sweep` runs the same jobs as Dask tasks on the sweep engine (`rivernav.sweeps.engine`). Each
job plans with counted work, so the routes, lengths and energies equal the in-order run on any number of
workers. BIT*, A* and the RRTs time themselves in their process's CPU seconds, which another worker does not
inflate; MEO-BIT* times itself on the wall clock, so its `time_to_first_s` does see a busy neighbour.
Finished jobs are cached in the folder, so an interrupted comparison resumes. `run_thread_speedup`: wall
seconds of MEO-BIT* with 1 and 2 workers on fixed work.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from rivernav.energy import EnergyCost, LengthCost
from rivernav.flow import MEAN_CURRENT, FlowField
from rivernav.maps import GridMap, load_map
from rivernav.planning.registry import PLANNERS
from rivernav.study.profiles import experiment_size
from rivernav.sweeps.engine import Cell, RunOptions, run_cells


def route_problems(grid: GridMap, flow: FlowField, clearance: float):
    """The default route downstream (start -> goal) and back upstream, with the energy cost."""
    from rivernav.planning import PlanningProblem

    cost = EnergyCost(flow)
    a, b = grid.default_start, grid.default_goal
    return {
        "downstream": PlanningProblem(grid, a, b, cost=cost, clearance=clearance),
        "upstream": PlanningProblem(grid, b, a, cost=cost, clearance=clearance),
    }


def run_planner_comparison(profile_name="quick", mean_current: float = MEAN_CURRENT, clearance: float = 50.0,
                           progress: bool = True) -> pd.DataFrame:
    """Length, energy and time of every planner on each map, down- and upstream, over seeds.

    Energy-aware planners (MEO-BIT*) minimise `EnergyCost`; the others minimise length, as in the
    paper's comparison; every route is then scored on both. Each (map, planner, seed) is one job
    (`planner_jobs`), planned with counted work, so `run_planner_sweep` runs the same
    jobs on Dask workers and gets the same routes.
    """
    jobs = planner_jobs(profile_name, mean_current, clearance)
    return pd.DataFrame([row for job in tqdm(jobs, desc="planners", disable=not progress) for row in planner_job(job)])


def planner_jobs(profile_name="quick", mean_current: float = MEAN_CURRENT, clearance: float = 50.0) -> list[dict]:
    """The planner comparison's jobs, one JSON-able dict per (map, planner, seed), in the table's order."""
    prof = experiment_size(profile_name)
    budget = {"batches": prof.planner_budget.batches, "iterations": prof.planner_budget.iterations,
              "seconds": prof.planner_budget.seconds}
    return [{"map": m, "planner": key, "seed": seed, "mean_current": float(mean_current),
             "clearance": float(clearance), "budget": budget}
            for m in prof.maps for key in PLANNERS for seed in range(prof.seeds)]


def planner_job(job: dict, seeds: tuple[int, ...] = ()) -> list[dict]:
    """The two rows (downstream, upstream) of one planner with one seed on one map: a comparison job."""
    from rivernav.planning import Budget, PlanningProblem

    grid = load_map(job["map"])
    flow = FlowField.from_map(grid, mean_current=job["mean_current"])
    energy = EnergyCost(flow)
    entry = PLANNERS[job["planner"]]
    rows = []
    for direction, energy_problem in route_problems(grid, flow, job["clearance"]).items():
        problem = energy_problem if entry.objective == "energy" else PlanningProblem(
            grid, energy_problem.start, energy_problem.goal, cost=LengthCost(), clearance=job["clearance"])
        result = entry.make(job["seed"]).plan(problem, Budget(**job["budget"]))
        solved = result.solved
        rows.append({
            "map": job["map"], "direction": direction, "planner": entry.name, "seed": job["seed"],
            "success": solved,
            "length_m": LengthCost().path_cost(result.path) if solved else np.nan,
            "energy_MJ": energy.path_cost(result.path) / 1e6 if solved else np.nan,
            "time_to_first_s": result.time_to_first,
        })
    return rows


def run_thread_speedup(profile_name="quick", map_name: str = "achao", batches: int = 8,
                       mean_current: float = MEAN_CURRENT, executor_factory=None,
                       batch_size: int = 1000) -> pd.DataFrame:
    """Wall seconds of MEO-BIT* with 1 and 2 workers on fixed work, repetitions interleaved; one row per run pair.

    `plan_s`: the whole plan (first call to return) with the lookahead (`MEOBITStar(lookahead=True)`: the
    search is the only serial part), the end-to-end figure; `batch_s` and `plain_plan_s`: the batch stage and
    the whole plan of the plain planner; `box`: what the machine gave a perfectly parallel loop around the
    repetition (`rivernav.scheduler.parallel_capacity`, ~2 when two cores were free). 8 batches of 1000 samples
    by default (notebook 04's paper scale): small batches measure mostly thread hand-offs.

    `executor_factory(workers)` gives the executor (default a plain thread pool of `workers - 1` threads beside
    the calling one, as MEO-BIT*'s own; the core-affinity `AffinityExecutor` plugs in the same way).
    """
    import time

    from rivernav.planning import Budget, MEOBITStar
    from rivernav.scheduler import parallel_capacity

    prof = experiment_size(profile_name)
    grid = load_map(map_name)
    problem = route_problems(grid, FlowField.from_map(grid, mean_current=mean_current), 50.0)["upstream"]
    make = executor_factory or (lambda n: ThreadPoolExecutor(max(n - 1, 1)))

    def timed(n, lookahead):
        with make(n) as pool:
            planner = MEOBITStar(seed=0, executor=pool, workers=n, batch_size=batch_size, lookahead=lookahead)
            tic = time.perf_counter()
            result = planner.plan(problem, Budget(batches=batches, seconds=600.0))
            return result, time.perf_counter() - tic

    rows = []
    for rep in range(prof.seeds):
        before, pair = parallel_capacity(), []
        for n in ((1, 2) if rep % 2 == 0 else (2, 1)):  # alternate the order: the box is shared
            (plain, plain_s), (ahead, plan_s) = timed(n, False), timed(n, True)
            pair.append({"workers": n, "repeat": rep, "plan_s": plan_s, "batch_s": plain.extra["batch_seconds"],
                         "plain_plan_s": plain_s, "cost": ahead.cost, "plain_cost": plain.cost})
        box = min(before, parallel_capacity())
        rows += [{**row, "box": box} for row in pair]
    return pd.DataFrame(rows)


def run_planner_sweep(profile_name, folder: str | os.PathLike, *, mean_current: float = MEAN_CURRENT,
                      clearance: float = 50.0, scheduler: str | None = None, n_workers: int = 2,
                      progress: bool = True) -> pd.DataFrame:
    """`run_planner_comparison`'s table, its jobs run on a local cluster of `n_workers` or on `scheduler`."""
    cells = [Cell(job) for job in planner_jobs(profile_name, mean_current, clearance)]
    how = RunOptions(scheduler=scheduler, n_workers=n_workers, progress=progress)
    results = run_cells(planner_job, {"task": "planner comparison"}, cells, folder, per_task=1, desc="planners",
                        how=how)
    return pd.DataFrame([row for rows in results for row in rows])
