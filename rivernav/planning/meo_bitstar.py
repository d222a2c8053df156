"""MEO-BIT*: multithreaded, energy-optimised BIT*.

The search is BIT*'s (`bitstar.py`), unchanged: it minimises whatever `problem.cost` is, and with an
`EnergyCost` (current, hull resistance, turning) its heuristic and informed set come from the cost's
admissible `lower_bound`, so the informed set stays correct for energy. What MEO-BIT* adds is *where*
the batch work runs, handed to BIT* as its `work` (a `ThreadedWork`, see `batch_work.BatchWork`): at
each batch start the k-nearest queries (`bitstar_knn`: a KD-tree's answer), the compiled edge pass
(validity, heuristic costs, the useful test, cached or exact collision checks: `batch_edges.edge_pass`),
the true edge costs and the informed-set prefilter run in chunks of rows on a `concurrent.futures.Executor`
(default: a `ThreadPoolExecutor` of `workers - 1` threads beside the calling one, `workers=2`; the
core-affinity `rivernav.scheduler.AffinityExecutor` plugs in, receiving the work as `kind="compute"`
tasks), and the previous batch's cache update runs beside the neighbour grid's build.

What runs in parallel and what the GIL keeps serial: the edge pass, the collision checks inside it and
the along-track current integral behind the energy costs (`rivernav.track_time`) are compiled loops that
hold no GIL for a whole chunk, the k-nearest query's included. Serial in a plain plan:
sampling (small NumPy work that holds the GIL: split over threads it runs slower, not faster), the
neighbour grid's build, the lower bounds of the start and goal, and the search itself (queue pops, rewiring:
sequential by nature), while the second thread waits. Chunks shrink as the work runs out
(`guided_bounds`) and the calling thread claims them too, so no thread waits long for another.

**The lookahead** (`lookahead=True`, see `Lookahead`): batch b + 1's whole preparation (sampling, the
prune mask, the neighbour grid, the edge pass and its pricing) runs on the calling thread while batch b's search
runs on a pool thread; a chunked job's helper task queues behind the search and joins the preparation the
moment the search is done (a helper that never started is cancelled, not waited for). The search is then
the only serial part of the plan, and sampling and the neighbour grid's build, a few per cent of a plan, run beside
it instead of being split. The price: each batch's informed set is the one of the batch before (still
correct, a little less focused), so a lookahead plan is not BIT*'s batch for batch.

How much faster two threads run the whole plan and the batch stage than one is measured by
`benchmarks/meo_threads.py` (and notebooks 04 and 09) on the machine at hand, with the machine's
parallelism calibrated around each run; the profile behind the lookahead is in
benchmarks/results/meo_end_to_end_profile.md, past runs in benchmarks/results/bitstar_history.md.

Determinism: every row of a job depends only on its own inputs and each slot of the batch tables is
written by exactly one chunk, and a prepared batch depends only on the batch number and the search's state
(never on when it ran), so 1 and 2 workers give the same path for the same seed, with or without the
lookahead.

Clock: the default budget clock is **wall time**. CPU time (`time.process_time`) sums all threads, so a
2-thread run would be charged twice for parallel work and could never show a speed-up; wall time is the
honest measure of a parallel planner. Pass `clock="process"` (or a config with that clock) for CPU time;
a config whose clock is None keeps the wall clock.
"""

from __future__ import annotations

import itertools
import time
import weakref
from concurrent.futures import Executor, ThreadPoolExecutor, wait
from typing import NamedTuple

import numpy as np

from rivernav.errors import RivernavError
from rivernav.planning.batch_work import SerialWork
from rivernav.planning.bitstar import BITStar, BITStarConfig, _Batch
from rivernav.planning.bitstar_batch import NeighbourTables
from rivernav.scheduler import submit

# Fewer rows than this run in the calling thread: thread hand-off costs more than it saves (our choice: a
# chunk of cheap rows, e.g. lower bounds, needs ~10^4 rows before the GIL-free kernel time outweighs the
# hand-off). Heavy rows (edge energies, collision checks, k-NN) pass a smaller `min_rows`.
MIN_PARALLEL_ROWS = 8192


