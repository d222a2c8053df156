"""Reference solution to exercise 5: longest task first, each to the core that would finish it earliest.

The classic LPT rule (Graham 1969) for heterogeneous cores: sorting big tasks first leaves the small
ones to level out the finishing times. On ties the E-core wins: same finish, a quarter of the power.
"""

import numpy as np

from rivernav.scheduler import COMPUTE, CoreModel


def place(tasks, topology):
    n_p, n_cores = topology.n_p, topology.n_workers
    is_p = np.arange(n_cores) < n_p
    light_speedup = CoreModel().light_speedup
    finish = np.zeros(n_cores)
    cores = np.zeros(len(tasks), dtype=int)
    for i in sorted(range(len(tasks)), key=lambda i: -tasks[i][0]):
        work, kind = tasks[i]
        speed = np.where(is_p, topology.speed_ratio if kind == COMPUTE else light_speedup, 1.0)
        done = finish + work / speed
        best = np.flatnonzero(done <= done.min() + 1e-12)
        core = best[~is_p[best]][0] if (~is_p[best]).any() else best[0]
        cores[i] = core
        finish[core] = done[core]
    return cores.tolist()
