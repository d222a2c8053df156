"""MEO-BIT*: multithreaded, energy-optimised BIT*.

The search is BIT*'s (`bitstar.py`), unchanged: it minimises whatever `problem.cost` is, and with an
`EnergyCost` (current, hull resistance, turning) its heuristic and informed set come from the cost's
admissible `lower_bound`, so the informed set stays correct for energy. What MEO-BIT* adds is *where*
the batch work runs: at each batch start the sampling, the k-d tree queries, the heuristic and true
edge costs and the exact edge collision checks are split into large contiguous chunks and run on a
`concurrent.futures.Executor` (default: a `ThreadPoolExecutor` of `workers - 1` threads beside the
calling one, `workers=2`; the core-affinity `rivernav.scheduler.AffinityExecutor` plugs in, receiving
the work as `kind="compute"` tasks).

What runs in parallel and what the GIL keeps serial: the exact edge collision checks
(`raster.segments_clear`) and the along-track current integral behind the energy edge costs
(`rivernav.track_time`, both directions of an edge from one pass) are compiled loops that hold no GIL
for a whole chunk; `cKDTree.query` and the edge-cache sorts and searches release it inside SciPy and
NumPy; sampling is small NumPy work that mostly holds it. Serial: building the k-d tree, the set
operations on edge keys (`np.unique`, `np.isin`), scattering results into the batch tables, and the
search itself (queue pops, rewiring: sequential by nature). Each job is cut into up to
chunks of decreasing size (`guided_bounds`); the calling thread claims chunks too, so none waits for a pool
thread to wake.

What we measured (`benchmarks/meo_threads.py`, Achao, energy cost): ~77 % of the 1-worker batch stage
is inside the parallel jobs (Amdahl: <= 1.6x on two cores), yet two threads run the batch stage only
1.03-1.17x faster than one, and the jobs themselves 1.05-1.2x (1.34-1.38x over a 40-batch plan). The
same compiled integral run as one long loop per thread scales 1.7-2.1x, so the kernels are not the
limit: a 200-sample batch is ~8 parallel jobs of 1-5 ms with serial glue between them, and on this VM
each hand-off, and each chunk run beside another, costs a good part of what it saves.

Determinism: every row of a job depends only on its own inputs and chunks are concatenated in order,
and sampling is always cut into `SAMPLING_CHUNKS` pieces, each with its own generator spawned from the
planner's, so 1 and 2 workers give the same path for the same seed.

Clock: the default budget clock is **wall time**. CPU time (`time.process_time`) sums all threads, so a
2-thread run would be charged twice for parallel work and could never show a speed-up; wall time is the
honest measure of a parallel planner. Pass `clock="process"` for CPU-time budgets.
"""

from __future__ import annotations

import itertools
import time
import weakref
from concurrent.futures import Executor, ThreadPoolExecutor, wait

import numpy as np

from rivernav.errors import RivernavError
from rivernav.planning.bitstar import BITStar, BITStarConfig
from rivernav.scheduler import submit

# Fewer rows than this run in the calling thread: thread hand-off costs more than it saves (our choice,
# measured: a chunk of cheap rows, e.g. lower bounds, needs ~10^4 rows before the GIL-free kernel time
# dominates the overhead). Heavy rows (edge energies, collision checks, k-NN) pass a smaller `min_rows`.
MIN_PARALLEL_ROWS = 8192


class MEOBITStar(BITStar):
    """BIT* with its batch work on an executor: `MEOBITStar(executor=None, workers=2, seed=0, ...)`.

    workers: threads working on each vectorised job, the calling thread included (`workers - 1` tasks go
    to the executor). executor: any `concurrent.futures.Executor`; None creates a `ThreadPoolExecutor` of
    `workers - 1` threads owned by the planner.
    """

    name = "MEO-BIT*"

    def __init__(self, seed=0, executor: Executor | None = None, workers: int = 2, config: BITStarConfig | None = None,
                 observer=None, **kw):
        if config is None:
            kw.setdefault("clock", "wall")
        super().__init__(seed=seed, config=config, observer=observer, **kw)
        if int(workers) < 1:
            raise RivernavError(f"workers must be a positive number of threads, got {workers}")
        self.workers = int(workers)
        self._mapped_seconds = 0.0
        self._owned = executor is None
        # The calling thread works on every job too, so an owned pool needs one thread fewer than `workers`.
        if executor is None:
            executor = ThreadPoolExecutor(max(self.workers - 1, 1), "meo-bitstar")
        self.executor = executor
        if self._owned:
            weakref.finalize(self, self.executor.shutdown, wait=False)

    def _blocks(self, fn, n: int, min_rows: int | None = None) -> list:
        rows = MIN_PARALLEL_ROWS if min_rows is None else min(min_rows, MIN_PARALLEL_ROWS)
        if self.workers == 1 or n < rows:
            return self._share([lambda: fn(0, n)])  # one job: no helper is woken (timed with the rest)
        bounds = guided_bounds(n, self.workers, rows)
        return self._share([lambda lo=lo, hi=hi: fn(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:])])

    def _share(self, jobs: list) -> list:
        """Run `jobs` (callables) on this thread and `workers - 1` executor tasks; results in job order.

        Each thread claims the next unclaimed job until none is left, and the calling thread works too: a
        pool thread woken from sleep joins late (waking an idle vCPU costs ~0.1-1 ms here, as much as a
        job), so no job waits for it, and a thread on a slow or busy core simply takes fewer jobs.
        """
        tic = time.perf_counter()
        results = [None] * len(jobs)
        claim = itertools.count()  # next() on a count is atomic under the GIL: each job is claimed once

        def work():
            for i in iter(claim.__next__, None):
                if i >= len(jobs):
                    return
                results[i] = jobs[i]()

        helpers = [submit(self.executor, work, kind="compute") for _ in range(min(self.workers, len(jobs)) - 1)]
        try:
            work()
        finally:
            wait(helpers)  # never leave a worker writing into a batch that has moved on
        for f in helpers:
            f.result()  # re-raises a worker's exception
        self._mapped_seconds += time.perf_counter() - tic
        return results

    def _new_search(self, problem):
        self._mapped_seconds = 0.0
        return super()._new_search(problem)

    def _result(self, search):
        result = super()._result(search)
        # Wall seconds inside the chunked (parallelisable) jobs; batch_seconds minus this is the serial glue.
        result.extra["mapped_seconds"] = self._mapped_seconds
        return result


def guided_bounds(n: int, workers: int, min_rows: int) -> list[int]:
    """Chunk boundaries over n rows, each chunk 1 / (2 workers) of the rows left (at least min_rows).

    OpenMP's "guided" schedule: big chunks first (few hand-offs), small ones last, so the thread that
    finishes its last chunk first waits little for the other (equal chunks left it ~half a chunk).
    Results never depend on the chunking.
    """
    bounds = [0]
    while bounds[-1] < n:
        left = n - bounds[-1]
        bounds.append(bounds[-1] + min(left, max(min_rows, -(-left // (2 * workers)))))
    return bounds
