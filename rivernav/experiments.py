"""The paper's comparisons as named experiments, each with a `quick` and a `paper` profile.

Every runner returns a pandas DataFrame with one row per (configuration, seed), so a notebook can
show spreads, and `summarise` turns it into medians and quartiles. Runners compute; `rivernav.plotting`
and the notebooks draw.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from rivernav.energy import EnergyCost, LengthCost
from rivernav.errors import RivernavError
from rivernav.flow import FlowField
from rivernav.maps import GridMap, load_map


@dataclass(frozen=True)
class Profile:
    """How big an experiment is; `quick` runs in CI and class, `paper` is the reproduction."""

    seeds: int
    planner_budget: float  # CPU s per global plan
    episodes: int  # navigation episodes per scenario and navigator
    maps: tuple[str, ...]


PROFILES = {
    "quick": Profile(seeds=2, planner_budget=0.5, episodes=4, maps=("achao",)),
    "paper": Profile(seeds=10, planner_budget=5.0, episodes=100, maps=("achao",)),
}


def profile(name: str | Profile) -> Profile:
    if isinstance(name, Profile):
        return name
    if name not in PROFILES:
        raise RivernavError(f"unknown profile {name!r}; choose one of {', '.join(PROFILES)}")
    return PROFILES[name]


def summarise(table: pd.DataFrame, by: list[str], values: list[str]) -> pd.DataFrame:
    """Median and interquartile range of `values` per group, success as a rate."""
    grouped = table.groupby(by, sort=False)[values]
    med, q1, q3 = grouped.median(), grouped.quantile(0.25), grouped.quantile(0.75)
    out = med.copy()
    for v in values:
        out[f"{v}_iqr"] = q3[v] - q1[v]
    return out.reset_index()


# ----- global planners -------------------------------------------------------------------------
def planner_factories(executor=None) -> dict:
    """Every global planner of the paper's comparison, by name: seed -> planner."""
    from rivernav.planning import AStar, BITStar, InformedRRTStar, MEOBITStar, RRTStar

    return {
        "A*": lambda seed: AStar(),
        "RRT*": lambda seed: RRTStar(seed=seed),
        "Informed RRT*": lambda seed: InformedRRTStar(seed=seed),
        "BIT*": lambda seed: BITStar(seed=seed),
        "MEO-BIT*": lambda seed: MEOBITStar(seed=seed, executor=executor),
    }


def route_problems(grid: GridMap, flow: FlowField, clearance: float):
    """The default route downstream (start -> goal) and back upstream, with the energy cost."""
    from rivernav.planning import PlanningProblem

    cost = EnergyCost(flow)
    a, b = grid.default_start, grid.default_goal
    return {
        "downstream": PlanningProblem(grid, a, b, cost=cost, clearance=clearance),
        "upstream": PlanningProblem(grid, b, a, cost=cost, clearance=clearance),
    }


def run_planner_comparison(profile_name="quick", mean_current: float = 0.5, clearance: float = 50.0,
                           progress: bool = True) -> pd.DataFrame:
    """Length, energy and time of every planner on each map, down- and upstream, over seeds.

    Energy-aware planners (MEO-BIT*) minimise `EnergyCost`; the others minimise length, as in the
    paper's comparison; every route is then scored on both.
    """
    from rivernav.planning import PlanningProblem

    prof = profile(profile_name)
    rows = []
    jobs = [(m, name, make, seed) for m in prof.maps for name, make in planner_factories().items()
            for seed in range(prof.seeds)]
    for map_name, name, make, seed in tqdm(jobs, desc="planners", disable=not progress):
        grid = load_map(map_name)
        flow = FlowField.from_map(grid, mean_speed=mean_current)
        energy = EnergyCost(flow)
        for direction, energy_problem in route_problems(grid, flow, clearance).items():
            problem = energy_problem if name == "MEO-BIT*" else PlanningProblem(
                grid, energy_problem.start, energy_problem.goal, cost=LengthCost(), clearance=clearance)
            result = make(seed).plan(problem, budget=prof.planner_budget)
            solved = result.solved
            rows.append({
                "map": map_name, "direction": direction, "planner": name, "seed": seed,
                "success": solved,
                "length_m": LengthCost().path_cost(result.path) if solved else np.nan,
                "energy_MJ": energy.path_cost(result.path) / 1e6 if solved else np.nan,
                "time_to_first_s": result.time_to_first,
            })
    return pd.DataFrame(rows)


