"""MEO-BIT* with 2 worker threads against 1, side by side in one process: the whole plan and the batch stage.

The problem is notebook 04's paper profile (notebooks/profiles/paper/04_meo_bitstar.json): the Achao map
(800 x 800 cells at 25 m), the river current `FlowField.from_map(grid, mean_current=0.5)`, `EnergyCost`,
clearance 0 m, batches of 1000 samples, 8 batches, upstream (the map's goal -> start; `--direction` also
plans downstream). Each run does a fixed amount of work (`Budget(batches=...)`), so 1 and 2 threads do the
same work whatever the machine's speed, and both find the same route (checked).

Two figures per group of runs:

- **End to end** (issue 16 item 3): wall seconds of the whole `plan()` call, first call to return, of
  MEO-BIT* with `lookahead=True` (batch b + 1 prepared on the pool while batch b is searched; the search is
  the only serial part), 1 worker against 2. Printed beside it: the same 2-worker plan against the plain
  1-worker MEO-BIT* (no lookahead), so the lookahead's own work does not flatter the ratio.
- **Batch stage**: plain MEO-BIT*'s `extra["batch_seconds"]` (sampling, k-d tree, edge pass, pricing), 1
  worker against 2, and its whole plan.

The box is shared: each group runs plain-1, lookahead-1, lookahead-2, plain-2 in an order that alternates
(forward, backward), and is bracketed by a calibration (`rivernav.scheduler.parallel_capacity`: the
1-vs-2-thread ratio of a perfectly parallel GIL-free NumPy loop), the smaller of the one before and after.
A group counts as "two free cores" when that ratio is at least `--two-cores` (default 1.8). We print every
group's box and ratios, how many groups had two free cores, and the medians over those; the verdict
(target: end to end >= 1.6x) uses only those groups, and says so when there were none.

On a busy shared box `--wait-free S` waits (polling every 10 s, up to S seconds) for two free cores before
each group and reports how many polls found them: how often two cores were free. The group still counts as
free only if the calibrations around it say so.

Usage: .venv/bin/python benchmarks/meo_threads.py [--reps 12] [--batches 8] [--batch-size 1000]
       [--map achao] [--clearance 0] [--direction up|down|both] [--two-cores 1.8] [--wait-free 0]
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
from rivernav.planning import Budget, MEOBITStar, PlanningProblem
from rivernav.scheduler import parallel_capacity

TARGET = 1.6  # issue 16: whole plan with 2 threads at least 1.6x faster than with 1, two cores free
VARIANTS = (("plain", 1), ("lookahead", 1), ("lookahead", 2), ("plain", 2))


def problems(map_name: str, clearance: float, mean_current: float) -> dict[str, PlanningProblem]:
    grid = load_map(map_name)
    cost = EnergyCost(FlowField.from_map(grid, mean_current=mean_current))
    start, goal = grid.default_start, grid.default_goal
    return {
        "up": PlanningProblem(grid, goal, start, cost=cost, clearance=clearance),
        "down": PlanningProblem(grid, start, goal, cost=cost, clearance=clearance),
    }


def run(problem: PlanningProblem, variant: str, workers: int, batches: int, batch_size: int) -> dict:
    planner = MEOBITStar(seed=0, workers=workers, batch_size=batch_size, lookahead=variant == "lookahead")
    tic = time.perf_counter()
    result = planner.plan(problem, Budget(batches=batches, seconds=600.0))
    wall = time.perf_counter() - tic
    planner.executor.shutdown()
    return {"wall": wall, "batch": result.extra["batch_seconds"], "cost": result.cost, "path": result.path,
            "batches": result.batches}


def group(problem: PlanningProblem, rep: int, batches: int, batch_size: int, before: float) -> tuple[dict, float]:
    """One group of the four runs (order alternating with `rep`), its ratios, and the calibration after it."""
    order = VARIANTS if rep % 2 == 0 else VARIANTS[::-1]
    out = {key: run(problem, *key, batches, batch_size) for key in order}
    after = parallel_capacity()
    p1, p2, l1, l2 = (out[k] for k in (("plain", 1), ("plain", 2), ("lookahead", 1), ("lookahead", 2)))
    same = all(a["cost"] == b["cost"] and np.array_equal(a["path"], b["path"]) for a, b in ((p1, p2), (l1, l2)))
    return {"box": min(before, after), "end_to_end": l1["wall"] / l2["wall"], "vs_plain": p1["wall"] / l2["wall"],
            "batch_stage": p1["batch"] / p2["batch"], "plain_whole": p1["wall"] / p2["wall"],
            "wall_plain1": p1["wall"], "wall_look1": l1["wall"], "wall_look2": l2["wall"], "same": same,
            "cost_plain": p1["cost"], "cost_look": l1["cost"], "batches": l1["batches"]}, after


def wait_for_two_cores(two_cores: float, seconds: float, polls: list) -> float:
    """Poll the box (every 10 s, up to `seconds`) until two cores look free; each poll's ratio goes to `polls`."""
    end = time.monotonic() + seconds
    while True:
        polls.append(parallel_capacity(1))
        if polls[-1] >= two_cores or time.monotonic() >= end:
            return parallel_capacity()
        time.sleep(10.0)


