"""Where BIT*'s CPU time goes: up to the first route, and over a whole time budget (issue 16 item 2).

    .venv/bin/python benchmarks/bitstar_profile.py                    # first route, 3 maps x 15 seeds
    .venv/bin/python benchmarks/bitstar_profile.py --seconds 5 --seeds 2 --maps calbuco

Each part of the planner is wrapped in a CPU-time counter (`time.process_time`) for the measured calls only;
the compiled loops are loaded and each map's validity grids built before any clock, as in
benchmarks/native_ompl.py. First route: for each seed, `setup` (outside the time to first route, as in
native_ompl.py) and then `plan` one batch at a time until a route exists; the table gives each part's median
over seeds (medians of parts need not add up to the median total). With --seconds: one plan of that CPU
budget per seed, each part's share of the plan's time.
Results: benchmarks/results/bitstar_first_route_profile.md.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from native_ompl import problem_for  # noqa: E402

PARTS = (  # (owner module or class path, attribute, label); nested parts are also inside their parents
    ("bitstar.BITStar", "_new_search", "setup (BITStar.setup, before the clock): sampler, cost traits, tree"),
    ("sampling.InformedSampler", "__init__", "- informed sampler"),
    ("bitstar.BITStar", "_draw", "sampling (informed, from water cells)"),
    ("sampling.InformedSampler", "draw_probes", "- the sampler's probe cells (one rng.choice, at its first sample)"),
    ("sampling.InformedSampler", "_first_sample", "- the first sample: probe cells and points from one integers call"),
    ("bitstar.BITStar", "_add_samples", "tree rows for the samples"),
    ("bitstar.BITStar", "_prune", "pruning"),
    ("bitstar_batch.LazyRows", "__init__", "rows filled by the search: bucket grid, arrays, h^ and g^"),
    ("bitstar_batch", "nearest", "k-nearest query (tables filled up front)"),
    ("bitstar_batch", "edge_pass", "compiled edge pass (tables filled up front)"),
    ("bitstar_batch.NeighbourTables", "_price", "edge pricing (cost jobs)"),
    ("bitstar_batch.NeighbourTables", "__init__", "neighbour tables filled up front, total"),
    ("bitstar.BITStar", "_queues", "queue setup"),
    ("bitstar.BITStar", "_search_batch", "search (queues, rows filled on expansion, lazy collision checks)"),
    ("bitstar.BITStar", "_improve", "- improvement (path, time stamp)"),
    ("bitstar.BITStar", "_close_batch", "after the search (cache staging)"),
    ("bitstar.BITStar", "_settle", "settle (path_cost)"),
    ("bitstar.BITStar", "_result", "result"),
)


def instrument(counter: collections.Counter) -> None:
    """Wrap every part in PARTS with a CPU-time counter (parts absent from this version are skipped)."""
    import importlib

    for owner_path, attr, label in PARTS:
        module_name, _, cls = owner_path.partition(".")
        owner = importlib.import_module(f"rivernav.planning.{module_name}")
        owner = getattr(owner, cls) if cls else owner
        fn = getattr(owner, attr, None)
        if fn is None:
            continue

        def timed(*args, _fn=fn, _label=label, **kw):
            tic = time.process_time()
            try:
                return _fn(*args, **kw)
            finally:
                counter[_label] += time.process_time() - tic

        setattr(owner, attr, timed)


def first_route(problem, seed: int, counter: collections.Counter) -> dict:
    from rivernav.planning import Budget
    from rivernav.planning.bitstar import BITStar

    counter.clear()
    planner = BITStar(seed=seed)
    tic = time.process_time()
    planner.setup(problem)  # before plan's clock: in "total", not in "time to first route"
    result = planner.plan(problem, Budget(batches=1))
    while not result.solved:
        result = planner.plan(problem, Budget(batches=1))
    return {**counter, "total": time.process_time() - tic, "time to first route": result.time_to_first,
            "batches": result.batches, "edges checked": result.edges_checked}


def budget_run(problem, seed: int, seconds: float, counter: collections.Counter) -> dict:
    from rivernav.planning import Budget
    from rivernav.planning.bitstar import BITStar

    counter.clear()
    tic = time.process_time()
    result = BITStar(seed=seed).plan(problem, Budget(seconds=seconds))
    return {**counter, "total": time.process_time() - tic, "batches": result.batches,
            "edges checked": result.edges_checked, "cost (cells)": result.cost / problem.grid.resolution}


COUNTS = ("batches", "edges checked", "cost (cells)")


def table(runs: list[dict], share: bool) -> str:
    keys = [k for k in dict.fromkeys(k for r in runs for k in r) if k not in COUNTS]
    keys = sorted(keys, key=lambda k: -np.median([r.get(k, 0.0) for r in runs]))
    total = np.median([r["total"] for r in runs])
    head = "| part | median (ms) | share of the total |" if share else "| part | median (ms) |"
    out = [head, "|---|---|---|" if share else "|---|---|"]
    for k in keys:
        med = np.median([r.get(k, 0.0) for r in runs])
        out.append(f"| {k} | {1e3 * med:.3f} |" + (f" {100 * med / total:.0f} % |" if share else ""))
    for k in COUNTS:
        if k in runs[0]:
            out.append(f"| {k} | {np.median([r[k] for r in runs]):.1f} |" + (" |" if share else ""))
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", nargs="+", default=["achao", "chonchi", "calbuco"])
    ap.add_argument("--seeds", type=int, default=15)
    ap.add_argument("--seconds", type=float, help="profile whole plans of this CPU budget instead")
    args = ap.parse_args()
    from rivernav.planning import Budget
    from rivernav.planning.base import load_compiled_loops
    from rivernav.planning.bitstar import BITStar

    load_compiled_loops()
    counter: collections.Counter = collections.Counter()
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average {load}; "
          f"`python benchmarks/bitstar_profile.py {' '.join(sys.argv[1:])}`")
    problems = {}
    for map_name in args.maps:
        problems[map_name] = problem = problem_for(map_name)
        problem.grid.padded_south_up(problem.clearance), problem.grid.components(problem.clearance)
        BITStar(seed=0).plan(problem, Budget(batches=2))  # warm-up outside the measurements
    instrument(counter)
    for map_name, problem in problems.items():
        if args.seconds:
            runs = [budget_run(problem, s, args.seconds, counter) for s in range(args.seeds)]
        else:
            runs = [first_route(problem, s, counter) for s in range(args.seeds)]
        print(f"\n### {map_name}\n\n{table(runs, share=bool(args.seconds))}", flush=True)

if __name__ == "__main__":
    main()