def run_thread_speedup(profile_name="quick", map_name: str = "achao", workers=(1, 2), repeats: int | None = None,
                       mean_current: float = 0.5) -> pd.DataFrame:
    """Wall time of MEO-BIT*'s batch work with 1 and 2 worker threads, interleaved repetitions."""
    from rivernav.planning import MEOBITStar

    prof = profile(profile_name)
    grid = load_map(map_name)
    problem = route_problems(grid, FlowField.from_map(grid, mean_speed=mean_current), 50.0)["upstream"]
    rows = []
    for rep in range(repeats or prof.seeds):
        for n in workers:
            with ThreadPoolExecutor(n) as pool:
                planner = MEOBITStar(seed=rep, executor=pool)
                start = time.perf_counter()
                result = planner.plan(problem, budget=prof.planner_budget)
                wall = time.perf_counter() - start
            batch = result.extra.get("batch_wall_s", wall)
            rows.append({"workers": n, "repeat": rep, "batch_wall_s": batch, "wall_s": wall,
                         "batches": result.batches, "samples": result.samples})
    return pd.DataFrame(rows)


# ----- navigation among moving traffic -----------------------------------------------------------
def navigators(agent, planner_factory=None, env=None) -> dict:
    """The paper's three ways to cross traffic, by name: each a `HybridNavigator` configuration."""
    from rivernav.env import RiverEnv
    from rivernav.env.policies import WaypointFollower
    from rivernav.hybrid import HybridNavigator

    env = env or RiverEnv()
    follow = WaypointFollower(env.config.heading_step)
    dqn = lambda obs: agent.act(obs, greedy=True)  # noqa: E731
    return {
        "hybrid": HybridNavigator(dqn, planner_factory, env),
        "planner-only": HybridNavigator(follow, planner_factory, env),
        "DQN-only": HybridNavigator(dqn, planner_factory, env, use_path=False),
    }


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
                              first_seed: int = 100_000, planner_factory=None, progress: bool = True) -> pd.DataFrame:
    """Success, collisions, energy and clearances of hybrid vs planner-only vs DQN-only, per scenario.

    Episode seeds start at `first_seed`, far from the DQN's training and validation seeds.
    """
    from rivernav.env import RiverEnv
    from rivernav.scenarios import SCENARIOS, encounter_traffic

    prof = profile(profile_name)
    env = RiverEnv()
    grid = load_map(map_name)
    routes = episode_routes(grid, range(first_seed, first_seed + prof.episodes), env)
    navs = navigators(agent, planner_factory, env)
    other_speed = env.config.obstacle_speed_ratio * env.speed
    plans = {seed: navs["hybrid"].plan(grid, start, goal, navs["hybrid"].config.planner_budget)
             for seed, start, goal in tqdm(routes, desc="global plans", disable=not progress)}
    rows = []
    jobs = [(sc, name, r) for sc in (scenarios or SCENARIOS) for name in navs for r in routes]
    for scenario, name, (seed, start, goal) in tqdm(jobs, desc="navigation", disable=not progress):
        if plans[seed] is None:
            rows.append({"scenario": scenario, "navigator": name, "seed": seed, "success": False, "outcome": "no plan"})
            continue
        traffic = encounter_traffic(scenario, plans[seed], grid, env.speed, other_speed)  # None: dense
        record = navs[name].navigate(grid, start, goal, traffic=traffic, seed=seed, route=plans[seed])
        rows.append({"scenario": scenario, "navigator": name, **record.summary()})
    return pd.DataFrame(rows)
