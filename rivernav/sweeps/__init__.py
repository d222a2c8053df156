"""Sweeps on Dask distributed: a grid of conditions and seeds, each cell's episodes as tasks, cells cached on disk.

    from rivernav.sweeps import SWEEPS, run_sweep
    table = run_sweep(SWEEPS["quick"], "build/sweeps/quick")                  # a LocalCluster of 2 workers
    table = run_sweep(SWEEPS["paper"], "sweeps/paper", scheduler="tcp://10.0.0.5:8786")  # a class cluster

`rivernav.sweeps.engine` is the engine (cells, tasks, cache, cluster); `episodes` the navigation sweeps;
`notebooks` one notebook over a list of parameter values; `named` the sweeps the CLI runs by name;
`planners` the planner comparison's jobs as tasks; `compare` two navigators per cell with a
two-proportion test (a tie is not a lead) and their heat map.
"""

from rivernav.sweeps.compare import compare_navigators, two_proportion_test
from rivernav.sweeps.engine import Cell, CellCache, connect, kit_version, run_cells
from rivernav.sweeps.episodes import NAVIGATORS, SETTINGS, EpisodeSweep, episode_task, run_sweep
from rivernav.sweeps.named import SWEEPS, sweep
from rivernav.sweeps.planners import run_planner_sweep

__all__ = ["Cell", "CellCache", "EpisodeSweep", "NAVIGATORS", "SETTINGS", "SWEEPS", "connect", "episode_task",
           "kit_version", "run_cells", "run_planner_sweep", "run_sweep", "sweep", "compare_navigators",
           "two_proportion_test"]
