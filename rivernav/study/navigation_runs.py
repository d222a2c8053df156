"""The paper's navigation experiments: hybrid vs planner-only vs DQN-only among moving traffic, and the
fusion tuning that chose the hybrid's margins, each sized by a profile (`rivernav.study.profiles`).

Every runner returns a pandas DataFrame with one row per (configuration, episode), so a notebook can
show spreads (`rivernav.study.compare.success_rates` turns them into rates with 95 % intervals).
Runners compute; `rivernav.plotting` and the notebooks draw. The planner comparison is
`rivernav.study.planner_runs`; the same episodes as Dask sweeps are `rivernav.study.episode_sweeps`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from rivernav.maps import GridMap, load_map
from rivernav.study.profiles import experiment_size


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

    prof = experiment_size(profile_name)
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
