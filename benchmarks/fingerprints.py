"""Fingerprints of what the kit computes: a refactor that changes none of them changes no result.

Each fingerprint is the SHA-256 of one family of results, computed with counted work (batches, steps), so a
run on the same machine gives the same digests whatever the load:

- `planner/<key>/<map>`: every registered planner's two routes (down- and upstream) on a map, seed 0, with
  the quick profile's work budget, as the planner comparison plans them
  (`rivernav.study.planner_runs.planner_job`);
- `episode/<navigator>/<regime>`: every registered navigator's episode summaries on two seeds, as a sweep
  task sails them (`rivernav.study.episode_sweeps.episode_task`), in the paper's traffic, dense traffic, noisy
  sensing with the tracker, fairway traffic and on the Nomoto and MMG dynamics;
- `colregs/<navigator>`: the COLREG evaluation's episode rows and the independent checker's verdicts on
  four tuning encounters;
- `dqn/<learner>`: the weights after a short training run of each learner.

    python benchmarks/fingerprints.py --out FILE.json        # write the digests
    python benchmarks/fingerprints.py --check FILE.json      # recompute and name every family that differs
    python benchmarks/fingerprints.py --check FILE.json --only episode/hybrid  # a prefix filter
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

SEEDS = (2000000000, 2000000001)  # the held-out evaluation episodes' first two seeds
MAPS = ("achao", "chonchi")
REGIMES = {
    "paper": {},
    "dense": {"n_obstacles": 40, "obstacle_speed_ratio": 0.3},
    "noisy-tracked": {"n_obstacles": 20, "traffic": {"kind": "paper", "observation_noise": 0.1, "tracking": True}},
    "fairway": {"n_obstacles": 10, "traffic": {"kind": "fairway"}},
    "nomoto": {"dynamics": "nomoto"},
    "mmg": {"dynamics": "mmg"},
}
ENCOUNTERS = 4  # tuning encounters sailed by each COLREG navigator
TRAIN_STEPS = 600  # environment steps of each learner's short run


def digest(value) -> str:
    """SHA-256 of a JSON-able value (arrays as lists, floats exactly as repr prints them)."""
    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        raise TypeError(type(v))
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=plain).encode()).hexdigest()


def planner_prints() -> dict[str, str]:
    from rivernav.planning.registry import PLANNERS
    from rivernav.study.planner_runs import planner_job, planner_jobs

    out = {}
    for job in planner_jobs("quick"):
        for map_name in MAPS if job["seed"] == 0 else ():
            rows = planner_job({**job, "map": map_name})
            rows = [{k: v for k, v in r.items() if k != "time_to_first_s"} for r in rows]
            out[f"planner/{job['planner']}/{map_name}"] = digest(rows)
    assert len(out) == len(PLANNERS) * len(MAPS)
    return out


def episode_prints(agent: str) -> dict[str, str]:
    from rivernav.navigation import NAVIGATORS
    from rivernav.study.episode_sweeps import episode_task

    out = {}
    for key in NAVIGATORS:
        for regime, settings in REGIMES.items():
            rows = episode_task({"navigator": key, **settings}, SEEDS, agent)
            out[f"episode/{key}/{regime}"] = digest(rows)
    return out


def colregs_prints() -> dict[str, str]:
    from rivernav.colregs_runs.evaluation import evaluation_navigators, run_episode
    from rivernav.dqn.agent import DQNAgent
    from rivernav.encounters.sets import load_set
    from rivernav.study.profiles import shipped_agent_path

    agent = DQNAgent.load(shipped_agent_path())
    specs = load_set("tuning")[::50][:ENCOUNTERS]
    out = {}
    for sigma in (0.0, 0.1):
        for name, navigator in evaluation_navigators(agent, sigma).items():
            rows = [run_episode(name, navigator, spec, sigma) for spec in specs]
            out[f"colregs/{name}/sigma{sigma}"] = digest(rows)
    return out


def dqn_prints() -> dict[str, str]:
    from dataclasses import replace

    from rivernav.dqn import DQNConfig
    from rivernav.dqn.training import train
    from rivernav.env import RiverEnv

    out = {}
    for learner in ("numpy", "torch"):
        config = replace(DQNConfig(), total_steps=TRAIN_STEPS, learning_starts=200, learner=learner,
                         eval_interval=0, finalists=0)
        result = train(RiverEnv, config, seed=0, progress=False)
        weights = {k: v.detach().cpu().numpy() for k, v in result.agent.online.state_dict().items()}
        out[f"dqn/{learner}"] = digest(weights)
    return out


def compute(only: str = "") -> dict[str, str]:
    from rivernav.study.profiles import shipped_agent_path

    families = {"planner": planner_prints, "episode": lambda: episode_prints(str(shipped_agent_path())),
                "colregs": colregs_prints, "dqn": dqn_prints}
    prints = {}
    for family, make in families.items():
        if only and not (family.startswith(only) or only.startswith(family)):
            continue
        began = time.process_time()
        prints.update({k: v for k, v in make().items() if k.startswith(only)})
        print(f"{family}: {time.process_time() - began:.0f} CPU s", file=sys.stderr)
    return prints


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", type=Path, help="write the digests to this JSON file (not overwritten)")
    what.add_argument("--check", type=Path, help="compare against this JSON file of digests")
    parser.add_argument("--only", default="", help="a key prefix: compute only these families")
    args = parser.parse_args(argv)
    if args.out and args.out.exists():
        parser.error(f"{args.out} exists; remove it or choose another --out")
    prints = compute(args.only)
    if args.out:
        args.out.write_text(json.dumps(prints, indent=1, sort_keys=True) + "\n")
        print(f"{len(prints)} fingerprints -> {args.out}")
        return 0
    expected = {k: v for k, v in json.loads(args.check.read_text()).items() if k.startswith(args.only)}
    differ = sorted(k for k in expected if prints.get(k) != expected[k])
    missing = sorted(set(prints) - set(expected))
    for key in differ:
        print(f"DIFFERS  {key}")
    for key in missing:
        print(f"NEW      {key}")
    print(f"{len(expected) - len(differ)}/{len(expected)} fingerprints identical")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
