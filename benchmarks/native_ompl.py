"""Our BIT* against native OMPL (C++ planners, C++ grid checker), side by side in one process.

    .venv/bin/python benchmarks/native_ompl.py                       # 3 maps x 3 seeds x 5 CPU s
    .venv/bin/python benchmarks/native_ompl.py --seeds 5 --maps achao

The native side is benchmarks/native_ompl/worker.cpp linked against Debian's libompl-dev (OMPL 1.5),
built by `make bench` (benchmarks/native_ompl/build.sh) into build/native_ompl/worker; where it is not
built this benchmark says how to build it and stops. Ours runs in this process (the compiled loops and
the map's validity grids built before any clock, as the native checker is built before its clock).

How the runs are ordered and clocked, the same for both sides (`--order blocks`, the default):
* Each planner's seeds on a map run as one block, one run after the other, as OMPL's own Benchmark runs a
  planner's runs: ours in this process, a native planner's in one worker process (`worker plans`, which
  reseeds OMPL and builds its space, problem and planner anew for every seed, so a seed plans what a
  process of its own plans). Each block starts with one warm-up run (seed = --seeds, not measured) that is
  discarded. The block order reverses from one repeat to the next (`--repeats`, default 2), so load that
  drifts during a map's blocks hits both sides alike; medians are over seeds x repeats.
* Each clock covers the solve only: the worker starts its clock after OMPL's `planner->setup()` (space,
  problem definition, planner setup), ours after `BITStar.setup(problem)` (sampler, tree, cost traits, edge
  cache; no random draw: those stay inside the clock). Seeding happens before both clocks.
`--order interleaved --setup-in-clock` is the earlier method (for each seed and map, ours and then each
native planner, each native run its own process, our setup inside our clock), kept to compare the two.

Same problem on both sides: the map's default start and goal, path length as the objective, a point
valid when its cell is free at the clearance (the worker reads `GridMap.blocked(clearance)` exported by
`write_grid`); the worker checks motions every 0.1 cell (OMPL's DiscreteMotionValidator), ours checks
every cell a segment touches. Budgets and times are CPU seconds of the planning process. Writes
benchmarks/results/native_ompl.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
WORKER = ROOT / "build" / "native_ompl" / "worker"
RESULTS = Path(__file__).resolve().parent / "results" / "native_ompl.md"
NATIVE = ["BITstar", "ABITstar", "AITstar", "InformedRRTstar"]
MOTIONS = ("sampled", "exact")
CHECKPOINTS = (0.1, 1.0)  # CPU seconds at which the cost is also reported (besides the budget)
READING = "\n## Reading\n"  # results file: what follows this heading is prose, kept across reruns
BUILD_HINT = "build it with `sh benchmarks/native_ompl/build.sh` (needs g++ and `apt-get install libompl-dev`)"


def native_label(planner: str, motion: str) -> str:
    return f"native {planner}" + ("" if motion == "sampled" else f" {motion}")


def worker_built(worker: Path = WORKER) -> bool:
    return worker.is_file() and os.access(worker, os.X_OK)


def problem_for(map_name: str, clearance: float = 0.0):
    from rivernav.maps import load_map
    from rivernav.planning import PlanningProblem

    grid = load_map(map_name)
    return PlanningProblem(grid, grid.default_start, grid.default_goal, clearance=clearance)


def write_grid(problem, path: Path) -> Path:
    """The worker's grid file: a header line, then one byte per cell (1 = free at the clearance), north row first."""
    grid = problem.grid
    h, w = grid.shape
    numbers = (grid.resolution, *problem.start, *problem.goal)
    header = f"rivernav-grid 1 {h} {w} " + " ".join(repr(float(v)) for v in numbers) + "\n"
    free = (~grid.blocked(problem.clearance)).astype(np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode() + np.ascontiguousarray(free).tobytes())
    return path


def native_check(grid_file: Path, points=(), segments=(), motion: str = "sampled",
                 worker: Path = WORKER) -> tuple[np.ndarray, np.ndarray]:
    """The worker's verdicts on points (N, 2) and segments (M, 4: x1 y1 x2 y2), by its planners' checker."""
    pts, segs = np.asarray(points, dtype=float).reshape(-1, 2), np.asarray(segments, dtype=float).reshape(-1, 4)
    lines = ["p " + " ".join(repr(float(v)) for v in row) for row in pts]
    lines += ["s " + " ".join(repr(float(v)) for v in row) for row in segs]
    proc = subprocess.run([str(worker), "check", str(grid_file), motion], input="\n".join(lines) + "\n",
                          capture_output=True, text=True, check=True)
    out = np.array([c == "1" for c in proc.stdout.split()], dtype=bool)
    return out[: len(pts)], out[len(pts) :]


