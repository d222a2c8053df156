"""How close the sweeps' plans come to their wall-clock safety caps (NavigatorConfig.plan_cap_s, replan_cap_s).

    .venv/bin/python benchmarks/plan_caps.py                  # the machine as it is
    .venv/bin/python benchmarks/plan_caps.py --busy 2         # and two extra processes that keep a core busy each

Runs the `quick` sweep's planner-only and hybrid cells (10 and 40 vessels) as the sweep's workers do (one thread,
`episode_task`), timing every plan: its wall seconds, its CPU seconds (the thread's own: what the load does not
change) and the load average. A cap binds when a plan's wall time reaches it; the headroom is cap / worst wall time.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

from rivernav.dqn.evaluation import evaluation_seeds
from rivernav.hybrid import NavigatorConfig
from rivernav.study import episode_sweeps
from rivernav.study.episode_sweeps import CapWatch, agent_identity, episode_task


def timed(records: list):
    """CapWatch.plan, timed: (batches asked, wall s, CPU s) of each plan into `records`."""
    plain = CapWatch.plan

    def plan(self, problem, budget):
        wall, cpu = time.perf_counter(), time.thread_time()
        result = plain(self, problem, budget)
        records.append((budget.batches, time.perf_counter() - wall, time.thread_time() - cpu))
        return result

    return plan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--busy", type=int, default=0, help="extra busy processes (default 0)")
    ap.add_argument("--episodes", type=int, default=2)
    args = ap.parse_args()
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.busy)]
    records: list = []
    CapWatch.plan = timed(records)
    agent = agent_identity(None)["path"]
    seeds = tuple(evaluation_seeds(args.episodes))  # the sweeps' episodes
    try:
        load = []
        for navigator in ("planner-only", "hybrid"):
            for n in (10, 40):
                episode_sweeps._PLANS.clear()  # every cell plans its own first routes, as on a fresh worker
                episode_task({"navigator": navigator, "n_obstacles": n}, seeds, agent)
                load.append(os.getloadavg()[0])
    finally:
        for hog in hogs:
            hog.kill()
    cfg = NavigatorConfig()
    for batches, cap, what in ((cfg.plan_batches, cfg.plan_cap_s, "first plans"),
                               (cfg.replan_batches, cfg.replan_cap_s, "replans")):
        rows = [r for r in records if r[0] == batches]
        if rows:
            wall, cpu = max(r[1] for r in rows), max(r[2] for r in rows)
            print(f"{what} ({batches} batches, cap {cap:g} s): {len(rows)} plans, worst wall {wall:.2f} s, worst "
                  f"CPU {cpu:.2f} s, headroom {cap / wall:.1f}x (wall) {cap / cpu:.0f}x (CPU)")
    print(f"load average (1 min) during the cells: {min(load):.1f}-{max(load):.1f} on {os.cpu_count()} cores, "
          f"{args.busy} extra busy processes")


if __name__ == "__main__":
    main()
