"""The classical avoiders (VO, SB-MPC) on the Imazu set and in dense traffic, on tuning episodes only.

    python benchmarks/avoiders.py imazu              # the 22 canonical cases, sigma 0
    python benchmarks/avoiders.py variants --seeds 2  # Imazu variants from TUNING_VARIANT_SEEDS
    python benchmarks/avoiders.py dense --episodes 20 # achao, 10 vessels, the DQN's validation seeds
    python benchmarks/avoiders.py tune VO --seeds 3   # each setting of TUNING_GRID on the tuning variants

Beside the avoiders, planner-only (the waypoint follower) and the shipped DQN hybrid (`--hybrid`) sail the
same episodes from the same plans. Never the evaluation seeds: those wait for the comparison sweeps.
Prints one table per navigator and a summary (success, collisions, closest approach to a vessel).
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from rivernav.avoiders import sbmpc_navigator, velocity_obstacle_navigator


def navigators(env, hybrid: bool, only=None) -> dict:
    from rivernav.env import WaypointFollower
    from rivernav.hybrid import HybridNavigator

    navs = {"VO": velocity_obstacle_navigator(None, env=env), "SB-MPC": sbmpc_navigator(None, env=env),
            "planner-only": HybridNavigator(WaypointFollower(env.config.world.heading_step_rad), env=env)}
    if hybrid:
        from rivernav.dqn import DQNAgent
        from rivernav.study.profiles import shipped_agent_path

        navs["hybrid"] = HybridNavigator.from_agent(DQNAgent.load(shipped_agent_path()), env=env)
    return {k: v for k, v in navs.items() if only is None or k in only}


def summary(table: pd.DataFrame) -> pd.DataFrame:
    return table.groupby("navigator", sort=False).agg(
        episodes=("success", "size"), success=("success", "mean"),
        vessel=("outcome", lambda o: int((o == "vessel").sum())), land=("outcome", lambda o: int((o == "land").sum())),
        timeout=("outcome", lambda o: int((o == "timeout").sum())),
        min_vessel_m=("min_distance", "min"), median_vessel_m=("min_distance", "median"))


def run_imazu_set(hybrid: bool, seeds: int | None, only=None) -> pd.DataFrame:
    from rivernav.colregs_runs.imazu import imazu_env, run_imazu, run_imazu_variants
    from rivernav.scenarios import TUNING_VARIANT_SEEDS, imazu_variants

    navs = navigators(imazu_env(), hybrid, only)
    if seeds is None:
        table, _, _ = run_imazu(navs)
    else:
        table, _, _ = run_imazu_variants(navs, imazu_variants(TUNING_VARIANT_SEEDS[:seeds]))
    return table


def run_dense(hybrid: bool, episodes: int, map_name: str = "achao", only=None) -> pd.DataFrame:
    from rivernav.dqn import validation_seeds
    from rivernav.env import RiverEnv
    from rivernav.maps import load_map
    from rivernav.study.navigation_runs import episode_routes

    env, grid = RiverEnv(), load_map(map_name)
    navs = navigators(env, hybrid, only)
    routes = episode_routes(grid, validation_seeds(episodes), env)
    planner = next(iter(navs.values()))  # every navigator plans alike (same batches, same seed)
    rows = []
    for seed, start, goal in routes:
        plan = planner.plan(grid, start, goal, seed=seed)
        for name, nav in navs.items():
            record = nav.navigate(grid, start, goal, seed=seed, route=plan)
            rows.append({"navigator": name, **record.summary(), "min_distance": record.min_clearance_vessel})
    return pd.DataFrame(rows)


#: The settings tried on the tuning variants (keywords of each avoider's factory); the first is the default.
TUNING_GRID = {
    "VO": [{}, {"margin_radii": 0.7}, {"fallback_share": 0.5}],
    "SB-MPC": [{}, {"params_d_safe_radii": 2.5}, {"decision_steps": 1}, {"params_k_coll": 30.0},
               {"params_horizon_s": 200.0}, {"params_d_safe_radii": 3.0}],
}


def shared_first_plans(nav):
    """`nav` with its first plans memoised: every Imazu variant of a case starts and ends alike, so with one
    episode seed it plans the same first route; replans (with traffic discs as land) are planned afresh."""
    plan, memo = nav.plan, {}

    def cached(grid, start, goal, budget=None, extra_land=None, batches=None, seed=0, attempt=0):
        if extra_land is not None or budget is not None or batches is not None:
            return plan(grid, start, goal, budget, extra_land, batches, seed=seed, attempt=attempt)
        key = (grid.name, tuple(start), tuple(goal), seed, attempt)
        if key not in memo:
            memo[key] = plan(grid, start, goal, seed=seed, attempt=attempt)
        return memo[key]

    nav.plan = cached
    return nav


def tuning_navigator(name: str, setting: dict, env):
    from rivernav.avoiders import SBMPCParams

    setting = dict(setting)
    params = {k.removeprefix("params_"): setting.pop(k) for k in list(setting) if k.startswith("params_")}
    if params:
        setting["params"] = SBMPCParams(**params)
    factory = {"VO": velocity_obstacle_navigator, "SB-MPC": sbmpc_navigator}[name]
    return shared_first_plans(factory(None, env=env, **setting))


def run_tuning(name: str, seeds: int, pick=None, first: int = 0, cases=None) -> pd.DataFrame:
    from rivernav.colregs_runs.imazu import imazu_env, run_imazu_variants
    from rivernav.scenarios import TUNING_VARIANT_SEEDS, imazu_variants

    env = imazu_env()
    grid = [TUNING_GRID[name][i] for i in pick] if pick else TUNING_GRID[name]
    navs = {f"{name} {setting or 'default'}": tuning_navigator(name, setting, env) for setting in grid}
    table, _, _ = run_imazu_variants(navs, imazu_variants(TUNING_VARIANT_SEEDS[first:first + seeds], cases))
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("set", choices=("imazu", "variants", "dense", "tune"))
    parser.add_argument("avoider", nargs="?", choices=tuple(TUNING_GRID), help="for tune: which avoider")
    parser.add_argument("--seeds", type=int, default=2, help="variant seeds (from TUNING_VARIANT_SEEDS)")
    parser.add_argument("--episodes", type=int, default=20, help="dense-traffic validation episodes")
    parser.add_argument("--hybrid", action="store_true", help="also the shipped DQN hybrid")
    parser.add_argument("--first-seed", type=int, default=0, help="for tune: first of the tuning variant seeds")
    parser.add_argument("--cases", type=int, nargs="+", help="for tune: Imazu cases (default all 22)")
    parser.add_argument("--settings", type=int, nargs="+", help="for tune: indices into TUNING_GRID[avoider]")
    parser.add_argument("--only", nargs="+", help="navigators to run (VO, SB-MPC, planner-only, hybrid)")
    parser.add_argument("--csv", help="write the per-episode table here")
    args = parser.parse_args()
    tic = time.perf_counter()
    if args.set == "tune":
        table = run_tuning(args.avoider, args.seeds, args.settings, args.first_seed, args.cases)
    elif args.set == "dense":
        table = run_dense(args.hybrid, args.episodes, only=args.only)
    else:
        table = run_imazu_set(args.hybrid, None if args.set == "imazu" else args.seeds, args.only)
    if args.csv:
        table.to_csv(args.csv, index=False)
    failed = table[~table.success]
    if len(failed):
        print(failed.drop(columns=[c for c in failed.columns if c not in
                                   ("navigator", "case", "variant", "seed", "outcome", "min_distance")]).to_string())
    print(summary(table).to_string(float_format=lambda x: f"{x:.3g}"))
    print(f"{time.perf_counter() - tic:.0f} s")


if __name__ == "__main__":
    main()