def run_native(grid_file: Path, planner: str, seed: int, seconds: float, motion: str = "sampled",
               worker: Path = WORKER) -> dict:
    """One native run; `motion` "sampled" checks a state every 0.1 cell (OMPL's default validator), "exact"
    every cell the segment touches (the kit's rule)."""
    proc = subprocess.run([str(worker), "plan", str(grid_file), planner, str(seed), repr(seconds), motion],
                          capture_output=True, text=True, timeout=seconds * 10 + 60)
    if proc.returncode != 0:
        print(f"  ! native {planner} seed {seed} failed: {proc.stderr.strip()[-400:]}", file=sys.stderr)
        return {"solved": False, "ttf": np.inf, "history": [], "path": []}
    run = json.loads(proc.stdout.strip().splitlines()[-1])
    run["ttf"] = np.inf if run["ttf"] is None else run["ttf"]
    return run


def run_native_block(grid_file: Path, planner: str, seeds, seconds: float, motion: str = "sampled",
                     worker: Path = WORKER, warm_up: int | None = None) -> list[dict]:
    """A native planner's runs of `seeds`, one after the other in one worker process (`worker plans`), after a
    discarded run of seed `warm_up` (if given). One run dict per seed, as `run_native` gives them."""
    seeds = list(seeds)
    ran = ([warm_up] if warm_up is not None else []) + seeds
    proc = subprocess.run([str(worker), "plans", str(grid_file), planner, repr(seconds), motion, *map(str, ran)],
                          capture_output=True, text=True, timeout=seconds * 10 * len(ran) + 60)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or len(lines) != len(ran):
        print(f"  ! native {planner} seeds {seeds} failed: {proc.stderr.strip()[-400:]}", file=sys.stderr)
        return [{"solved": False, "ttf": np.inf, "history": [], "path": []} for _ in seeds]
    runs = [json.loads(line) for line in lines[len(ran) - len(seeds):]]
    for run in runs:
        run["ttf"] = np.inf if run["ttf"] is None else run["ttf"]
    return runs


def run_ours(problem, seed: int, seconds: float, setup_in_clock: bool = False) -> dict:
    """Our BIT* for `seconds` of CPU; its setup (`BITStar.setup`) before the clock unless `setup_in_clock`."""
    from rivernav.planning import Budget
    from rivernav.planning.registry import make_planner

    planner = make_planner("BIT*", seed=seed)
    if not setup_in_clock:
        planner.setup(problem)  # as the worker's planner->setup() before its clock
    result = planner.plan(problem, Budget(seconds=seconds))  # a CPU-time benchmark
    return {"solved": bool(result.solved), "ttf": float(result.time_to_first),
            "history": [[float(t), float(c)] for t, c in result.cost_history], "path": result.path.tolist()}


def run_ours_block(problem, seeds, seconds: float, warm_up: int | None = None, setup_in_clock: bool = False):
    """Our runs of `seeds`, one after the other in this process, after a discarded run of seed `warm_up`."""
    if warm_up is not None:
        run_ours(problem, warm_up, seconds, setup_in_clock)
    return [run_ours(problem, seed, seconds, setup_in_clock) for seed in seeds]


def planners_row(planner: str, map_name: str, seed: int, budget: float, clearance: float) -> dict:
    """One native run in benchmarks/planners.py's row format (its `native` rows)."""
    problem = problem_for(map_name, clearance)
    grid_file = write_grid(problem, ROOT / "build" / "native_ompl" / f"{map_name}_c{clearance:g}.grid")
    run = run_native(grid_file, planner, seed, budget)
    return {"solved": bool(run["solved"]), "valid": path_valid(problem, run["path"]), "ttf": float(run["ttf"]),
            "cost_1s": cost_at(run, 1.0), "cost_end": cost_at(run, budget)}


def cost_at(run: dict, seconds: float) -> float:
    """Best cost (metres) reached within `seconds` of CPU time (inf before the first solution)."""
    return min((c for t, c in run["history"] if t <= seconds), default=np.inf)


def path_valid(problem, path) -> bool:
    """The path passes the kit's exact segment check (every cell it touches is free at the clearance)."""
    pts = np.asarray(path, dtype=float).reshape(-1, 2)
    return bool(len(pts) > 1 and problem.grid.segments_free(pts[:-1], pts[1:], problem.clearance).all())


def load_average() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def summarise(rows: list[dict], budget: float) -> list[dict]:
    table = []
    for key in dict.fromkeys((r["map"], r["planner"]) for r in rows):
        sel = [r for r in rows if (r["map"], r["planner"]) == key]
        med = {f"cost_{t:g}": float(np.median([cost_at(r, t) for r in sel])) for t in (*CHECKPOINTS, budget)}
        table.append({"map": key[0], "planner": key[1], "runs": len(sel),
                      "success": float(np.mean([r["solved"] for r in sel])),
                      "valid": float(np.mean([r["valid"] for r in sel if r["solved"]] or [0.0])),
                      "ttf": float(np.median([r["ttf"] for r in sel])), **med})
    return table


