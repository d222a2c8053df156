"""What every planner shares: the problem it is handed, the result it returns, and its budget.

As in OMPL, the *what* (a `PlanningProblem`: map, start, goal, cost, clearance) is kept apart from the
*how* (a `Planner`). Every planner returns the same `PlanResult`, so benchmarks and notebooks loop over
planners without special cases. `plan` may be called again on the same planner and problem to
continue the search where it stopped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol, runtime_checkable

import numpy as np

from rivernav.energy import LengthCost
from rivernav.errors import RivernavError, is_count
from rivernav.maps import GridMap


@runtime_checkable
class SegmentCost(Protocol):
    """Cost of straight segments, vectorised; see `rivernav.energy` for LengthCost and EnergyCost.

    Optional fast paths a cost may offer (BIT* uses them when present): `segment_costs_both(a, b)`, both
    directions from one pass; `lower_bound_per_metre`, when the lower bound is that constant times the
    straight-line length; `lower_bound_is_exact`, when the lower bound is the true cost.
    """

    name: str
    unit: str

    def segment_costs(self, a: np.ndarray, b: np.ndarray, prev: np.ndarray | None = None) -> np.ndarray:
        """Cost of each segment a[i] -> b[i]; `prev[i]` (NaN for none) is the point before a[i], for turning."""

    def lower_bound(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A cost never above the true cost of any collision-free path from a[i] to b[i] (admissible)."""

    def path_cost(self, path: np.ndarray) -> float:
        """Total cost of a polyline, turning at its interior waypoints included."""


class Status(StrEnum):
    SOLVED = "solved"
    NO_SOLUTION = "no solution within the budget"
    UNREACHABLE = "unreachable"


@dataclass
class PlanningProblem:
    """Plan from `start` to `goal` (metres) on `grid`, keeping `clearance` metres from land, minimising `cost`."""

    grid: GridMap
    start: tuple[float, float]
    goal: tuple[float, float]
    cost: SegmentCost | None = None
    clearance: float = 0.0

    def __post_init__(self):
        if not isinstance(self.grid, GridMap):
            raise RivernavError(f"grid must be a GridMap, e.g. rivernav.load_map('achao') (map names are read by "
                                f"load_map, not here), got {self.grid!r}")
        if self.cost is None:
            self.cost = LengthCost()
        if not all(callable(getattr(self.cost, name, None)) for name in ("segment_costs", "path_cost")):
            raise RivernavError(f"cost must be a segment cost such as LengthCost() or EnergyCost(flow) (with "
                                f"segment_costs and path_cost), or None for length, got {self.cost!r}")
        real = isinstance(self.clearance, (int, float, np.number)) and not isinstance(self.clearance, bool)
        if not (real and np.isfinite(self.clearance) and self.clearance >= 0):
            raise RivernavError(f"clearance must be a finite distance >= 0 metres, e.g. 50.0, got {self.clearance!r}")
        self.start = tuple(self.grid.validate_point(_numbers(self.start, "start"), "start", self.clearance))
        self.goal = tuple(self.grid.validate_point(_numbers(self.goal, "goal"), "goal", self.clearance))

    @property
    def reachable(self) -> bool:
        """Start and goal lie in the same body of water at this clearance (`GridMap.connected` for the two)."""
        labels = self.grid.components(self.clearance)
        a = _water_body(labels, self.grid.resolution, self.start)
        return a > 0 and a == _water_body(labels, self.grid.resolution, self.goal)

    @property
    def trivial(self) -> bool:
        """Start and goal coincide (as numpy.allclose compares them): the path is the single point."""
        return all(abs(a - b) <= 1e-8 + 1e-5 * abs(b) for a, b in zip(self.start, self.goal))


def _water_body(labels: np.ndarray, resolution: float, point) -> int:
    """The label of the water body holding a point (0: land or off the grid), read as `GridMap.connected` reads it."""
    col, row = math.floor(point[0] / resolution), labels.shape[0] - 1 - math.floor(point[1] / resolution)
    return int(labels[row, col]) if 0 <= row < labels.shape[0] and 0 <= col < labels.shape[1] else 0


def _numbers(point, name: str) -> np.ndarray:
    """`point` as floats; text or other non-numbers are refused with the expected form."""
    try:
        return np.asarray(point, dtype=float)
    except (TypeError, ValueError):
        raise RivernavError(f"{name} must be (x, y) in metres, e.g. (17503.0, 8304.0), got {point!r}") from None


@dataclass
class PlanResult:
    """What a planner found. Times are CPU seconds since the first `plan` call on this problem."""

    planner: str
    status: Status
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    cost: float = np.inf
    length: float = np.inf
    energy: float = np.inf
    time_to_first: float = np.inf
    cost_history: list[tuple[float, float]] = field(default_factory=list)  # (cpu seconds, best cost)
    samples: int = 0
    batches: int = 0
    edges_checked: int = 0
    elapsed: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    def cost_at(self, seconds: float) -> float:
        """Best cost reached within `seconds` of CPU time (inf before the first solution)."""
        best = np.inf
        for t, c in self.cost_history:
            if t <= seconds:
                best = c
        return best


# Clocks a planner may time itself on. CPU time (all threads of the process), as OMPL's fair benchmarks use;
# wall time, the honest measure of a multithreaded planner's speed-up; thread time counts this thread only.
CLOCKS = {"process": time.process_time, "wall": time.perf_counter, "thread": time.thread_time}


