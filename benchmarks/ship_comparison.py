"""Ship the `comparison` sweep's finished cells as data/sweeps/comparison.csv (issue 23 item 3), whole or not.

    python -m rivernav sweep comparison --out build/sweeps/comparison --workers 1    # resumable
    python benchmarks/ship_comparison.py build/sweeps/comparison --started "..." --load "..."

Reads the cell files the engine cached in the folder (only those of the named sweep's cells, one kit version),
lays them out as `run_sweep` does (regime, its settings, the grid, then the episode's fields) and writes the
table with what made it, the cells still missing named in `cells_missing`, so a partial sweep ships as one.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from rivernav.study.named_sweeps import SWEEPS
from rivernav.study.shipped import ship_table
from rivernav.sweeps.engine import canonical


def finished_cells(folder: Path, name="comparison", leave_out=()) -> tuple[pd.DataFrame, list[str], set[str]]:
    """(the rows of `name`'s finished cells, the labels of the missing ones, the kit versions that made them);
    `name`: a named sweep or an `EpisodeSweep` itself (benchmarks/comparison_dense.py)."""
    spec = SWEEPS[name] if isinstance(name, str) else name
    stored = [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]
    by_condition = {canonical(s["condition"]): s for s in stored}
    keys, rows, missing, versions = spec.columns(), [], [], set()
    seeds = [c.seeds for c in spec.cells()][0]
    for label, condition in spec.labelled_conditions():
        cell = by_condition.get(canonical(condition))
        if condition["dynamics"] in leave_out:
            cell = None
        if cell is None or tuple(cell["seeds"]) != tuple(seeds):
            missing.append(f"{label} / {condition['navigator']} / {condition['dynamics']}")
            continue
        versions.add(cell["version"])
        shown = {**condition, "regime": label}
        rows += [{**{k: shown.get(k) for k in keys}, **row} for row in cell["rows"]]
    return pd.DataFrame(rows), missing, versions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--started", default="")
    parser.add_argument("--load", default="")
    parser.add_argument("--leave-out", nargs="*", default=[], metavar="RUNG",
                        help="dynamics rungs whose cached cells ran with a model since changed: not shipped")
    parser.add_argument("--why", default="", help="why those rungs are left out (into the JSON)")
    args = parser.parse_args()
    table, missing, versions = finished_cells(args.folder, leave_out=args.leave_out)
    ship_table(table, "comparison", f"python -m rivernav sweep comparison --out {args.folder} --workers 1; "
               f"python benchmarks/ship_comparison.py {args.folder}", kit_version=sorted(versions),
               episodes_per_cell=SWEEPS["comparison"].episodes, cells=len(SWEEPS["comparison"].conditions()),
               cells_missing=missing, started=args.started, load=args.load,
               left_out={"dynamics": args.leave_out, "why": args.why} if args.leave_out else {})
    print(f"{len(table)} episodes shipped, {len(missing)} cells missing")


if __name__ == "__main__":
    main()
