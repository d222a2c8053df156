"""The shipped hybrid in dense traffic on the held-out waterways (issue 13 item 4).

    python benchmarks/unseen_waterways.py --episodes 100 --out build/unseen.jsonl
    python benchmarks/unseen_waterways.py --summary build/unseen.jsonl      # the table of an earlier run

Each held-out map (`rivernav.maps.unseen_map_names`) sails the DQN's evaluation seeds as the sweep engine's
`episode_task` does (the shipped agent unchanged, the paper's 10 vessels, one single-thread MEO-BIT* plan per
episode, seeded by it), at the map's own stream (`mean_current_m_s` in its JSON; the kit's default otherwise).
Tasks of `--per-task` episodes go round the maps, so the first tasks give a first pass over every map; each
finished task is appended to the JSON-lines file at once, so a rerun resumes where the last one stopped.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd

from rivernav.dqn.evaluation import evaluation_seeds
from rivernav.experiments import success_rates
from rivernav.flow import MEAN_CURRENT
from rivernav.maps import load_map, unseen_map_names
from rivernav.sweeps.episodes import agent_identity, episode_task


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


def run(maps, episodes: int, per_task: int, workers: int, out: Path, navigator: str) -> None:
    agent = agent_identity(None)["path"]
    finished = done(out)
    todo = [(c, s) for c, s in tasks(maps, episodes, per_task, navigator)
            if any((c["navigator"], c["map_name"], seed) not in finished for seed in s)]
    print(f"{len(todo)} tasks to run ({len(finished)} episodes already in {out})", flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(workers) as pool:
        futures = {pool.submit(episode_task, condition, seeds, agent): condition for condition, seeds in todo}
        for future in as_completed(futures):
            condition = futures[future]
            with open(out, "a") as f:
                for row in future.result():
                    f.write(json.dumps({**condition, **row}) + "\n")
            print(f"{condition['map_name']}: task done", flush=True)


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
    args = parser.parse_args(argv)
    if args.summary:
        print(summary(args.summary).to_string(index=False))
        return 0
    run(args.maps or unseen_map_names(), args.episodes, args.per_task, args.workers, args.out, args.navigator)
    print(summary(args.out).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