def compare(name: str, problem: PlanningProblem, reps: int, batches: int, batch_size: int,
            two_cores: float, wait_free: float = 0.0) -> list[dict]:
    run(problem, "lookahead", 2, 2, batch_size), run(problem, "plain", 1, 2, batch_size)  # warm up
    rows, box, polls = [], parallel_capacity(), []
    for rep in range(reps):
        if wait_free > 0:
            box = wait_for_two_cores(two_cores, wait_free, polls)
        row, box = group(problem, rep, batches, batch_size, box)
        rows.append(row)
        print(f"  {name} group {rep + 1:2d}: box {row['box']:.2f}x | end to end {row['end_to_end']:.2f}x "
              f"(vs plain 1-worker {row['vs_plain']:.2f}x) | batch stage {row['batch_stage']:.2f}x, plain whole plan "
              f"{row['plain_whole']:.2f}x | walls plain-1 {row['wall_plain1']:.2f} s, lookahead-1 "
              f"{row['wall_look1']:.2f} s, lookahead-2 {row['wall_look2']:.2f} s", flush=True)
    if polls:
        free = sum(p >= two_cores for p in polls)
        print(f"  {name}: waiting for two free cores before each group, {free} of {len(polls)} polls (10 s apart) "
              f"found them (median poll {statistics.median(polls):.2f}x)")
    summarise(name, rows, two_cores)
    return rows


def summarise(name: str, rows: list[dict], two_cores: float) -> None:
    med = statistics.median
    free = [r for r in rows if r["box"] >= two_cores]
    first = rows[0]
    print(f"  {name}: same route and cost on 1 and 2 workers in every group: {all(r['same'] for r in rows)}; "
          f"{first['batches']} batches per run; energy after them: plain {first['cost_plain'] / 1e6:.3f} MJ, "
          f"lookahead {first['cost_look'] / 1e6:.3f} MJ")
    for label, rs in (("all groups", rows), (f"groups with two free cores (box >= {two_cores})", free)):
        if not rs:
            print(f"  {name}, {label}: none")
            continue
        e2e = [r["end_to_end"] for r in rs]
        print(f"  {name}, {label}: {len(rs)} of {len(rows)}; medians: end to end {med(e2e):.2f}x "
              f"(min {min(e2e):.2f}, max {max(e2e):.2f}), vs plain "
              f"1-worker {med(r['vs_plain'] for r in rs):.2f}x, batch stage {med(r['batch_stage'] for r in rs):.2f}x, "
              f"plain whole plan {med(r['plain_whole'] for r in rs):.2f}x; box {med(r['box'] for r in rs):.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reps", type=int, default=12, help="groups of four runs (default 12)")
    parser.add_argument("--batches", type=int, default=8, help="batches per run (default 8, as 04's paper profile)")
    parser.add_argument("--batch-size", type=int, default=1000, help="samples per batch (default 1000)")
    parser.add_argument("--map", default="achao", help="bundled map (default achao)")
    parser.add_argument("--clearance", type=float, default=0.0, help="metres (default 0)")
    parser.add_argument("--mean-current", type=float, default=0.5, help="m/s (default 0.5)")
    parser.add_argument("--direction", choices=("up", "down", "both"), default="up")
    parser.add_argument("--two-cores", type=float, default=1.8, help="calibration ratio that counts as two free cores")
    parser.add_argument("--wait-free", type=float, default=0.0,
                        help="before each group, wait up to this many seconds for two free cores (polling; 0: no wait)")
    args = parser.parse_args()
    if len(os.sched_getaffinity(0)) < 2:
        print("fewer than 2 CPUs available to this process: a thread speed-up cannot show; skipped")
        return
    load = os.getloadavg()
    print(f"MEO-BIT*, 1 vs 2 worker threads: {args.map}, EnergyCost (mean current {args.mean_current:g} m/s), "
          f"clearance {args.clearance:g} m, {args.batches} batches of {args.batch_size} per run, {args.reps} groups; "
          f"load average "
          f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on {os.cpu_count()} CPUs")
    chosen = ("up", "down") if args.direction == "both" else (args.direction,)
    verdicts = []
    for name, problem in problems(args.map, args.clearance, args.mean_current).items():
        if name in chosen:
            rows = compare(name, problem, args.reps, args.batches, args.batch_size, args.two_cores, args.wait_free)
            free = [r["end_to_end"] for r in rows if r["box"] >= args.two_cores]
            verdicts.append(statistics.median(free) if free else float("nan"))
    load = os.getloadavg()
    print(f"  load average at the end {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")
    if any(np.isnan(verdicts)):
        print("  the box never gave this process two free cores around a group: no verdict (rerun when it is idle)")
        return
    verdict = "meets" if min(verdicts) >= TARGET else "misses"
    print(f"  whole plan, 2 workers vs 1, groups with two free cores (median): "
          f"{', '.join(f'{v:.2f}x' for v in verdicts)}; {verdict} the {TARGET}x target")


if __name__ == "__main__":
    main()
