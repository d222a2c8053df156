"""BIT* (Batch Informed Trees): Gammell, Srinivasa and Barfoot, ICRA 2015 / IJRR 2020, as OMPL builds it.

BIT* searches a growing random geometric graph in order of estimated solution cost. Each *batch* adds
samples drawn from the informed set (points that could still improve the best solution), then runs an
A*-like search: a vertex queue ordered by g(v) + h^(v) feeds an edge queue ordered strictly
lexicographically by [g(u) + c^(u,v) + h^(v), g(u) + c^(u,v), g(u)]. Edges pass layered cheap tests
(the batch ends once the best key cannot beat c_best; skip if g(u) + c^ >= g(v); compute the true cost
and re-test) before their collision result is used; a vertex already in the tree is rewired when the
edge improves it, and the gain propagates to its descendants. When a batch starts, the tree and samples
are pruned to the informed set (only when >= 5 % can go, as OMPL does).

The pieces follow the algorithm's (and OMPL's) parts: the implicit graph of a batch is
`bitstar_batch.NeighbourTables`, the search of a batch (queues, cheap tests, rewiring, propagation) one compiled
loop (`bitstar_loop`, driven by `bitstar_search.CompiledQueues`), the tree (states, pruning) `bitstar_tree.Tree`;
this module runs the batches and keeps the best solution. The same algorithm in plain Python, one step of the
paper per method, is `bitstar_reference.ReferenceBITStar` (the test oracle and the teaching view). Who runs the batch's
row-parallel work is handed in as an object (`planner.work`, a `batch_work.BatchWork`): BIT* runs it in
the calling thread, MEO-BIT* on its threads.

Where this kit differs from OMPL, and why:

* **Batched work.** Within a batch the set of states is fixed, so all k-nearest neighbourhoods come
  from one compiled query (`bitstar_knn`: a bucket grid; a k-d tree's answer, ties by index), and one
  compiled pass over the n x k neighbour table (`batch_edges`)
  gives every edge its heuristic cost and whether it could still help (g^(u) + c^(u,v) + h^(v) < c_best).
  For a cost it must price (not its own lower bound, e.g. energy) the pass also gives each such edge its
  collision result and turn-free true cost: looked up in a cache kept across batches (`edge_cache`), or
  checked exactly and priced now, once per undirected edge, in one vectorised call for the batch. For
  a cost whose lower bound is exact (length) nothing needs pricing, and the collision results are left
  to the search, which looks an edge up in the cache or checks it when it first reads it, as OMPL's BIT*
  does (`lazy_checks`): a batch then checks the edges its search reaches, not the whole table. Searched in
  one thread, such a batch also finds a state's neighbours only when the search first expands it
  (`lazy_rows`, `bitstar_batch.LazyRows`), as OMPL's BIT* does: the same rows where the search reads them.
  The cheap tests run, in order, at pop time.
* **The search is compiled** (`bitstar_loop`): the queues, the cheap tests, rewiring and propagation
  run as one loop that returns to Python only at an improvement (to stamp its time), for the clock, to
  grow its arrays, to record the queue for an observer, and to price a turn that is not rate x angle
  through the cost's own `segment_costs`. Observed or not, every batch is searched by that loop.
* **Samples come from water cells directly** (`sampling.InformedSampler`), and the r-disc radius uses
  the informed water's area, not the map's.
* **Turning costs.** With a cost that charges for turning, c(u, v) depends on u's parent (the `prev`
  of `segment_costs`). An edge is costed with u's current parent when it is popped; when a vertex is
  rewired, the edges to its children are re-costed with the new parent and the change propagates
  exactly through the subtree. Such a rewire can make a descendant dearer, so the best path is kept
  apart from the tree and its reported cost is always `cost.path_cost(path)`: it never increases.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rivernav.errors import RivernavError
from rivernav.planning.base import (
    Budget,
    PlanningProblem,
    PlanResult,
    Status,
    Stopwatch,
    check_clock,
    check_seed,
    load_compiled_loops,
)
from rivernav.planning.batch_work import BatchWork, SerialWork
from rivernav.planning.bitstar_batch import (
    EdgeCosts,
    LazyRows,
    NeighbourTables,
    TableOptions,
    cost_traits,
    rows_by_search,
)
from rivernav.planning.bitstar_search import DONE, IMPROVED, CompiledQueues
from rivernav.planning.bitstar_tree import Incumbent, Tree
from rivernav.planning.edge_cache import EdgeCache
from rivernav.planning.knn_memo import KnnMemo
from rivernav.planning.sampling import InformedSampler
from rivernav.planning.search_prices import kernel as pricing_kernel


@dataclass
class BITStarConfig:
    """BIT*'s knobs. Defaults follow OMPL's BITstar unless noted."""

    batch_size: int = 200  # samples per batch; our choice (OMPL: 100): the batch's k-nearest query and tables cover
    # every state, so fewer, larger batches cost less per sample, while the first batch's size sets the time to
    # a first route (runs: benchmarks/results/bitstar_history.md and bitstar_first_route_profile.md).
    rewire_factor: float = 1.1  # OMPL's default; scales the RGG k or radius above its asymptotic minimum
    neighbours: str = "k"  # "k": k-nearest, k = ceil(rf (e + e/d) log n) (OMPL default); "radius": r-disc
    max_radius_neighbours: int = 64  # r-disc cap on neighbours per state; our choice, bounds the batch work
    prune: bool = True  # prune tree and samples to the informed set when a batch starts (OMPL default)
    prune_fraction: float = 0.05  # only prune if at least this fraction can go (OMPL's pruneThresholdFraction)
    clock: str | None = None  # "process" (CPU seconds of all threads, as OMPL benchmarks) or "wall"; None: the
    # planner's own (BIT*: process, MEO-BIT*: wall). The budget's seconds and the reported times use it.
    # Convergence stop (our choice; OMPL has none): a call ends early once the best cost has improved by no
    # more than `stall_tol` (relative) over the last `stall_batches` batches, counted in batches, so it stops
    # at the same batch on any machine. 50 batches is more than any plan of the paper's experiments runs
    # (the hybrid's 20, notebook 04's 8, the tests' <= 12), so their numbers do not depend on it. None: off.
    stall_batches: int | None = 50
    stall_tol: float = 1e-4

    def __post_init__(self):
        whole = isinstance(self.batch_size, (int, np.integer)) and not isinstance(self.batch_size, bool)
        if not whole or self.batch_size < 1:
            raise RivernavError(f"batch_size must be a positive whole number of samples, got {self.batch_size!r}")
        if not self.rewire_factor > 0:
            raise RivernavError(f"rewire_factor must be > 0 (OMPL uses 1.1), got {self.rewire_factor}")
        if self.neighbours not in ("k", "radius"):
            raise RivernavError(f"neighbours must be 'k' (k-nearest) or 'radius' (r-disc), got {self.neighbours!r}")
        if self.stall_batches is not None and (isinstance(self.stall_batches, bool) or
                                               not isinstance(self.stall_batches, int) or self.stall_batches < 1):
            raise RivernavError(f"stall_batches must be a positive whole number of batches or None (no convergence "
                                f"stop), got {self.stall_batches!r}")
        if not (np.isfinite(self.stall_tol) and self.stall_tol >= 0):
            raise RivernavError(f"stall_tol must be a finite relative improvement >= 0, got {self.stall_tol}")
        if not 0 <= self.prune_fraction < 1:
            raise RivernavError(f"prune_fraction must lie in [0, 1), got {self.prune_fraction}")
        if self.clock is not None:
            check_clock(self.clock)


@dataclass
class BatchSnapshot:
    """What one batch did, for drawing BIT* batch by batch (recorded only when a planner has an observer)."""

    batch: int
    samples: np.ndarray  # (M, 2) states not in the tree when the batch ended
    new_samples: np.ndarray  # (B, 2) the samples this batch drew from the informed set
    tree_edges: np.ndarray  # (E, 2, 2) parent -> child segments of the tree
    c_best: float  # best cost when the batch ended (inf: none yet)
    c_best_at_start: float  # the informed set this batch sampled from
    foci: tuple[np.ndarray, np.ndarray]  # start and goal
    edges_popped: int  # edges taken from the queue during the batch
    queue_peak: int  # most edges waiting in the queue at once
    queued_edges: np.ndarray  # (Q, 2, 2) up to 500 best edges still queued when the first edge was popped


@dataclass
class _Search:
    """All state of one search, kept between `plan` calls so a second call resumes it."""

    problem: PlanningProblem
    sampler: InformedSampler
    rng: np.random.Generator
    tree: Tree  # the states and the tree over them
    edge_costs: EdgeCosts  # true edge costs, turns included (from the cost's traits, probed once)
    cache: EdgeCache = field(default_factory=EdgeCache)  # collision results and turn-free costs, per edge
    knn_memo: KnnMemo = field(default_factory=KnnMemo)  # the last batch's k-nearest rows, carried to the next
    best: Incumbent = field(default_factory=Incumbent)  # c_best and its path
    pruned_for: float = np.inf
    elapsed: float = 0.0
    samples: int = 0
    batches: int = 0
    batch_costs: list = field(default_factory=list)  # best cost after each batch, for the convergence stop
    stopped: str = ""  # why the last call ended: "batches", "seconds", "stalled"
    edges_checked: int = 0
    batch_seconds: float = 0.0  # wall seconds spent in the vectorised batch work (sampling, kNN, costs, checks)


@dataclass
class _Batch:
    """One batch: its implicit graph (neighbour tables) and the compiled search of it."""

    tables: NeighbourTables
    queues: CompiledQueues
    new_samples: np.ndarray  # (B, 2) the samples this batch drew
    c_best_at_start: float  # the informed set the batch sampled from


class BITStar:
    """BIT* behind the planner protocol: `BITStar(seed=0).plan(problem, Budget(batches=20)) -> PlanResult`.

    `observer`, if given, is called with a `BatchSnapshot` after every batch (for teaching figures;
    the algorithm itself draws nothing). Calling `plan` again with the same problem resumes the search.

    `setup(problem)` does the problem's seed-independent preparation (the sampler, tree, cost traits, edge cache
    and search state; no random draw) before any clock, as OMPL's `Planner::setup()` does before `solve()`;
    `plan` calls it when it has not been done for that problem, so `setup` then `plan` plans what `plan` alone
    plans. Setting up or planning another problem replaces the search (a re-setup; the seed's stream starts afresh).
    """

    name = "BIT*"
    default_clock = "process"
    default_budget = Budget(batches=20)
    # Lazy collision checks (exact costs): the search looks an edge's collision result up in the
    # cache, or checks it, when it first reads it, as OMPL's BIT* does, instead of the edge pass resolving every
    # useful edge of the table up front. False: the pass resolves them (as it always does for costs it prices).
    lazy_checks = True
    # Rows filled by the search (lazy checks, an exact bound proportional to length, the search's own thread):
    # a state's neighbours are found when the search first expands it (`bitstar_batch.LazyRows`), as OMPL's
    # BIT* does, instead of for every state up front. Same rows where the search reads them, same results.
    lazy_rows = True
    # Prices left to the search (a priced cost with a compiled kernel, `search_prices`; tables built
    # by this planner for the batch it searches next): the search prices an edge when it first needs its price,
    # bit for bit as the edge pass's up-front pricing would, instead of every useful unpriced edge up front.
    search_prices = True
    # k-nearest rows carried from batch to batch (`knn_memo`) for tables filled up front: a batch without a prune
    # offers the old rows only its new samples and queries only the new rows. The same rows as a fresh query.
    carry_rows = True

    def __init__(self, seed: int | np.random.Generator = 0, config: BITStarConfig | None = None, observer=None, **kw):
        if "max_batches" in kw:
            raise RivernavError(f"max_batches is part of the budget now: {type(self).__name__}(seed=...).plan(problem, "
                                f"Budget(batches={kw['max_batches']}, seconds=cap))")
        if config is not None and kw:
            raise RivernavError("pass either config=BITStarConfig(...) or keyword options, not both")
        self.config = config if config is not None else BITStarConfig(**kw)
        self.seed = check_seed(seed)
        self.clock = self.config.clock or self.default_clock
        self.observer = observer
        self.work: BatchWork = SerialWork()  # who runs the batch's row-parallel work (MEO-BIT*: its threads)
        self._search: _Search | None = None
        # The generator a search draws from, seeded here, with the planner, as OMPL seeds its planners before
        # `solve`; each new search starts the seed's stream afresh (a second problem seeds a new generator).
        seeded = not isinstance(self.seed, np.random.Generator)
        self._fresh_rng = (self.seed, np.random.default_rng(self.seed)) if seeded else None

    # ----- protocol -------------------------------------------------------------------------------
    def plan(self, problem: PlanningProblem, budget: Budget | float | None = None) -> PlanResult:
        """Search for `budget` (default `default_budget`): its batches, capped by its seconds on `self.clock`."""
        budget = Budget.of(self.default_budget if budget is None else budget)
        budget.work_for("batches", self.name)
        load_compiled_loops()  # once per process, before the clock: JIT compilation is not planning
        clock = budget.stopwatch(self.clock)
        if not self.is_setup_for(problem):
            if problem.trivial:
                return self._trivial(problem)
            if not problem.reachable:
                extra = self._extra_unreachable()
                return PlanResult(self.name, Status.UNREACHABLE, elapsed=clock.elapsed(), extra=extra)
            self._search = self._new_search(problem)
        search = self._search
        self._run(search, clock, budget.batches)
        search.elapsed += clock.elapsed()
        return self._result(search)

    @property
    def best_path(self) -> np.ndarray:
        """The best path found so far (a copy; empty before the first solution or the first `plan`)."""
        return np.empty((0, 2)) if self._search is None else self._search.best.path.copy()

    # ----- setup ----------------------------------------------------------------------------------
    def setup(self, problem: PlanningProblem) -> None:
        """Prepare the search of `problem` without drawing from the generator (OMPL's `setup()`, before the clock).

        A no-op when this planner is already set up for (or searching) this problem object; another problem
        replaces the search. Trivial and unreachable problems need no search: `plan` answers them directly.
        """
        load_compiled_loops()
        if self.is_setup_for(problem) or problem.trivial or not problem.reachable:
            return
        self._search = self._new_search(problem)

    def is_setup_for(self, problem: PlanningProblem) -> bool:
        """Whether the planner holds a search of this very problem object (set up, or resumed by `plan`)."""
        return self._search is not None and self._search.problem is problem

    def _new_search(self, problem: PlanningProblem) -> _Search:
        if isinstance(self.seed, np.random.Generator):
            rng = self.seed
        else:
            fresh, self._fresh_rng = self._fresh_rng, None
            rng = fresh[1] if fresh is not None and fresh[0] == self.seed else np.random.default_rng(self.seed)
        # rng=None: the sampler draws its probe cells at its first sample, inside `plan`'s clock, first in the stream
        sampler = InformedSampler(problem.grid, problem.clearance, problem.cost, problem.start, problem.goal, None,
                                  mapper=self.work.map)
        tree = Tree(problem.start, problem.goal)
        traits = cost_traits(problem.cost, tree.X[:2])
        return _Search(problem=problem, sampler=sampler, rng=rng, tree=tree, edge_costs=EdgeCosts(problem.cost, traits))

    def _trivial(self, problem: PlanningProblem) -> PlanResult:
        path = np.array([problem.start], dtype=float)
        return PlanResult(
            self.name, Status.SOLVED, path=path, cost=0.0, length=0.0, energy=0.0, time_to_first=0.0,
            cost_history=[(0.0, 0.0)],
        )

    def _extra_unreachable(self) -> dict:
        return {"reason": "start and goal lie in different bodies of water at this clearance"}

    def _draw(self, search: _Search, n: int) -> np.ndarray:
        return search.sampler.sample(n, search.rng, search.best.cost)

    # ----- batches ---------------------------------------------------------------------------------
    def _run(self, search: _Search, clock: Stopwatch, batches: int | None) -> None:
        """Run batches until `batches` more are done, the clock's cap binds or the best cost stalls."""
        end = np.inf if batches is None else search.batches + batches
        while True:
            search.stopped = ("stalled" if self._stalled(search) else "batches" if search.batches >= end
                              else "seconds" if clock.exhausted() else "")
            if search.stopped:
                return
            batch = self._start_batch(search)
            finished = self._search_batch(search, batch, clock)
            self._close_batch(search, batch)
            self._settle(search)
            search.tree.mark_expanded(batch.queues.expanded)
            if self.observer is not None:
                self.observer(self._snapshot(search, batch))
            search.batches += 1
            search.batch_costs.append(search.best.cost)
            if not finished:
                search.stopped = "seconds"
                return

    def _stalled(self, search: _Search) -> bool:
        """The best cost improved by at most `stall_tol` (relative) over the last `stall_batches` batches."""
        n, costs = self.config.stall_batches, search.batch_costs
        if n is None or len(costs) <= n or not np.isfinite(costs[-1]):
            return False
        return costs[-1 - n] - costs[-1] <= self.config.stall_tol * costs[-1]

    def _start_batch(self, search: _Search) -> _Batch:
        tic = time.perf_counter()
        if self.config.prune and np.isfinite(search.best.cost) and search.best.cost < search.pruned_for:
            self._prune(search)
        new = self._draw(search, int(self.config.batch_size))
        self._add_samples(search, new)
        c_best = search.best.cost
        tables = self._tables(search)
        queues = self._queues(search, tables)
        search.batch_seconds += time.perf_counter() - tic
        return _Batch(tables, queues, new, c_best)

    def _queues(self, search: _Search, tables: NeighbourTables) -> CompiledQueues:
        """The compiled search of one batch's tables (recording its first queue when an observer watches)."""
        return CompiledQueues(search.tree, tables, search.edge_costs, record=self.observer is not None)

    def _tables(self, search: _Search) -> NeighbourTables | LazyRows:
        """The implicit graph of the search's states as they are now (one batch's neighbour tables)."""
        lazy = self.lazy_checks
        problem, traits = search.problem, search.edge_costs.traits
        if lazy and self.lazy_rows and type(self.work) is SerialWork and rows_by_search(traits, problem.cost):
            return LazyRows(search.tree, problem, self.config, search.sampler, search.cache, traits, search.best.cost)
        pricing = pricing_kernel(problem.cost) if self.search_prices else None
        memo = search.knn_memo if self.carry_rows else None
        options = TableOptions(lazy, pricing, memo)
        tables = NeighbourTables(search.tree, search.problem, self.config, search.sampler, search.cache,
                                 search.edge_costs.traits, search.best.cost, self.work, options)
        search.edges_checked += tables.checked
        return tables

    def _close_batch(self, search: _Search, batch: _Batch) -> None:
        """After the search: the edges it checked lazily and the prices it made held for the cache (stored when the
        next batch starts)."""
        keys, free = batch.queues.finish()
        search.cache.stage(keys, free, *batch.queues.prices())
        search.edges_checked += len(keys)

    def _add_samples(self, search: _Search, pts: np.ndarray) -> None:
        search.tree.add_samples(pts)
        search.samples += len(pts)

    def _prune(self, search: _Search) -> None:
        """Drop what cannot improve c_best; vertices that could, but hang off a poor branch, become samples."""
        tree, c = search.tree, search.best.cost
        f_hat = search.sampler.focal_sum(tree.X)
        in_tree = tree.in_tree()
        h_hat = search.problem.cost.lower_bound(tree.X, np.repeat(tree.X[1:2], len(tree), 0))
        tol = 1e-9 * max(c, 1.0)
        keep_state = f_hat < c + tol
        keep_vertex = in_tree & keep_state & (tree.g + h_hat <= c + tol)
        keep_state[:2] = True
        keep_vertex[0] = True
        removable = (~keep_state).sum() + (in_tree & ~keep_vertex).sum()
        search.pruned_for = c
        if removable < self.config.prune_fraction * len(tree):
            return
        tree.prune(keep_state, keep_vertex)

    # ----- the search within a batch -----------------------------------------------------------
    def _search_batch(self, search: _Search, batch: _Batch, clock: Stopwatch) -> bool:
        """Run the batch's search; True if the batch finished, False if the budget ran out."""
        queues = batch.queues
        while True:
            status = queues.run(search.best.cost)
            if status == DONE:
                return True
            if status == IMPROVED:
                self._improve(search, clock, queues.improved_path())
            elif clock.exhausted():
                return False

    def _improve(self, search: _Search, clock: Stopwatch, path: np.ndarray) -> None:
        """The tree reached the goal more cheaply: keep that path, costed for now by g(goal).

        g(goal) is the sum of the tree's exact edge costs (turns included, kept exact by `Tree.propagate`), so
        it equals `cost.path_cost(path)` up to rounding; the protocol call itself is made once per batch in
        `_settle`, not at each of the hundreds of improvements a batch makes.
        """
        best = search.best
        best.cost, best.path = float(search.tree.g[1]), path
        best.settled = False
        now = search.elapsed + clock.elapsed()
        best.time_to_first = min(best.time_to_first, now)
        best.history.append((now, best.cost))

    def _settle(self, search: _Search) -> None:
        """Report the best path's cost as `cost.path_cost` gives it (the value every planner reports)."""
        best = search.best
        if not best.settled:
            best.cost = float(search.problem.cost.path_cost(best.path))
            best.history[-1] = (best.history[-1][0], best.cost)
            best.settled = True

    # ----- reporting -----------------------------------------------------------------------------
    def _result(self, search: _Search) -> PlanResult:
        problem, best = search.problem, search.best
        solved = np.isfinite(best.cost)
        path = best.path
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if solved else np.inf
        energy = best.cost if solved and problem.cost.unit == "J" else (np.nan if solved else np.inf)
        return PlanResult(
            planner=self.name,
            status=Status.SOLVED if solved else Status.NO_SOLUTION,
            path=path.copy(),
            cost=best.cost,
            length=length,
            energy=energy,
            time_to_first=best.time_to_first,
            cost_history=list(best.history),
            samples=search.samples,
            batches=search.batches,
            edges_checked=search.edges_checked,
            elapsed=search.elapsed,
            extra={"batch_seconds": search.batch_seconds, "clock": self.clock, "states": len(search.tree),
                   "stopped": search.stopped},
        )

    def _snapshot(self, search: _Search, batch: _Batch) -> BatchSnapshot:
        tree = search.tree
        return BatchSnapshot(
            batch=search.batches,
            samples=tree.X[~tree.in_tree()].copy(),
            new_samples=batch.new_samples,
            tree_edges=tree.edges(),
            c_best=search.best.cost,
            c_best_at_start=batch.c_best_at_start,
            foci=(tree.X[0].copy(), tree.X[1].copy()),
            edges_popped=batch.queues.popped,
            queue_peak=batch.queues.queue_peak,
            queued_edges=batch.queues.first_queue,
        )
