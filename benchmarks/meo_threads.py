"""MEO-BIT*'s batch stage with 2 worker threads against 1, side by side in one process.

The problem is the one issue 3 names: the Achao map (800 x 800 cells at 25 m), the river current
`FlowField.from_map(grid, mean_speed=0.5)`, `EnergyCost`, 50 m clearance, default start -> goal
("down") and back ("up"). Each run does a fixed amount of work (`max_batches`), so the comparison does
not depend on the budget, and reports `extra["batch_seconds"]`: wall seconds in the vectorised batch
work (sampling, k-d tree queries, heuristic and true edge costs, exact collision checks), which is what
MEO-BIT* spreads over its executor. The search itself (queue pops, rewiring) is sequential in both.

Repetitions alternate which worker count goes first (the box is shared, so absolute times drift); we
print medians and the median of the paired ratios 1-worker / 2-worker, and check that both runs found
the same path (chunking is deterministic). Target (issue 3): ratio >= 1.5 on 2 cores. We also print the
share of the 1-worker batch stage spent inside the parallel jobs (`extra["mapped_seconds"]`), the
speed-up Amdahl's law allows with it, and the 1-vs-2 ratio of the jobs alone; and we calibrate the box:
the same 1-vs-2-thread ratio for a perfectly parallel GIL-free NumPy loop. On a box whose cores are busy
with other jobs (see the load average; Linux shares CPU time between sessions, so more threads do not buy
more of it) that ratio, and MEO-BIT*'s with it, falls to ~1. `--batch-size` shows how the ratio grows
with the work per batch (see `meo_bitstar.py` for what we measured and why).

Usage: .venv/bin/python benchmarks/meo_threads.py [--reps 5] [--batches 6] [--map achao] [--direction up]
       [--batch-size 2000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from rivernav import load_map
from rivernav.energy import EnergyCost
from rivernav.flow import FlowField
from rivernav.planning import MEOBITStar, PlanningProblem


def problems(map_name: str, clearance: float) -> dict[str, PlanningProblem]:
    grid = load_map(map_name)
    cost = EnergyCost(FlowField.from_map(grid, mean_speed=0.5))
    start, goal = grid.default_start, grid.default_goal
    return {
        "down": PlanningProblem(grid, start, goal, cost=cost, clearance=clearance),
        "up": PlanningProblem(grid, goal, start, cost=cost, clearance=clearance),
    }


def run(problem: PlanningProblem, workers: int, batches: int, batch_size: int | None = None) -> dict:
    size = {} if batch_size is None else {"batch_size": batch_size}
    planner = MEOBITStar(seed=0, workers=workers, max_batches=batches, **size)
    tic = time.perf_counter()
    result = planner.plan(problem, budget=600.0)
    wall = time.perf_counter() - tic
    planner.executor.shutdown()
    return {"batch": result.extra["batch_seconds"], "mapped": result.extra["mapped_seconds"], "wall": wall,
            "cost": result.cost, "path": result.path}


def compare(name: str, problem: PlanningProblem, reps: int, batches: int, batch_size: int | None = None) -> float:
    run(problem, 2, 1, batch_size), run(problem, 1, 1, batch_size)  # warm up: caches, thread start-up, page faults
    times = {1: [], 2: []}
    walls = {1: [], 2: []}
    jobs = {1: [], 2: []}  # wall seconds inside the parallel jobs themselves
    parallel_share = []  # of the 1-worker batch stage, the part inside chunked jobs
    same = True
    for rep in range(reps):
        order = (1, 2) if rep % 2 == 0 else (2, 1)
        out = {w: run(problem, w, batches, batch_size) for w in order}
        for w in order:
            times[w].append(out[w]["batch"])
            walls[w].append(out[w]["wall"])
            jobs[w].append(out[w]["mapped"])
        parallel_share.append(out[1]["mapped"] / out[1]["batch"])
        same &= out[1]["cost"] == out[2]["cost"] and np.array_equal(out[1]["path"], out[2]["path"])
    ratios = [a / b for a, b in zip(times[1], times[2], strict=True)]
    wall_ratios = [a / b for a, b in zip(walls[1], walls[2], strict=True)]
    job_ratios = [a / b for a, b in zip(jobs[1], jobs[2], strict=True)]
    med = statistics.median
    print(
        f"  {name:4s}: batch stage 1 worker {med(times[1]):.3f} s, 2 workers {med(times[2]):.3f} s, "
        f"ratio {med(ratios):.2f}x (min {min(ratios):.2f}, max {max(ratios):.2f}); whole plan() "
        f"{med(walls[1]):.2f} s vs {med(walls[2]):.2f} s, ratio {med(wall_ratios):.2f}x; "
        f"same path and cost for 1 and 2 workers: {same}"
    )
    share = med(parallel_share)
    print(f"        {share:.0%} of the 1-worker batch stage runs in chunked (GIL-free) jobs; Amdahl's bound for "
          f"2 free cores: {1 / (1 - share + share / 2):.2f}x; the jobs alone: {med(jobs[1]):.3f} s vs "
          f"{med(jobs[2]):.3f} s, ratio {med(job_ratios):.2f}x")
    return med(ratios)


def calibrate(reps: int) -> float:
    """1 vs 2 threads on a perfectly parallel GIL-free NumPy loop: how much parallelism the box offers now."""
    from concurrent.futures import ThreadPoolExecutor

    x = np.random.default_rng(0).random(1 << 15)

    def job():
        for _ in range(400):
            np.sin(x)

    ratios = []
    with ThreadPoolExecutor(2) as pool:
        for _ in range(reps):
            tic = time.perf_counter()
            job(), job()
            serial = time.perf_counter() - tic
            tic = time.perf_counter()
            [f.result() for f in [pool.submit(job), pool.submit(job)]]
            ratios.append(serial / (time.perf_counter() - tic))
    return statistics.median(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reps", type=int, default=5, help="paired repetitions (default 5)")
    parser.add_argument("--batches", type=int, default=6, help="max_batches per run (default 6)")
    parser.add_argument("--map", default="achao", help="bundled map (default achao)")
    parser.add_argument("--clearance", type=float, default=50.0, help="metres (default 50)")
    parser.add_argument("--direction", choices=("up", "down", "both"), default="both")
    parser.add_argument("--batch-size", type=int, default=None, help="samples per batch (default: the planner's)")
    args = parser.parse_args()
    if len(os.sched_getaffinity(0)) < 2:
        print("fewer than 2 CPUs available to this process: a thread speed-up cannot show; skipped")
        return
    load = os.getloadavg()
    print(f"MEO-BIT* batch stage, 1 vs 2 worker threads: {args.map}, EnergyCost, clearance {args.clearance:g} m, "
          f"{args.batches} batches per run, {args.reps} paired reps; load average {load[0]:.1f} "
          f"on {os.cpu_count()} CPUs")
    print(f"  calibration: a perfectly parallel NumPy loop runs {calibrate(args.reps):.2f}x faster on 2 threads "
          "than on 1 right now (2.0x on two free cores)")
    chosen = ("down", "up") if args.direction == "both" else (args.direction,)
    ratios = [compare(name, problem, args.reps, args.batches, args.batch_size)
              for name, problem in problems(args.map, args.clearance).items() if name in chosen]
    verdict = "meets" if min(ratios) >= 1.5 else "misses"
    print(f"  speed-up of the batch stage (median of paired ratios): {', '.join(f'{r:.2f}x' for r in ratios)}; "
          f"{verdict} the 1.5x target; calibration after the runs: {calibrate(args.reps):.2f}x")


if __name__ == "__main__":
    main()
