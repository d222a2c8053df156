"""The DQN hybrid of each training seed and the classical avoiders on claim 4's held-out episodes.

The 100 evaluation episodes of the seed runs (seeds 2000000000..2000000099, `rivernav.dqn.evaluation_seeds`),
each route drawn as the env draws it on Achao with the paper's traffic (`RiverEnv()` defaults), one MEO-BIT*
plan per episode shared by every navigator (cached under --cache, so a later seed reuses it):

    python benchmarks/held_out_navigators.py avoiders                    # VO and SB-MPC (deterministic: one run)
    python benchmarks/held_out_navigators.py hybrid --seeds 3 4 \\
        --checkpoints build/scratch/comparison/seeds                     # seed_<s>.full.pt of training_seeds.py
    python benchmarks/held_out_navigators.py ship                        # the finished groups into data/

Each group (a navigator, or the hybrid with one seed's shipped finalist) is written to --cache when done, so
the job resumes; `ship` writes data/training_seeds/held_out_navigators.csv (one row per episode) for
rivernav.study.seed_stats (data/training_seeds/claim4_rule.md).
"""

from __future__ import annotations

import argparse
import pickle
import time
from pathlib import Path

import pandas as pd

from rivernav.resources import data_path

SHIPPED = data_path("training_seeds") / "held_out_navigators.csv"
COLUMNS = ["navigator", "training_seed", "seed", "success", "outcome", "min_distance", "steps", "cpu_s"]


def _world(cache: Path, episodes: int):
    from rivernav.dqn import evaluation_seeds
    from rivernav.env import RiverEnv, WaypointFollower
    from rivernav.hybrid import HybridNavigator
    from rivernav.maps import load_map
    from rivernav.study.navigation_runs import episode_routes

    env, grid = RiverEnv(), load_map("achao")
    routes = episode_routes(grid, evaluation_seeds(episodes), env)
    plans_file = cache / f"plans_{episodes}.pkl"
    if plans_file.is_file():
        plans = pickle.loads(plans_file.read_bytes())
    else:
        planner = HybridNavigator(WaypointFollower(env.config.world.heading_step_rad), env=env)
        plans = {seed: planner.plan(grid, start, goal, seed=seed) for seed, start, goal in routes}
        plans_file.write_bytes(pickle.dumps(plans))
    return env, grid, routes, plans


def _sail(name: str, nav, training_seed, world) -> pd.DataFrame:
    _, grid, routes, plans = world
    rows = []
    for seed, start, goal in routes:
        cpu = time.process_time()
        record = nav.navigate(grid, start, goal, seed=seed, route=plans[seed])
        summary = record.summary()
        rows.append({"navigator": name, "training_seed": training_seed, "seed": seed, "success": summary["success"],
                     "outcome": summary["outcome"], "min_distance": record.min_clearance_vessel,
                     "steps": summary["steps"], "cpu_s": round(time.process_time() - cpu, 3)})
    return pd.DataFrame(rows, columns=COLUMNS)


def _hybrid(full: Path, env):
    """The hybrid steering with the finalist `train` shipped from the full training checkpoint `full`."""
    from rivernav.dqn import DQNAgent, checkpoint
    from rivernav.hybrid import HybridNavigator

    loop = checkpoint.load(full, kinds=("training",))["loop"]
    weights = {c["step"]: c["weights"] for c in loop["candidates"]}
    agent = DQNAgent.load(full, env=env)
    agent.online.load_state_dict(weights[int(loop["best_step"])])
    return HybridNavigator.from_agent(agent, env=env)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("job", choices=("avoiders", "hybrid", "ship"))
    parser.add_argument("--seeds", type=int, nargs="*", default=[], help="training seeds (hybrid)")
    parser.add_argument("--checkpoints", type=Path, default=Path("build/scratch/comparison/seeds"))
    parser.add_argument("--cache", type=Path, default=Path("build/scratch/comparison/held_out"))
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    if args.job == "ship":
        parts = sorted(args.cache.glob(f"group_*_{args.episodes}.csv"))
        table = pd.concat([pd.read_csv(p) for p in parts], ignore_index=True)
        table.to_csv(SHIPPED, index=False)
        print(table.groupby(["navigator", "training_seed"], dropna=False).success.mean().to_string())
        return
    world = _world(args.cache, args.episodes)
    if args.job == "avoiders":
        from rivernav.avoiders import sbmpc_navigator, velocity_obstacle_navigator

        groups = [("VO", None, lambda: velocity_obstacle_navigator(None, env=world[0])),
                  ("SB-MPC", None, lambda: sbmpc_navigator(None, env=world[0]))]
    else:
        groups = [("hybrid", s, lambda s=s: _hybrid(args.checkpoints / f"seed_{s}.full.pt", world[0]))
                  for s in args.seeds]
    for name, training_seed, make in groups:
        out = args.cache / f"group_{name}_{'-' if training_seed is None else training_seed}_{args.episodes}.csv"
        if out.is_file():
            print(f"{out.name}: done")
            continue
        table = _sail(name, make(), training_seed, world)
        table.to_csv(out, index=False)
        print(f"{name} {training_seed}: success {table.success.mean():.2f}, {table.cpu_s.sum():.0f} CPU s", flush=True)


if __name__ == "__main__":
    main()