def check_clock(clock: str) -> str:
    if clock not in CLOCKS:
        raise RivernavError(f"clock must be one of {sorted(CLOCKS)}, got {clock!r}")
    return clock


def check_seed(seed):
    """A planner's seed: a whole number >= 0 (numpy's seeds) or a `numpy.random.Generator`."""
    if isinstance(seed, np.random.Generator):
        return seed
    if not is_count(seed):
        raise RivernavError(f"seed must be a whole number >= 0 or a numpy.random.Generator, got {seed!r}")
    return int(seed)


def _count(value, name: str, unit: str) -> int | None:
    """A positive whole number of `unit`, or None (no limit of that kind)."""
    if value is None:
        return None
    if not is_count(value, 1):
        raise RivernavError(f"budget {name} must be a positive whole number of {unit} or None, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Budget:
    """What one `plan` call may spend: a count of work, and seconds as a safety cap.

    Work is what makes a plan reproducible: the same seed and the same work give the same path on an idle
    and a loaded machine, with any number of threads. Each planner counts its own unit and ignores the
    others, so one budget can drive a comparison of several planners:

    * `batches`: BIT* / MEO-BIT* batches (each `batch_size` samples and one search of the batch's graph);
    * `iterations`: RRT* / Informed RRT* samples (one extend-and-rewire each);
    * `seconds`: a cap on the planner's clock (None: no cap). A cap that binds makes the plan depend on
      the machine's load; a budget of seconds alone (`Budget(seconds=2)`, or the plain number `2.0`) asks
      for exactly that, a time budget. Grid A* is exact and counts no work: it stops only at the cap.

    Calling `plan` again with a budget continues the search by that much more.
    """

    batches: int | None = None
    iterations: int | None = None
    seconds: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "batches", _count(self.batches, "batches", "batches"))
        object.__setattr__(self, "iterations", _count(self.iterations, "iterations", "samples"))
        if self.seconds is not None:
            ok = isinstance(self.seconds, (int, float, np.number)) and not isinstance(self.seconds, bool)
            if not (ok and np.isfinite(self.seconds) and self.seconds > 0):
                raise RivernavError(f"budget seconds must be a positive finite number of seconds or None, "
                                    f"got {self.seconds!r}")
            object.__setattr__(self, "seconds", float(self.seconds))
        if self.batches is None and self.iterations is None and self.seconds is None:
            raise RivernavError("a budget needs work or time: Budget(batches=N), Budget(iterations=N) "
                                "or Budget(seconds=S)")

    @classmethod
    def of(cls, budget: Budget | float) -> Budget:
        """`budget` as a Budget: a plain number of seconds is `Budget(seconds=budget)` (a time budget)."""
        if isinstance(budget, Budget):
            return budget
        if isinstance(budget, (int, float, np.number)) and not isinstance(budget, bool):
            return cls(seconds=budget)
        raise RivernavError(f"budget must be a Budget(batches=..., iterations=..., seconds=...) or a number of "
                            f"seconds, got {budget!r}")

    def work_for(self, unit: str, planner: str) -> int | None:
        """This budget's count of `unit` ("batches" or "iterations"); refuses a budget that would never end."""
        count = getattr(self, unit)
        if count is None and self.seconds is None:
            raise RivernavError(f"{planner} counts its work in {unit}, and this budget has neither {unit} nor "
                                f"seconds: pass Budget({unit}=N) (reproducible) or Budget(seconds=S)")
        return count

    def stopwatch(self, clock: str) -> Stopwatch:
        """A stopwatch on `clock`, started now, that runs out at this budget's cap (never without one)."""
        return Stopwatch(np.inf if self.seconds is None else self.seconds, clock)


class Stopwatch:
    """Seconds since it started on one of `CLOCKS`, and whether a cap of `seconds` is reached (cheap in loops)."""

    def __init__(self, seconds: float, clock: str = "process"):
        self.seconds = float(seconds)
        self.clock = check_clock(clock)
        self._now = CLOCKS[clock]
        self.start = self._now()

    def elapsed(self) -> float:
        return self._now() - self.start

    def exhausted(self) -> bool:
        return self.elapsed() >= self.seconds


class Planner(Protocol):
    """Every planner: `plan(problem, budget) -> PlanResult`; calling again continues the search."""

    name: str

    def plan(self, problem: PlanningProblem, budget: Budget | float) -> PlanResult: ...


_loaded = False


def load_compiled_loops() -> None:
    """Compile (first run on a machine: ~1.5-2.5 s) or load from numba's disk cache (~0.2 s) every loop the
    planners run, once per process, so that a planning budget is spent planning: each module with compiled
    loops warms its own up (`warm_up()`, on tiny inputs of exactly the types the planners pass).
    """
    global _loaded
    if _loaded:
        return
    from rivernav import track_time
    from rivernav.maps import raster
    from rivernav.planning import (
        batch_edges,
        bitstar_batch,
        bitstar_knn,
        bitstar_search,
        bitstar_tree,
        edge_cache,
        knn_memo,
        sampling,
        search_prices,
    )

    for module in (batch_edges, bitstar_batch, bitstar_knn, bitstar_search, bitstar_tree, edge_cache, knn_memo,
                   sampling, search_prices, track_time, raster):
        module.warm_up()
    _loaded = True