def markdown(table: list[dict], args, resolution: dict, conditions: str, reference: dict | None = None) -> str:
    b = f"cost_{args.budget:g}"
    cols = [f"cost_{t:g}" for t in CHECKPOINTS if t < args.budget] + [b]
    runs = f"{args.seeds} seeds" + (f" x {args.repeats} repeats" if args.order == "blocks" else "")
    out = [f"Medians of {runs} per planner and map, {args.budget:g} CPU-s budget, clearance "
           f"{args.clearance:g} m, the map's default start and goal, path length. Costs in cells (metres / "
           f"resolution). `valid`: share of solved runs whose path passes the kit's exact segment check "
           f"(native rows check a state every 0.1 cell along a motion, OMPL's DiscreteMotionValidator, as the "
           f"issue's anchor does; `exact` rows check every cell a motion touches, the kit's rule). {conditions}\n"]
    for map_name in dict.fromkeys(r["map"] for r in table):
        cell = resolution[map_name]
        rows = {r["planner"]: r for r in table if r["map"] == map_name}
        optimum = f" (reference optimum {reference[map_name] / cell:.1f} cells)" if reference else ""
        out.append(f"\n### {map_name}{optimum}\n")
        out.append("| planner | success | valid | first route (CPU ms) | " +
                   " | ".join(f"cost @{c[5:]} s" for c in cols) + " |")
        out.append("|---|---|---|---|" + "---|" * len(cols))
        for r in rows.values():
            out.append(f"| {r['planner']} | {100 * r['success']:.0f} % | {100 * r['valid']:.0f} % | "
                       f"{1e3 * r['ttf']:.3f} | " + " | ".join(f"{r[c] / cell:.1f}" for c in cols) + " |")
    for motion in args.motion:
        out.append(f"\n### Ratios: ours / native with {motion} motion checks (medians as above)\n")
        out.append(f"| map | ours first route | native BIT* | native ABIT* | ours / BIT* first | "
                   f"ours cost @{args.budget:g} s / native BIT* | ours / best native @{args.budget:g} s |")
        out.append("|---|---|---|---|---|---|---|")
        for map_name in dict.fromkeys(r["map"] for r in table):
            out.append(ratio_row(table, map_name, motion, b, resolution[map_name]))
    return "\n".join(out) + "\n"


