"""Uniform samples of the water inside an informed set, drawn from the free cells directly.

The informed set of a problem with best cost `c_best` is {x : lb(start, x) + lb(x, goal) < c_best},
with `lb` the cost's admissible lower bound: only points in it can lie on a path cheaper than c_best
(Gammell et al., "Informed RRT*", IROS 2014). For the length cost it is the familiar ellipse with the
start and goal as foci; for an energy cost it is whatever shape the lower bound gives, and the same
test stays correct.

OMPL rejection-samples the whole map, which wastes ~93 % of its draws on a waterway map with 7 % water.
Here a sample is a uniformly chosen candidate cell plus uniform jitter inside it (uniform over the free
water, since all cells have the same area), kept if the point itself passes the informed test. The
candidate cells are the free cells whose centre passes the test with a slack that covers every point
of the cell, recomputed only when c_best improves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rivernav.errors import RivernavError
from rivernav.maps import GridMap


def cost_lipschitz(cost, grid: GridMap, probes: np.ndarray) -> float:
    """An estimate of how fast `cost.lower_bound` can change per metre moved, probed at `probes`.

    Used only to widen the cell prefilter; the informed test on each sample is exact. 16 directions at
    up to 32 probe points, doubled for safety (our choice: the protocol promises admissibility, not a
    Lipschitz constant, and for length and energy bounds the probe is exact up to rounding).
    """
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    step = grid.resolution
    a = np.repeat(probes, len(angles), axis=0)
    b = a + step * np.tile(np.column_stack((np.cos(angles), np.sin(angles))), (len(probes), 1))
    rate = np.asarray(cost.lower_bound(a, b), dtype=float) / step
    rate = rate[np.isfinite(rate)]
    return 2.0 * float(rate.max()) if rate.size else 1.0


class InformedSampler:
    """Samples uniform over the water free at `clearance` and inside the informed set of `c_best`.

    `lower_bound` is the cost's admissible bound; the start and goal are the informed set's foci. The
    sampler's one random choice of its own (32 probe cells for the prefilter's slack) is drawn from `rng` when
    it is made, or, with `rng=None`, from the generator of the first `sample` call, before that call's points:
    either way it comes first in the stream, so a planner can build its sampler in a setup phase that draws
    nothing (`BITStar.setup`) and plan what it would have planned.
    """

    def __init__(self, grid: GridMap, clearance: float, cost, start, goal, rng: np.random.Generator | None,
                 mapper=None):
        self.grid = grid
        self.clearance = clearance
        self.cost = cost
        self.start = np.asarray(start, dtype=float)[None, :]
        self.goal = np.asarray(goal, dtype=float)[None, :]
        self.cells = grid.free_cells(clearance)
        if len(self.cells) == 0:
            raise RivernavError(f"no water is farther than clearance={clearance} m from land on {grid.name!r}")
        # mapper(fn, *arrays) runs a row-wise function over aligned arrays: a planner's `work.map`, so MEO-BIT*
        # builds the prefilter (one bound per free cell, ~10^5 of them) on its threads.
        self.mapper = mapper or (lambda fn, *arrays: fn(*arrays))
        # The prefilter (focal sum at every free cell's centre) is only needed once a solution exists:
        # it is built on first use, so planning to a first solution never pays for it. The probe cells
        # are drawn first (now, or at the first `sample`), so the generator's stream does not depend on when
        # the prefilter is built.
        self._probe_cells: np.ndarray | None = None
        if rng is not None:
            self.draw_probes(rng)
        self._prefilter: np.ndarray | None = None
        self._candidates = self.cells
        self._candidates_for = np.inf

    def draw_probes(self, rng: np.random.Generator) -> None:
        """Draw the prefilter's probe cells (once; later calls draw nothing)."""
        if self._probe_cells is None:
            self._probe_cells = self.cells[rng.choice(len(self.cells), size=min(32, len(self.cells)), replace=False)]

    def _centres(self, cells: np.ndarray) -> np.ndarray:
        rows, cols = np.divmod(cells, self.grid.shape[1])
        return self.grid.cell_to_world(np.column_stack((rows, cols)))

    def prefilter(self) -> np.ndarray:
        """The least focal sum any point of each free cell can have: its centre's, minus a slack. Built once."""
        if self._prefilter is None:
            if self._probe_cells is None:
                raise RivernavError("the sampler's probe cells are drawn by its first sample(); draw a sample (or "
                                    "pass rng when making the sampler) before asking for the prefilter")
            # Any point of a cell lies within half a diagonal of its centre; each of the two bounds moves by
            # at most L per metre, so the focal sum by 2 L per metre.
            half_diagonal = self.grid.resolution * np.sqrt(0.5)
            slack = 2.0 * cost_lipschitz(self.cost, self.grid, self._centres(self._probe_cells)) * half_diagonal
            self._prefilter = self.mapper(lambda cells: self.focal_sum(self._centres(cells)), self.cells) - slack
        return self._prefilter

    def focal_sum(self, points: np.ndarray) -> np.ndarray:
        """lb(start, x) + lb(x, goal) for each point x: the informed set is where this is below c_best."""
        n = len(points)
        return self.cost.lower_bound(np.repeat(self.start, n, 0), points) + self.cost.lower_bound(
            points, np.repeat(self.goal, n, 0)
        )

    def candidates(self, c_best: float) -> np.ndarray:
        """Free cells that may hold informed points (all free cells while no solution exists)."""
        if c_best != self._candidates_for:
            self._candidates = self.cells[self.prefilter() < c_best] if np.isfinite(c_best) else self.cells
            self._candidates_for = c_best
        return self._candidates

    def informed_area(self, c_best: float) -> float:
        """Square metres of candidate water: an upper bound on the informed free area (for the r-disc radius)."""
        return max(len(self.candidates(c_best)), 1) * self.grid.resolution**2

    def sample(self, n: int, rng: np.random.Generator, c_best: float = np.inf) -> np.ndarray:
        """n points uniform over the informed free water (fewer only if that set is empty)."""
        if self._probe_cells is None and not c_best < np.inf and n > 0:
            return self._first_sample(n, rng)
        self.draw_probes(rng)
        cells = self.candidates(c_best)
        out: list[np.ndarray] = []
        have, acceptance = 0, 1.0
        for _ in range(64):  # acceptance is high (the prefilter is tight); 64 rounds is never reached in practice
            if have >= n or len(cells) == 0:
                break
            draw = math.ceil((n - have) / max(acceptance, 0.02) * 1.1) + 8
            pts = self._jittered(cells, rng.integers(0, len(cells), size=draw), rng)
            if c_best < np.inf:
                keep = self.focal_sum(pts) < c_best
                acceptance = max(keep.mean(), 1e-3)
                pts = pts[keep]
            out.append(pts[: n - have])
            have += len(out[-1])
        return (out[0] if len(out) == 1 else np.concatenate(out)) if out else np.empty((0, 2))

    def _first_sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """`sample` of n points with no solution yet, its probe cells not drawn: the same draws from the same stream.

        `draw_probes`'s `rng.choice(len(cells), 32, replace=False)` is NumPy's Floyd draw (the t-th of 32 values
        bounded in [0, len(cells) - 32 + t], a repeat replaced by that bound) then a shuffle of the 32 (values
        bounded in [0, i] for i = 31 .. 1), and the points' cell picks are values bounded in [0, len(cells) - 1]:
        all of them bounded integers made from the generator's 32-bit draws, in this order, so `first_draws` makes
        them from one call's 32-bit draws, and `probe_points` turns them into the probe cells and the jittered
        points (tests compare both ways over seeds, sizes and stream states). Up to 32 cells (a Floyd bound of 0
        draws nothing) and from 2^32 - 1 cells (64-bit draws): `draw_probes` then the sampling round.
        """
        cells = self.cells
        if not 32 < len(cells) < 2**32 - 1:
            self.draw_probes(rng)
            return self.sample(n, rng)
        draw = math.ceil(n / 1.0 * 1.1) + 8  # `sample`'s first round, acceptance 1
        bounded = first_draws(rng, len(cells), draw)
        h, w = self.grid.shape
        self._probe_cells, pts = np.empty(32, np.int64), np.empty((draw, 2))
        probe_points(cells, bounded, 32, rng.random((draw, 2)), h, w, float(self.grid.resolution), self._probe_cells,
                     pts)
        return pts[:n]

    def _jittered(self, cells: np.ndarray, pick: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A uniform point inside each picked flat-indexed cell, kept strictly inside it at the float edge."""
        h, w = self.grid.shape
        return jittered(cells, pick, rng.random((len(pick), 2)), h, w, float(self.grid.resolution))


def jittered(cells, pick, jitter, h: int, w: int, resolution: float) -> np.ndarray:
    """(x, y) of each picked flat-indexed cell cells[pick[i]] (row-major, row 0 north) moved by jitter in
    [0, 1)^2 (x east, y south of the cell's north-west corner), strictly inside the cell at the float edge."""
    out = np.empty((len(pick), 2))
    jitter_into(cells, pick, jitter, h, w, resolution, out)
    return out


@njit(nogil=True, cache=True)
def jitter_into(cells, pick, jitter, h, w, resolution, out):
    """`jittered` into `out`, compiled."""
    for i in range(len(pick)):
        cell = cells[pick[i]]
        row, col = cell // w, cell % w
        x = (col + jitter[i, 0]) * resolution
        y = (h - row - jitter[i, 1]) * resolution
        out[i, 0] = min(x, (col + 1) * resolution * (1 - 1e-12))
        out[i, 1] = min(y, (h - row) * resolution * (1 - 1e-12))


def first_draws(rng: np.random.Generator, cells: int, draw: int) -> np.ndarray:
    """`rng.integers(0, highs)` for the first sample's bounds (32 < cells < 2^32 - 1): 32 Floyd draws bounded in
    [0, cells - 32 + t], 31 shuffle draws in [0, i] for i = 31 .. 1, then `draw` cell picks in [0, cells - 1], from
    the generator's 32-bit draws as NumPy makes them (Lemire's method: `bounded_from`). Each value takes one 32-bit
    draw, and another for each rejection, so the draws made are never more than the values still missing."""
    out = np.empty(63 + draw, np.int64)
    done = 0
    while done < len(out):
        done = bounded_from(rng.integers(0, 2**32, size=len(out) - done, dtype=np.uint32), cells, done, out)
    return out


@njit(nogil=True, cache=True)
def bounded_from(raw, cells, done, out):
    """Fill out[done:] with `first_draws`'s bounded values from the 32-bit draws `raw`, as NumPy's
    `buffered_bounded_lemire_uint32` makes a value in [0, r]: x (r + 1) >> 32 for a draw x, drawing again while the
    low 32 bits fall below 2^32 mod (r + 1). Returns how many values are filled when the draws run out."""
    at, span = 0, np.uint64(1) << np.uint64(32)
    for i in range(done, len(out)):
        r = cells - 32 + i if i < 32 else 63 - i if i < 63 else cells - 1
        excl = np.uint64(r + 1)
        while True:
            if at == len(raw):
                return i
            product = np.uint64(raw[at]) * excl
            at += 1
            low = product & (span - np.uint64(1))
            if low >= excl or low >= (span - excl) % excl:
                break
        out[i] = np.int64(product >> np.uint64(32))
    return len(out)


@njit(nogil=True, cache=True)
def probe_points(cells, bounded, m, jitter, h, w, resolution, probes, out):
    """The m probe cells into `probes` and the jittered points into `out`, from `first_draws`'s bounded integers:
    NumPy's Floyd choice of m of len(cells) indices without replacement (a repeated value replaced by its bound)
    and its shuffle (swap the i-th with the drawn one, i = m - 1 .. 1), then `jittered` of the picks that follow."""
    pop, idx = len(cells), np.empty(m, np.int64)
    for t in range(m):
        val = bounded[t]
        for s in range(t):
            if idx[s] == val:
                val = pop - m + t
                break
        idx[t] = val
    for t in range(m - 1):
        i, j = m - 1 - t, bounded[m + t]
        idx[i], idx[j] = idx[j], idx[i]
    for t in range(m):
        probes[t] = cells[idx[t]]
    jitter_into(cells, bounded[2 * m - 1 :], jitter, h, w, resolution, out)


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache `jittered` and the first sample's loops,
    with exactly the argument types `InformedSampler` passes."""
    cells = np.arange(40)
    jittered(cells, cells, np.zeros((40, 2)), 8, 5, 1.0)
    bounded = first_draws(np.random.default_rng(0), len(cells), 3)
    probe_points(cells, bounded, 32, np.zeros((3, 2)), 8, 5, 1.0, np.empty(32, np.int64), np.empty((3, 2)))
