"""MEO-BIT*: multithreaded, energy-optimised BIT*.

The search is BIT*'s (`bitstar.py`), unchanged: it minimises whatever `problem.cost` is, and with an
`EnergyCost` (current, hull resistance, turning) its heuristic and informed set come from the cost's
admissible `lower_bound`, so the informed set stays correct for energy. What MEO-BIT* adds is *where*
the batch work runs: at each batch start the sampling, the k-d tree queries, the heuristic and true
edge costs and the exact edge collision checks are split into large contiguous chunks and run on a
`concurrent.futures.Executor` (default a `ThreadPoolExecutor` of 2 workers; the core-affinity
`rivernav.scheduler.AffinityExecutor` plugs in, receiving the chunks as `kind="compute"` work).

What runs in parallel and what the GIL keeps serial: `cKDTree.query` and NumPy's vectorised kernels
(the supercover traversal in `grid.segments_free`; the along-track current integral of `EnergyCost`,
`rivernav.track_time`, which prices both directions of an edge from one pass; the edge-cache sorts and
searches) release the GIL. A chunk is at least `HEAVY_ROWS` edges, and inside it the integral runs in
passes of 2^14 samples of ~35 NumPy calls each. Serial: building the k-d tree, set operations on the
edge keys, scattering results into the batch tables, and the search itself (queue pops, rewiring:
sequential by nature). Measured on Achao with 1 worker (`benchmarks/meo_threads.py`): ~86 % of the batch
stage is inside the chunked jobs, so Amdahl allows ~1.75x on two cores. What we measured is ~1.0x, also
at a moment when the box was idle and a loop of long NumPy calls ran 1.96x faster on two threads: each
of the integral's NumPy calls lasts only ~10-50 us, and every call gives up and takes back the GIL, and
on this VM waking the other thread for the GIL seems to cost about as much as the call. Getting the
speed-up needs fewer, longer GIL-free calls (a compiled kernel, or worker processes).
Determinism: chunks are cut at fixed boundaries and concatenated in order, and each sampling chunk has
its own generator spawned from the planner's, so 1 and 2 workers give the same path for the same seed.

Clock: the default budget clock is **wall time**. CPU time (`time.process_time`) sums all threads, so a
2-thread run would be charged twice for parallel work and could never show a speed-up; wall time is the
honest measure of a parallel planner. Pass `clock="process"` for CPU-time budgets.
"""

from __future__ import annotations

import time
import weakref
from concurrent.futures import Executor, ThreadPoolExecutor

import numpy as np

from rivernav.errors import RivernavError
from rivernav.planning.bitstar import BITStar, BITStarConfig

try:  # the scheduler's helper routes `kind` to executors that understand it
    from rivernav.scheduler import submit as _submit
except ImportError:  # pragma: no cover - the scheduler module is optional for planning

    def _submit(executor, fn, *args, kind="compute"):
        return executor.submit(fn, *args)


# Fewer rows than this run in the calling thread: thread hand-off costs more than it saves (our choice,
# measured: a chunk of cheap rows, e.g. lower bounds, needs ~10^4 rows before the GIL-free kernel time
# dominates the overhead). Heavy rows (edge energies, collision checks, k-NN) pass a smaller `min_rows`.
MIN_PARALLEL_ROWS = 8192
# Sampling is split into this many chunks regardless of the worker count, so results do not depend on it.
SAMPLING_CHUNKS = 4


class MEOBITStar(BITStar):
    """BIT* with its batch work on an executor: `MEOBITStar(executor=None, workers=2, seed=0, ...)`.

    executor: any `concurrent.futures.Executor`; None creates a `ThreadPoolExecutor(workers)` owned by
    the planner. workers: chunks per vectorised job (and threads of the default executor).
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
        self.executor = executor if executor is not None else ThreadPoolExecutor(self.workers, "meo-bitstar")
        if self._owned:
            weakref.finalize(self, self.executor.shutdown, wait=False)

    def _map(self, fn, *arrays, kind: str = "compute", min_rows: int | None = None):
        tic = time.perf_counter()
        n = len(arrays[0])
        threshold = MIN_PARALLEL_ROWS if min_rows is None else min(min_rows, MIN_PARALLEL_ROWS)
        if self.workers == 1 or n < threshold:
            out = fn(*arrays)
        else:
            bounds = np.linspace(0, n, self.workers + 1).astype(int)
            chunks = zip(bounds[:-1], bounds[1:])
            futures = [_submit(self.executor, fn, *(a[lo:hi] for a in arrays), kind=kind) for lo, hi in chunks]
            parts = [f.result() for f in futures]
            if isinstance(parts[0], tuple):
                out = tuple(np.concatenate(p) for p in zip(*parts))
            else:
                out = np.concatenate(parts)
        self._mapped_seconds += time.perf_counter() - tic
        return out

    def _draw(self, search, n: int) -> np.ndarray:
        tic = time.perf_counter()
        search.sampler.candidates(search.best_cost)  # fill the shared cache before the threads read it
        children = search.rng.spawn(SAMPLING_CHUNKS)
        sizes = np.diff(np.linspace(0, n, SAMPLING_CHUNKS + 1).astype(int))
        futures = [
            _submit(self.executor, search.sampler.sample, int(m), rng, search.best_cost, kind="compute")
            for m, rng in zip(sizes, children)
        ]
        out = np.concatenate([f.result() for f in futures])
        self._mapped_seconds += time.perf_counter() - tic
        return out

    def _new_search(self, problem):
        self._mapped_seconds = 0.0
        return super()._new_search(problem)

    def _result(self, search):
        result = super()._result(search)
        # Wall seconds inside the chunked (parallelisable) jobs; batch_seconds minus this is the serial glue.
        result.extra["mapped_seconds"] = self._mapped_seconds
        return result
