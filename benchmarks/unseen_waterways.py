"""The shipped hybrid in dense traffic on the held-out waterways (issue 13 item 4).

    python benchmarks/unseen_waterways.py --episodes 100 --out build/unseen.jsonl
    python benchmarks/unseen_waterways.py --summary build/unseen.jsonl      # the table of an earlier run
    python benchmarks/unseen_waterways.py --compare-fix --maps achao chonchi calbuco --episodes 30 \
        --out build/fix.jsonl      # the fusion before and after the circling fix, on validation seeds

Each held-out map (`rivernav.maps.unseen_map_names`) sails the DQN's evaluation seeds as the sweep engine's
`episode_task` does (the shipped agent unchanged, the paper's 10 vessels, one single-thread MEO-BIT* plan per
episode, seeded by it), at the map's own stream (`mean_current_m_s` in its JSON; the kit's default otherwise).
`--compare-fix` sails the DQN's validation seeds (never the evaluation ones) twice from one plan: with the
fusion as it was before the circling fix (`route_when_clear=False`, turns ranked by the unwrapped
|turn - bearing|) and as it is now. Tasks of `--per-task` episodes go round the maps, so the first tasks
give a first pass over every map; each finished task is appended to the JSON-lines file at once, so a rerun
resumes where the last one stopped.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd

from rivernav.dqn.evaluation import evaluation_seeds
from rivernav.flow import MEAN_CURRENT
from rivernav.maps import load_map, unseen_map_names
from rivernav.study.compare import success_rates
from rivernav.study.episode_sweeps import agent_identity, episode_task


def map_condition(name: str, navigator: str = "hybrid") -> dict:
    """The sweep condition of one held-out map: its name and its stream."""
    current = load_map(name).provenance.get("mean_current_m_s", MEAN_CURRENT)
    return {"navigator": navigator, "map_name": name, "mean_current": float(current), "n_obstacles": 10}


def tasks(maps, episodes: int, per_task: int, navigator: str) -> list[tuple[dict, tuple[int, ...]]]:
    """(condition, seeds) per task, round the maps: task k of every map before task k + 1 of any."""
    seeds = evaluation_seeds(episodes)
    chunks = [tuple(seeds[i : i + per_task]) for i in range(0, len(seeds), per_task)]
    return [(map_condition(name, navigator), chunk) for chunk in chunks for name in maps]


def done(out: Path) -> set[tuple[str, str, int]]:
    if not out.is_file():
        return set()
    rows = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    return {(r["navigator"], r["map_name"], r["seed"]) for r in rows}


def sail(task, todo, agent: str, workers: int, out: Path, **labels) -> None:
    """Run `task(condition, seeds, agent)` for each (condition, seeds) on `workers` processes, appending each
    finished task's rows (with its condition and `labels`) to `out`, so an interrupted run resumes."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(workers) as pool:
        futures = {pool.submit(task, condition, seeds, agent): condition for condition, seeds in todo}
        for future in as_completed(futures):
            condition = futures[future]
            with open(out, "a") as f:
                for row in future.result():
                    f.write(json.dumps({**condition, **labels, **row}) + "\n")
            print(f"{condition['map_name']}: task done", flush=True)


def run(maps, episodes: int, per_task: int, workers: int, out: Path, navigator: str) -> None:
    agent = agent_identity(None)["path"]
    finished = done(out)
    todo = [(c, s) for c, s in tasks(maps, episodes, per_task, navigator)
            if any((c["navigator"], c["map_name"], seed) not in finished for seed in s)]
    print(f"{len(todo)} tasks to run ({len(finished)} episodes already in {out})", flush=True)
    sail(episode_task, todo, agent, workers, out)


class UnwrappedErrors:
    """The fusion's route ranking before the fix: the follower's unwrapped |turn - bearing| (see RouteFusion)."""

    def __init__(self, follower):
        self.follower = follower

    def __call__(self, obs):
        return self.follower.turn_errors(obs)


def fix_task(condition: dict, seeds: tuple[int, ...], agent: str) -> list[dict]:
    """Each validation seed sailed from one plan by the fusion before ("before") and after ("after") the fix."""
    from dataclasses import replace

    from rivernav.dqn.agent import DQNAgent
    from rivernav.env import RiverEnv
    from rivernav.study.episode_sweeps import SingleThreadNavigator, split_settings
    from rivernav.study.navigation_runs import episode_routes
    from rivernav.study.profiles import ROOT

    _, env_config, nav_config = split_settings(condition)
    env, grid = RiverEnv(env_config), load_map(env_config.world.map_name)
    dqn = DQNAgent.load(ROOT / agent)
    after = SingleThreadNavigator.from_agent(dqn, env=env, config=nav_config)
    before = SingleThreadNavigator.from_agent(dqn, env=env, config=replace(nav_config, route_when_clear=False))
    before.policy.route_errors = UnwrappedErrors(before.policy.follower)
    rows = []
    for seed, start, goal in episode_routes(grid, seeds, env):
        route = after.plan(grid, start, goal, seed=seed)
        for variant, nav in (("before", before), ("after", after)):
            if route is None:
                rows.append({"variant": variant, "seed": seed, "success": False, "outcome": "no plan"})
                continue
            summary = nav.navigate(grid, start, goal, seed=seed, route=route).summary()
            rows.append({"variant": variant, **{k: v.item() if hasattr(v, "item") else v for k, v in summary.items()
                                                if k != "decision_latency"}})
    return rows


def run_fix_comparison(maps, episodes: int, per_task: int, workers: int, out: Path) -> None:
    from rivernav.dqn.evaluation import validation_seeds

    agent = agent_identity(None)["path"]
    seeds = validation_seeds(episodes)
    chunks = [tuple(seeds[i : i + per_task]) for i in range(0, len(seeds), per_task)]
    finished = done(out)
    todo = [(map_condition(name), chunk) for chunk in chunks for name in maps
            if any(("fix", name, seed) not in finished for seed in chunk)]
    print(f"{len(todo)} tasks to run", flush=True)
    sail(fix_task, todo, agent, workers, out, navigator="fix")


def fix_summary(out: Path) -> pd.DataFrame:
    rows = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    table = pd.DataFrame(rows).drop_duplicates(["variant", "map_name", "seed"])
    return success_rates(table, ["map_name", "variant"])


def summary(out: Path) -> pd.DataFrame:
    rows = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    table = pd.DataFrame(rows).drop_duplicates(["navigator", "map_name", "seed"])
    return success_rates(table, ["navigator", "map_name", "mean_current"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", nargs="*", default=None, help="held-out maps (default: all)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--per-task", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--navigator", default="hybrid")
    parser.add_argument("--out", type=Path, default=Path("build/scratch/unseen_waterways.jsonl"))
    parser.add_argument("--summary", type=Path, default=None, help="print the table of a finished run and stop")
    parser.add_argument("--compare-fix", action="store_true", help="before/after the circling fix, validation seeds")
    args = parser.parse_args(argv)
    if args.compare_fix:
        if not args.summary:
            run_fix_comparison(args.maps or unseen_map_names(), args.episodes, args.per_task, args.workers, args.out)
        print(fix_summary(args.summary or args.out).to_string(index=False))
        return 0
    if args.summary:
        print(summary(args.summary).to_string(index=False))
        return 0
    run(args.maps or unseen_map_names(), args.episodes, args.per_task, args.workers, args.out, args.navigator)
    print(summary(args.out).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