class MEOBITStar(BITStar):
    """BIT* with its batch work on an executor: `MEOBITStar(executor=None, workers=2, seed=0, lookahead=False, ...)`.

    workers: threads working on each vectorised job, the calling thread included (`workers - 1` tasks go
    to the executor). executor: any `concurrent.futures.Executor`; None creates a `ThreadPoolExecutor` of
    `workers - 1` threads owned by the planner. lookahead: prepare each next batch while the search of the
    current one runs (see `Lookahead`), so the search is the only serial part of the plan.
    """

    name = "MEO-BIT*"
    default_clock = "wall"  # CPU time would charge parallel work twice: see the module docstring

    def __init__(self, seed=0, executor: Executor | None = None, workers: int = 2, config: BITStarConfig | None = None,
                 observer=None, lookahead: bool = False, **kw):
        super().__init__(seed=seed, config=config, observer=observer, **kw)
        if int(workers) < 1:
            raise RivernavError(f"workers must be a positive number of threads, got {workers}")
        if not isinstance(lookahead, (bool, np.bool_)):
            raise RivernavError(f"lookahead must be True or False, got {lookahead!r}")
        self.workers = int(workers)
        self.lookahead = bool(lookahead)
        owned = executor is None
        # The calling thread works on every job too, so an owned pool needs one thread fewer than `workers`.
        if executor is None:
            executor = ThreadPoolExecutor(max(self.workers - 1, 1), "meo-bitstar")
        self.executor = executor
        if owned:
            weakref.finalize(self, self.executor.shutdown, wait=False)
        self.work = ThreadedWork(executor, self.workers)
        self._prepared: PreparedBatch | None = None
        self._last_batch = np.inf  # batches of the current call end here: no batch beyond it is prepared
        self._search_seconds = 0.0

    def _new_search(self, problem):
        self.work.mapped_seconds = 0.0
        self._prepared, self._search_seconds = None, 0.0
        return super()._new_search(problem)

    def _result(self, search):
        result = super()._result(search)
        # Wall seconds inside the chunked (parallelisable) jobs; batch_seconds minus this is the serial glue.
        result.extra["mapped_seconds"] = self.work.mapped_seconds
        result.extra["search_seconds"] = self._search_seconds  # wall seconds in the batches' searches
        result.extra["lookahead"] = self.lookahead
        return result

    # ----- the lookahead: batch b + 1 prepared while batch b is searched ------------------------
    def _run(self, search, clock, batches):
        self._last_batch = np.inf if batches is None else search.batches + batches
        super()._run(search, clock, batches)

    def _start_batch(self, search):
        if not self.lookahead:
            return super()._start_batch(search)
        prepared, self._prepared = self._prepared or self._prepare(search), None
        tic = time.perf_counter()
        Lookahead.apply(search, prepared, self.config)
        search.samples += len(prepared.new_samples)
        search.edges_checked += prepared.tables.checked
        queues = self._queues(search, prepared.tables)  # as BIT* makes them
        search.batch_seconds += time.perf_counter() - tic
        return _Batch(prepared.tables, queues, prepared.new_samples, prepared.c_best)

    def _search_batch(self, search, batch, clock):
        if not self.lookahead or search.batches + 1 >= self._last_batch:
            return self._timed_search(search, batch, clock)
        if self.workers == 1:  # the same two steps, one after the other
            finished = self._timed_search(search, batch, clock)
            self._prepared = self._prepare(search, ahead=1)
            return finished
        # The search runs on a pool thread while this one prepares the next batch; a chunked job's helper task
        # queues behind the search and joins the preparation as soon as the search is done.
        searching = submit(self.executor, self._timed_search, search, batch, clock, kind="compute")
        try:
            self._prepared = self._prepare(search, ahead=1)
        finally:
            wait([searching])
        return searching.result()

    def _timed_search(self, search, batch, clock) -> bool:
        tic = time.perf_counter()
        try:
            return super()._search_batch(search, batch, clock)
        finally:
            self._search_seconds += time.perf_counter() - tic

    def _prepare(self, search, ahead: int = 0) -> PreparedBatch:
        """Batch `search.batches + ahead`, prepared from what the search knew before the batch before it."""
        tic = time.perf_counter()
        prepared = Lookahead.prepare(search, search.batches + ahead, self.config, self.work)
        search.batch_seconds += time.perf_counter() - tic
        return prepared


class StateSet(NamedTuple):
    """The states a prepared batch's tables are built over (what `NeighbourTables` reads of a tree)."""

    X: np.ndarray
    ids: np.ndarray


class PreparedBatch(NamedTuple):
    """A batch prepared ahead: its prune mask, new samples, and neighbour tables over the states it makes."""

    keep: np.ndarray | None  # states kept by the prune, over the tree's rows before the batch (None: no prune)
    c_best: float  # the best cost the batch's informed set, prune and edge tests use
    new_samples: np.ndarray
    states: StateSet
    tables: NeighbourTables


