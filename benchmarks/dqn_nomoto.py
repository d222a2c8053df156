"""The sim-to-sim gap of a DQN trained on the Nomoto vessel (issue 23 item 3), beside the shipped one's.

The paper profile's training run (`rivernav.study.profiles.PROFILES["paper"]`: Table 1, 200,000 steps, the same
finalist pick) with one change, `EnvConfig.dynamics = "nomoto"`, one seed. Its shipped finalist then sails
the DQN alone (greedy, no route, no shield) on the 100 held-out evaluation episodes of the paper world on
each rung (`rivernav.study.comparison.dqn_dynamics_episodes`), as benchmarks/dqn_dynamics_gap.py does for the
shipped DQN (trained kinematic):

    python benchmarks/dqn_nomoto.py --seed 0 --checkpoints build/scratch/comparison2/nomoto

Writes data/training_seeds/nomoto/seed_<s>.{json,validation.csv,episodes.csv} (the run, its held-out
success on Nomoto) and data/sweeps/comparison-dqn-nomoto.{csv,json} (the episodes on the three rungs).
A seed whose run JSON exists is not trained again (`--retrain` to do it); a checkpoint alone may be a
stopped run's, so it does not count.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from datetime import UTC, datetime
from functools import partial
from pathlib import Path

from rivernav.dqn import DQNAgent, checkpoint
from rivernav.dqn.seed_runs import SEED_RUNS_DIR, train_seed_run
from rivernav.env import EnvConfig, RiverEnv
from rivernav.study.comparison import dqn_dynamics_episodes, dqn_dynamics_gap
from rivernav.study.profiles import PROFILES
from rivernav.study.shipped import ship_table

TRAINED_ON = "nomoto"  # the rung this DQN learns on (issue 23 item 3: "a DQN trained on Nomoto")
RUNS = SEED_RUNS_DIR / "nomoto"  # data/training_seeds/nomoto/: kept apart from claim 4's kinematic seeds


def finalist(full: Path) -> DQNAgent:
    """The agent with the finalist weights `train` shipped from the full training checkpoint `full`."""
    loop = checkpoint.load(full, kinds=("training",))["loop"]
    weights = {c["step"]: c["weights"] for c in loop["candidates"]}
    agent = DQNAgent.load(full, env=RiverEnv(EnvConfig.from_settings({"dynamics": TRAINED_ON})))
    agent.online.load_state_dict(weights[int(loop["best_step"])])
    return agent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--checkpoints", type=Path, default=Path("build/scratch/comparison2/nomoto"))
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--retrain", action="store_true")
    args = parser.parse_args()
    run = PROFILES["paper"].training
    env = {**run.env, "dynamics": TRAINED_ON}
    full = args.checkpoints / f"seed_{args.seed}.full.pt"
    args.checkpoints.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/dqn_nomoto.py " + " ".join(sys.argv[1:])
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    if args.retrain or not (RUNS / f"seed_{args.seed}.json").is_file():  # a run is done when its JSON is written
        make_env = partial(RiverEnv, EnvConfig.from_settings(env))
        summary = train_seed_run(make_env, run.config, args.seed, RUNS, run.test_episodes, checkpoint_path=full,
                                 command=command, commit=commit, trained_on=TRAINED_ON,
                                 date=datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"))
        print(f"seed {args.seed} on {TRAINED_ON}: held-out success {summary['held_out']['success_rate']:.2f} "
              f"(best step {summary['best_step']}), {summary['train_cpu_minutes']} CPU min of training", flush=True)
    cpu = time.process_time()
    table = dqn_dynamics_episodes(finalist(full), args.episodes)
    ship_table(table, "comparison-dqn-nomoto", command, trained_on=TRAINED_ON, training_seed=args.seed,
               run=f"data/training_seeds/nomoto/seed_{args.seed}.json",
               cpu_minutes=round((time.process_time() - cpu) / 60, 2))
    print(table.groupby("dynamics", sort=False).success.mean().to_string())
    print(dqn_dynamics_gap(table, trained_on=TRAINED_ON).to_string(index=False))


if __name__ == "__main__":
    main()
