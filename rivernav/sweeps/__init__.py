"""The sweep engine on Dask distributed: a grid's cells of seeded tasks, finished cells cached on disk.

    from rivernav.sweeps.engine import Cell, run_cells
    rows = run_cells(task, {"kind": "mine"}, [Cell({"x": 1}, seeds=(0, 1))], "build/sweeps/mine")

`engine`: cells, tasks, the cache, the cluster (a LocalCluster, or a class's scheduler); `notebooks`: one
notebook over a list of parameter values. What runs on it (the navigation, energy and planner sweeps, the
named sweeps and the claims they decide) is `rivernav.study`.
"""

from rivernav.sweeps.engine import Cell, CellCache, RunOptions, connect, kit_version, run_cells
from rivernav.sweeps.notebooks import run_notebook_sweep

__all__ = ["Cell", "CellCache", "RunOptions", "connect", "kit_version", "run_cells", "run_notebook_sweep"]
