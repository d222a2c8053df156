"""The `comparison` sweep's five navigators and three rungs in the paper's `dense` regime (40 vessels at 0.3x).

The rule, written before it ran: data/sweeps/comparison-dense.rule.md (the `comparison` rule, per rung of this
regime). Same navigators, rungs, episodes per cell and seeds as `python -m rivernav sweep comparison`; only the
regime differs. Cells are cached in --out (the engine's cache: a rerun of the same code resumes), and the
finished ones ship as data/sweeps/comparison-dense.csv, missing cells named in its JSON:

    python benchmarks/comparison_dense.py --out build/sweeps/comparison-dense --workers 2
    python benchmarks/comparison_dense.py --out build/sweeps/comparison-dense --ship-only   # what finished
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rivernav.study.episode_sweeps import EpisodeSweep, run_sweep
from rivernav.study.named_sweeps import CLAIM_REGIMES, SWEEPS
from rivernav.study.shipped import ship_table

NAME = "comparison-dense"
BASE = SWEEPS["comparison"]
SPEC = EpisodeSweep(NAME, grid=BASE.grid, regimes={"dense": CLAIM_REGIMES["dense"]}, episodes=BASE.episodes,
                    per_task=BASE.per_task)


def main() -> None:
    from ship_comparison import finished_cells

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("build/sweeps") / NAME)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ship-only", action="store_true", help="ship the cached cells, run nothing")
    parser.add_argument("--started", default="")
    parser.add_argument("--load", default="")
    args = parser.parse_args()
    if not args.ship_only:
        run_sweep(SPEC, args.out, n_workers=args.workers)
    table, missing, versions = finished_cells(args.out, SPEC)
    ship_table(table, NAME, f"python benchmarks/comparison_dense.py --out {args.out} --workers {args.workers}",
               kit_version=sorted(versions), episodes_per_cell=SPEC.episodes, cells=len(SPEC.conditions()),
               cells_missing=missing, started=args.started, load=args.load, rule=f"data/sweeps/{NAME}.rule.md")
    print(f"{len(table)} episodes shipped, {len(missing)} cells missing")


if __name__ == "__main__":
    main()
