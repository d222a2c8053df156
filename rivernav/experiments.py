"""The paper's comparisons as named experiments, each with a `quick` and a `paper` profile.

Every runner returns a pandas DataFrame with one row per (configuration, seed), so a notebook can
show spreads, and `success_rates` turns episodes into rates with 95 % intervals. Runners compute; `rivernav.plotting`
and the notebooks draw.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from rivernav import profiles
from rivernav.energy import EnergyCost, LengthCost
from rivernav.env.episode import LAND, TIMEOUT, VESSEL
from rivernav.flow import MEAN_CURRENT, FlowField
from rivernav.maps import GridMap, load_map
from rivernav.planning.registry import PLANNERS
from rivernav.profiles import ExperimentSize
from rivernav.stats import wilson_interval  # experiments.wilson_interval stays importable


def profile(name: str | ExperimentSize) -> ExperimentSize:
    """The experiment size of a profile (`rivernav.profiles`), or `name` itself if it already is one."""
    return name if isinstance(name, ExperimentSize) else profiles.profile(name).experiments


def success_rates(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Success rate with its 95 % interval, and outcomes by kind, per group of episodes."""
    rows = []
    for key, group in table.groupby(by, sort=False):
        n, wins = len(group), int(group.success.sum())
        lo, hi = wilson_interval(wins, n)
        outcome = group.outcome.value_counts()
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "episodes": n,
                     "success": wins / n, "success_lo": lo, "success_hi": hi,
                     **{f"{k}": int(outcome.get(k, 0)) for k in (LAND, VESSEL, TIMEOUT)}})
    return pd.DataFrame(rows)


# ----- global planners -------------------------------------------------------------------------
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
    (`planner_jobs`), planned with counted work, so `rivernav.sweeps.run_planner_sweep` runs the same
    jobs on Dask workers and gets the same routes.
    """
    jobs = planner_jobs(profile_name, mean_current, clearance)
    return pd.DataFrame([row for job in tqdm(jobs, desc="planners", disable=not progress) for row in planner_job(job)])


def planner_jobs(profile_name="quick", mean_current: float = MEAN_CURRENT, clearance: float = 50.0) -> list[dict]:
    """The planner comparison's jobs, one JSON-able dict per (map, planner, seed), in the table's order."""
    prof = profile(profile_name)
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

    prof = profile(profile_name)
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


# ----- navigation among moving traffic -----------------------------------------------------------
def navigators(agent, planner_factory=None, env=None, names=None) -> dict:
    """Navigators by name (default: the paper's three ways to cross traffic), each from
    `rivernav.navigation.make_navigator`; `names` in the registry's order."""
    from rivernav.env import RiverEnv
    from rivernav.navigation import PAPER_NAVIGATORS, in_registry_order, make_navigator

    chosen = in_registry_order(PAPER_NAVIGATORS if names is None else names)  # a bad name fails before any work
    env = env or RiverEnv()
    return {name: make_navigator(name, agent, env, planner_factory=planner_factory) for name in chosen}


def episode_routes(grid: GridMap, seeds, env=None) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(seed, start, goal) per episode, drawn as the environment draws them (a few km apart)."""
    from rivernav.env import RiverEnv

    env = env or RiverEnv()
    out = []
    for seed in seeds:
        env.reset(seed=int(seed), options={"map": grid})
        out.append((int(seed), env.start.copy(), env.goal.copy()))
    return out


def run_navigation_comparison(agent, profile_name="quick", scenarios=None, map_name: str = "achao",
                              names=None, planner_factory=None, progress: bool = True) -> pd.DataFrame:
    """Success, collisions, energy and clearances of hybrid vs planner-only vs DQN-only, per scenario.

    Episodes use the DQN's evaluation seeds (`rivernav.dqn.evaluation_seeds`), disjoint from its
    training and validation seeds; every navigator sails the same episodes from the same global plan.
    `names` picks navigators from `rivernav.navigation` (default: the paper's three); an unknown one is an error.
    """
    from rivernav.dqn import evaluation_seeds
    from rivernav.env import RiverEnv
    from rivernav.scenarios import SCENARIOS, encounter_traffic

    prof = profile(profile_name)
    env = RiverEnv()
    grid = load_map(map_name)
    routes = episode_routes(grid, evaluation_seeds(max(prof.episodes, prof.encounter_episodes)), env)
    navs = navigators(agent, planner_factory, env, names)
    count = {sc: prof.episodes if sc == "dense" else prof.encounter_episodes for sc in SCENARIOS}
    other_speed = env.config.traffic.obstacle_speed_ratio * env.speed
    planner = next(iter(navs.values()))
    plans = {seed: planner.plan(grid, start, goal, seed=seed)  # work budget and seed: the same plans under any load
             for seed, start, goal in tqdm(routes, desc="global plans", disable=not progress)}
    rows = []
    jobs = [(sc, name, r) for sc in (scenarios or SCENARIOS) for name in navs for r in routes[: count[sc]]]
    for scenario, name, (seed, start, goal) in tqdm(jobs, desc="navigation", disable=not progress):
        if plans[seed] is None:
            rows.append({"scenario": scenario, "navigator": name, "seed": seed, "success": False, "outcome": "no plan"})
            continue
        traffic = encounter_traffic(scenario, plans[seed], grid, env.speed, other_speed)  # None: dense
        record = navs[name].navigate(grid, start, goal, traffic=traffic, seed=seed, route=plans[seed])
        rows.append({"scenario": scenario, "navigator": name, **record.summary()})
    return pd.DataFrame(rows)


def tune_fusion(agent, margins, land_stops, episodes: int = 100, map_name: str = "achao",
                progress: bool = True, vessel_stops=None, vessel_horizons=None) -> pd.DataFrame:
    """The hybrid in dense traffic for each (q_margin, land_stop_m, vessel_stop_radii, vessel_horizon_s), on the DQN's
    validation seeds only.

    How `NavigatorConfig.q_margin`, `land_stop_m` and the vessel shield's `vessel_stop_radii` and `vessel_horizon_s`
    were chosen: the evaluation seeds of `run_navigation_comparison` stay unseen until the one final
    measurement. One plan per episode, shared by every setting; vessel settings default to the config's.
    One row per (setting, episode).
    """
    from dataclasses import replace

    from rivernav.dqn import validation_seeds
    from rivernav.env import RiverEnv
    from rivernav.hybrid import HybridNavigator

    env, grid = RiverEnv(), load_map(map_name)
    routes = episode_routes(grid, validation_seeds(episodes), env)
    base = HybridNavigator.from_agent(agent, env=env)
    plans = {seed: base.plan(grid, start, goal, seed=seed)
             for seed, start, goal in tqdm(routes, desc="global plans", disable=not progress)}
    vessel = [(stop, horizon) for stop in (vessel_stops or [base.config.vessel_stop_radii])
              for horizon in (vessel_horizons or [base.config.vessel_horizon_s])]
    settings = [dict(q_margin=m, land_stop_m=land, vessel_stop_radii=stop, vessel_horizon_s=horizon)
                for m in margins for land in land_stops for stop, horizon in vessel]
    rows = []
    jobs = [(setting, r) for setting in settings for r in routes if plans[r[0]] is not None]
    for setting, (seed, start, goal) in tqdm(jobs, desc="settings", disable=not progress):
        nav = HybridNavigator.from_agent(agent, env=env, config=replace(base.config, **setting))
        record = nav.navigate(grid, start, goal, seed=seed, route=plans[seed])
        rows.append({**setting, **record.summary()})
    return pd.DataFrame(rows)
