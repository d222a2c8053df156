"""`python -m rivernav sweep NAME`: a named sweep on a local cluster or a given Dask scheduler.

    python -m rivernav sweep quick                                  # ~1 minute here, 2 local workers
    python -m rivernav sweep paper --scheduler tcp://HOST:8786      # the class cluster
    python -m rivernav sweep quick --out build/sweeps/mine --workers 1
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rivernav.atomic import atomic_path
from rivernav.errors import RivernavError


def _workers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"--workers takes a whole number >= 1, got {text!r}")
    return n


def add_sweep(sub) -> None:
    from rivernav.study.named_sweeps import SWEEPS

    p = sub.add_parser("sweep", help="run a named sweep of navigation conditions on Dask (cells cached, resumable)",
                       description=run_sweep_command.__doc__)
    p.add_argument("name", choices=sorted(SWEEPS), help="the sweep (rivernav.study.named_sweeps.SWEEPS)")
    p.add_argument("--out", help="folder of the cached cells and the table (default: build/sweeps/NAME)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=_workers, default=2, help="local worker processes (default: 2)")
    p.add_argument("--force", action="store_true", help="replace a cached cell that holds a different result")
    p.set_defaults(run=run_sweep_command)


def run_sweep_command(args) -> int:
    """Run a named sweep: each cell's episodes as Dask tasks, finished cells cached in --out so a rerun
    resumes, then print the success rates per cell and write the episodes to OUT/NAME.csv."""
    from rivernav.resources import output_root
    from rivernav.study.compare import success_rates
    from rivernav.study.episode_sweeps import run_sweep
    from rivernav.study.named_sweeps import sweep

    spec = sweep(args.name)
    out = Path(args.out) if args.out else output_root() / "build" / "sweeps" / spec.name
    if args.scheduler is not None and args.workers != 2:
        raise RivernavError("--workers sizes a local cluster; with --scheduler the cluster's own workers run it")
    print(f"sweep {spec.name}: {len(spec.conditions())} cells x {spec.episodes} episodes, cells cached in {out}")
    table = run_sweep(spec, out, scheduler=args.scheduler, n_workers=args.workers, overwrite=args.force)
    csv = out / f"{spec.name}.csv"
    with atomic_path(csv) as tmp:  # a table is whole or absent
        table.to_csv(tmp, index=False)
    by = (["regime"] if spec.regimes else []) + list(spec.grid)  # a regime's settings: in its label
    print(success_rates(table, by).to_string(index=False))
    print(f"episodes: {csv}")
    return 0