class Lookahead:
    """Batch b's sampling, prune and edge tables from c_best as it was after batch b - 2, not b - 1.

    BIT* starts batch b from the best cost after batch b - 1, so batch b cannot be prepared before that
    batch's search ends. One batch later, the best cost of the informed set is already known when batch
    b - 1's search starts, and nothing else a batch's preparation reads depends on that search: the samples
    (an rng stream no search touches), which states the prune keeps (their positions and the cost), and the
    neighbour tables (positions, stable ids, lower bounds, the edge cache, which no search writes). So batch
    b is prepared while batch b - 1 is searched. The informed set it samples is the previous batch's, a
    superset of BIT*'s: its samples stay uniform over a set holding every better path, and the edges it
    finds useful include all BIT*'s would (the search re-tests each edge against the current c_best). The
    vertices the prune turns back into samples depend on the tree, so they are chosen when the batch is
    applied, after the search. The prune runs when at least `prune_fraction` of the states can go (BIT*
    also counts the vertices it would demote, which the lookahead cannot know in advance).

    Everything is a function of the batch number and the search's state, never of the threads or of when
    the preparation ran, so 1 and 2 workers give the same route and cost, and a plan resumed in several
    calls gives the plan of one call.
    """

    @staticmethod
    def prepare(search, b: int, config: BITStarConfig, work) -> PreparedBatch:
        c = search.batch_costs[b - 2] if b >= 2 else np.inf
        tree = search.tree
        keep = None
        if config.prune and np.isfinite(c) and c < search.pruned_for:
            search.pruned_for = c
            keep_state = search.sampler.focal_sum(tree.X) < c + _tolerance(c)
            keep_state[:2] = True
            if (~keep_state).sum() >= config.prune_fraction * len(tree):
                keep = keep_state
        new = search.sampler.sample(int(config.batch_size), search.rng, c)
        kept_X, kept_ids = (tree.X, tree.ids) if keep is None else (tree.X[keep], tree.ids[keep])
        states = StateSet(np.concatenate((kept_X, new)),
                          np.concatenate((kept_ids, np.arange(tree.next_id, tree.next_id + len(new)))))
        tables = NeighbourTables(states, search.problem, config, search.sampler, search.cache,
                                 search.edge_costs.traits, c, work)
        return PreparedBatch(keep, c, new, states, tables)

    @staticmethod
    def apply(search, prepared: PreparedBatch, config: BITStarConfig) -> None:
        """Prune the tree as prepared (demoting the vertices it must now) and add the batch's samples."""
        tree, c = search.tree, prepared.c_best
        if prepared.keep is not None:
            h_hat = search.problem.cost.lower_bound(tree.X, np.repeat(tree.X[1:2], len(tree), 0))
            keep_vertex = tree.in_tree() & prepared.keep & (tree.g + h_hat <= c + _tolerance(c))
            keep_vertex[0] = True
            tree.prune(prepared.keep, keep_vertex)
        tree.add_samples(prepared.new_samples)
        if not (np.array_equal(tree.X, prepared.states.X) and np.array_equal(tree.ids, prepared.states.ids)):
            raise RivernavError("a prepared batch does not match the tree it is applied to (a MEO-BIT* bug)")


def _tolerance(c: float) -> float:
    return 1e-9 * max(c, 1.0)  # BIT*'s prune tolerance (`BITStar._prune`)


class ThreadedWork(SerialWork):
    """`BatchWork` on this thread and `workers - 1` tasks of `executor` (submitted as `kind="compute"`)."""

    def __init__(self, executor: Executor, workers: int):
        self.executor, self.workers = executor, workers
        self.mapped_seconds = 0.0  # wall seconds inside shared jobs

    def blocks(self, fn, n: int, min_rows: int | None = None) -> list:
        rows = MIN_PARALLEL_ROWS if min_rows is None else min(min_rows, MIN_PARALLEL_ROWS)
        if self.workers == 1 or n < rows:
            return self.share([lambda: fn(0, n)])  # one job: no helper is woken (timed with the rest)
        bounds = guided_bounds(n, self.workers, rows)
        return self.share([lambda lo=lo, hi=hi: fn(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:])])

    def share(self, jobs: list) -> list:
        """Run `jobs` (callables) on this thread and `workers - 1` executor tasks; results in job order.

        Each thread claims the next unclaimed job until none is left, and the calling thread works too: a
        pool thread woken from sleep joins late (waking an idle vCPU costs about as much as a job), so no
        job waits for it, and a thread on a slow or busy core simply takes fewer jobs.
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
            # A helper not started yet (its thread is busy, e.g. with the lookahead's search) has nothing left to
            # claim: it is cancelled, not waited for (`wait` would wait for its thread to notice). A started one
            # is waited for: never leave a worker writing into a batch that has moved on.
            started = [f for f in helpers if not f.cancel()]
            wait(started)
        for f in started:
            f.result()  # re-raises a worker's exception
        self.mapped_seconds += time.perf_counter() - tic
        return results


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
