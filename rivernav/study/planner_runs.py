"""The planner comparison of `rivernav.experiments` as Dask tasks: one task per (map, planner, seed).

Each job plans with counted work, so the routes, lengths and energies equal `run_planner_comparison`'s
in-order run on any number of workers. BIT*, A* and the RRTs time themselves in their process's CPU
seconds, which another worker does not inflate; MEO-BIT* times itself on the wall clock, so its
`time_to_first_s` does see a busy neighbour. Finished jobs are cached in the folder, so an interrupted
comparison resumes.
"""

from __future__ import annotations

import os

import pandas as pd

from rivernav.experiments import planner_job, planner_jobs
from rivernav.flow import MEAN_CURRENT
from rivernav.sweeps.engine import Cell, run_cells


def run_planner_sweep(profile_name, folder: str | os.PathLike, *, mean_current: float = MEAN_CURRENT,
                      clearance: float = 50.0, scheduler: str | None = None, n_workers: int = 2,
                      progress: bool = True) -> pd.DataFrame:
    """`run_planner_comparison`'s table, its jobs run on a local cluster of `n_workers` or on `scheduler`."""
    cells = [Cell(job) for job in planner_jobs(profile_name, mean_current, clearance)]
    results = run_cells(planner_job, {"task": "planner comparison"}, cells, folder, per_task=1,
                        scheduler=scheduler, n_workers=n_workers, progress=progress, desc="planners")
    return pd.DataFrame([row for rows in results for row in rows])
