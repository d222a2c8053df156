"""The sim-to-sim gap of the shipped DQN (trained on the kinematic vessel) on the dynamics ladder (issue 23 item 3).

The DQN alone (greedy, no route, no shield) on the first N held-out evaluation episodes of the paper world on
each rung (`rivernav.study.comparison.dqn_dynamics_episodes`), shipped as data/sweeps/comparison-dqn-dynamics.csv
with what made it beside it; `rivernav.study.comparison.dqn_dynamics_gap` reads it (data/sweeps/comparison.rule.md).

    python benchmarks/dqn_dynamics_gap.py --episodes 100
"""

from __future__ import annotations

import argparse
import time

from rivernav.dqn import DQNAgent
from rivernav.study.comparison import dqn_dynamics_episodes, dqn_dynamics_gap
from rivernav.study.profiles import shipped_agent_path
from rivernav.study.shipped import ship_table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args()
    cpu = time.process_time()
    table = dqn_dynamics_episodes(DQNAgent.load(shipped_agent_path()), args.episodes)
    ship_table(table, "comparison-dqn-dynamics", f"python benchmarks/dqn_dynamics_gap.py --episodes {args.episodes}",
               agent=str(shipped_agent_path().name), cpu_minutes=round((time.process_time() - cpu) / 60, 2))
    print(table.groupby("dynamics", sort=False).success.mean().to_string())
    print(dqn_dynamics_gap(table).to_string(index=False))


if __name__ == "__main__":
    main()