def ratio_row(table: list[dict], map_name: str, motion: str, b: str, cell: float) -> str:
    rows = {r["planner"]: r for r in table if r["map"] == map_name}
    ours = rows["ours BIT*"]
    nat = {n: rows[native_label(n, motion)] for n in NATIVE if native_label(n, motion) in rows}
    best_name, best = min(nat.items(), key=lambda kv: kv[1][b])
    abit = f"{1e3 * nat['ABITstar']['ttf']:.3f} ms" if "ABITstar" in nat else "-"
    bit = nat.get("BITstar", {"ttf": np.nan, b: np.nan})
    return (f"| {map_name} | {1e3 * ours['ttf']:.3f} ms | {1e3 * bit['ttf']:.3f} ms | {abit} | "
            f"{ours['ttf'] / bit['ttf']:.2f}x | "
            f"{ours[b] / bit[b]:.4f}x | {ours[b] / cell:.1f} / {best[b] / cell:.1f} ({best_name}) = "
            f"{ours[b] / best[b]:.4f}x |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=float, default=5.0, help="CPU seconds per run")
    ap.add_argument("--maps", nargs="+", default=["achao", "chonchi", "calbuco"])
    ap.add_argument("--clearance", type=float, default=0.0, help="metres from land")
    ap.add_argument("--native", nargs="*", default=NATIVE, choices=NATIVE)
    ap.add_argument("--motion", nargs="+", default=["sampled"], choices=MOTIONS,
                    help="native motion checks: sampled = every 0.1 cell (the issue's setting), exact = the kit's rule")
    ap.add_argument("--order", choices=("blocks", "interleaved"), default="blocks",
                    help="blocks: each planner's seeds in a row after a discarded warm-up, block order reversed "
                         "each repeat; interleaved: the earlier method, ours then each native planner per seed")
    ap.add_argument("--repeats", type=int, default=2, help="with --order blocks: passes over the seeds")
    ap.add_argument("--setup-in-clock", action="store_true",
                    help="our BIT*'s setup inside its clock (the earlier method; the worker's setup is outside)")
    ap.add_argument("--worker", type=Path, default=WORKER)
    ap.add_argument("--out", type=Path, default=RESULTS, help="markdown table ('-' for none)")
    ap.add_argument("--runs", type=Path, help="also write every run (history, path) as JSON here")
    args = ap.parse_args()
    if not worker_built(args.worker):
        print(f"native OMPL benchmark skipped: no worker at {args.worker}; {BUILD_HINT}")
        return
    from rivernav.planning.base import load_compiled_loops

    load_compiled_loops()
    from rivernav.planning import reference_optimum

    problems, grid_files, reference, rows = {}, {}, {}, []
    scratch = ROOT / "build" / "native_ompl"
    for map_name in args.maps:
        problems[map_name] = p = problem_for(map_name, args.clearance)
        p.grid.padded_south_up(p.clearance), p.grid.components(p.clearance)  # before ours' clock, as the worker's
        reference[map_name], _ = reference_optimum(p)  # the shortest collision-free path, for scale
        grid_files[map_name] = write_grid(p, scratch / f"{map_name}_c{args.clearance:g}.grid")
    run_ours(problems[args.maps[0]], 0, min(0.2, args.budget))  # compiles and loads outside the measurements
    started, load_before, wall0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), load_average(), time.time()
    measure = in_blocks if args.order == "blocks" else interleaved
    for run in measure(args, problems, grid_files):
        run["valid"] = path_valid(problems[run["map"]], run["path"])
        rows.append(run)
        cell = problems[run["map"]].grid.resolution
        print(f"  seed {run['seed']} {run['map']:8s} {run['planner']:24s} ttf={1e3 * run['ttf']:.3f} ms "
              f"cost@{args.budget:g}={cost_at(run, args.budget) / cell:.1f} valid={run['valid']}", flush=True)
    conditions = (f"Run {started}, {time.time() - wall0:.0f} s wall, on a shared 2-core machine (load average "
                  f"{load_before} before, {load_average()} after); OMPL {ompl_version(args.worker)}; "
                  f"command: `python benchmarks/native_ompl.py {' '.join(sys.argv[1:])}`.")
    resolution = {m: p.grid.resolution for m, p in problems.items()}
    text = markdown(summarise(rows, args.budget), args, resolution, conditions, reference)
    print("\n" + text)
    if args.runs:
        args.runs.write_text(json.dumps(rows, default=float))
    if str(args.out) != "-":
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("## Our BIT* against native OMPL\n\n" + text + kept_reading(args.out))
        print(f"written to {args.out}")


def in_blocks(args, problems: dict, grid_files: dict):
    """Each planner's seeds as a block after a discarded warm-up (seed `args.seeds`); block order reversed each
    repeat. Yields one run dict per measured run, with its map, planner, seed and repeat."""
    seeds, warm = range(args.seeds), args.seeds
    for repeat in range(args.repeats):
        for map_name in args.maps:
            blocks = [("ours BIT*", lambda m=map_name: run_ours_block(problems[m], seeds, args.budget, warm,
                                                                        args.setup_in_clock))]
            blocks += [(native_label(n, mo), lambda m=map_name, n=n, mo=mo:
                        run_native_block(grid_files[m], n, seeds, args.budget, mo, args.worker, warm))
                       for mo in args.motion for n in args.native]
            for name, block in blocks if repeat % 2 == 0 else blocks[::-1]:
                for seed, run in zip(seeds, block()):
                    yield {**run, "map": map_name, "planner": name, "seed": seed, "repeat": repeat}


def interleaved(args, problems: dict, grid_files: dict):
    """The earlier order: for each seed and map, ours and then each native planner (a process per run)."""
    for seed in range(args.seeds):
        for map_name in args.maps:
            jobs = [("ours BIT*", lambda m=map_name, s=seed: run_ours(problems[m], s, args.budget,
                                                                      args.setup_in_clock))]
            jobs += [(native_label(n, mo), lambda m=map_name, s=seed, n=n, mo=mo:
                      run_native(grid_files[m], n, s, args.budget, mo, args.worker))
                     for mo in args.motion for n in args.native]
            for name, job in jobs:
                yield {**job(), "map": map_name, "planner": name, "seed": seed, "repeat": 0}


def kept_reading(out: Path) -> str:
    """The results file's hand-written part (from its `## Reading` heading on), kept when the table is rewritten."""
    text = out.read_text() if out.is_file() else ""
    return text[text.index(READING):] if READING in text else ""


def ompl_version(worker: Path) -> str:
    """The libompl the worker links (its soname's version, e.g. 1.5.2)."""
    try:
        out = subprocess.run(["ldd", str(worker)], capture_output=True, text=True).stdout
        lib = next(line.split("=>")[1].split()[0] for line in out.splitlines() if "libompl" in line)
        return Path(os.path.realpath(lib)).name.removeprefix("libompl.so.")
    except (OSError, StopIteration, IndexError):
        return "(version unknown)"


if __name__ == "__main__":
    main()
