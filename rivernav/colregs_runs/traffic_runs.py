"""Navigators among vessel-like traffic on a river map: success and COLREG compliance per episode.

Own ship sails the fairway too: each episode (seeded by the DQN's evaluation seeds,
`rivernav.dqn.evaluation_seeds`, disjoint from its training and validation seeds) starts on the fairway's
centreline at a random place and ends `route_length` m further along it, up- or downbound at random;
the traffic is `FairwayTraffic` traffic (fairway vessels both ways, a share that never gives way, ferries)
spawned near that route, instead of the paper's random obstacles. Every navigator sails the same
episodes from the same first plan.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rivernav.colregs.compliance import FAIRWAY_STARBOARD_SHARE, assess_track, assessment_table, starboard_share


def fairway_env(model, config=None):
    """A `RiverEnv` whose traffic is `model` (a TrafficModel, e.g. FairwayTraffic())."""
    from rivernav.env import EnvConfig, RiverEnv

    return RiverEnv((config or EnvConfig()).with_settings(traffic=model))


def fairway_routes(grid, seeds, route_length: float = 3000.0, clearance: float = 50.0):
    """(seed, start, goal) per seed: both on the fairway's centreline, `route_length` m apart along it."""
    from rivernav.env.traffic import Polyline, fairway_centreline

    line = Polyline(fairway_centreline(grid, clearance))
    out = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        s0 = rng.uniform(0.0, line.length - route_length)
        ends = line.frame(np.array([s0, s0 + route_length]))[0]
        start, goal = (ends if rng.random() < 0.5 else ends[::-1])
        out.append((int(seed), start, goal))
    return out


def run_fairway_traffic(navigators: dict, episodes: int, map_name: str = "achao", progress: bool = False,
                        first_seed: int = 0, route_length: float = 3000.0,
                        seeds=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every navigator (name -> HybridNavigator, all on one env) on `episodes` evaluation episodes.

    `seeds`: other episode seeds instead (e.g. `rivernav.dqn.validation_seeds(n)` to tune on, keeping the
    evaluation seeds held out); then `episodes` and `first_seed` are not used.

    Returns (one row per navigator and episode: success, outcome, minimum separation, encounters and
    compliant ones, the track's share on the starboard side of the fairway and whether that meets
    Rule 9's FAIRWAY_STARBOARD_SHARE; one row per encounter).
    """
    from tqdm.auto import tqdm

    from rivernav.dqn import evaluation_seeds
    from rivernav.maps import load_map

    navs = list(navigators.values())
    env, grid = navs[0].env, load_map(map_name)
    seeds = evaluation_seeds(first_seed + episodes)[first_seed:] if seeds is None else [int(s) for s in seeds]
    routes = fairway_routes(grid, seeds, route_length, env.config.episode.clearance_m)
    from rivernav.env.traffic import fairway_centreline

    centreline = fairway_centreline(grid, env.config.episode.clearance_m)
    plans = {seed: navs[0].plan(grid, start, goal, seed=seed) for seed, start, goal in routes}
    rows, encounter_rows = [], []
    jobs = [(name, r) for name in navigators for r in routes if plans[r[0]] is not None]
    cfg = env.config
    for name, (seed, start, goal) in tqdm(jobs, desc="fairway traffic", disable=not progress):
        record = navigators[name].navigate(grid, start, goal, seed=seed, route=plans[seed])
        encounters = assess_track(record.trajectory, np.stack(record.traffic), cfg.world.step_s,
                                  cfg.world.safe_radius_m,
                                  cfg.sensing.sensor_range_m)
        compliant = sum(a.compliant for a in encounters)
        share = starboard_share(record.trajectory, centreline)
        rows.append({"navigator": name, "seed": seed, "success": record.success, "outcome": record.outcome,
                     "min_distance": record.min_clearance_vessel, "encounters": len(encounters),
                     "compliant": compliant, "starboard_share": share,
                     "rule9": share >= FAIRWAY_STARBOARD_SHARE, "path_length": record.path_length,
                     "steps": record.steps})
        table = assessment_table(encounters)
        if len(table):
            encounter_rows.append(table.assign(navigator=name, seed=seed))
    encounters = pd.concat(encounter_rows, ignore_index=True) if encounter_rows else pd.DataFrame()
    return pd.DataFrame(rows), encounters


def compliance_summary(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per navigator: episodes, success rate with its 95 % Wilson interval, encounters and compliance rate,
    and (when the episodes have it) the share of episodes on the fairway's starboard side (Rule 9)."""
    from rivernav.stats import wilson_interval

    rows = []
    for name, group in episodes.groupby("navigator", sort=False):
        n, wins = len(group), int(group.success.sum())
        lo, hi = wilson_interval(wins, n)
        enc, ok = int(group.encounters.sum()), int(group.compliant.sum())
        rows.append({"navigator": name, "episodes": n, "success": wins / n, "success_lo": lo, "success_hi": hi,
                     "encounters": enc, "compliance": ok / enc if enc else np.nan,
                     "min_distance": float(group.min_distance.min()),
                     **({"rule9": float(group.rule9.mean())} if "rule9" in group else {}),
                     "path_length": float(group.path_length.mean())})
    return pd.DataFrame(rows)
