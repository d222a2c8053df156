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

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import GridMap


def cost_lipschitz(cost, grid: GridMap, points: np.ndarray, rng: np.random.Generator) -> float:
    """An estimate of how fast `cost.lower_bound` can change per metre moved, probed near `points`.

    Used only to widen the cell prefilter; the informed test on each sample is exact. 16 directions at
    up to 32 probe points, doubled for safety (our choice: the protocol promises admissibility, not a
    Lipschitz constant, and for length and energy bounds the probe is exact up to rounding).
    """
    probes = points[rng.choice(len(points), size=min(32, len(points)), replace=False)]
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    step = grid.resolution
    a = np.repeat(probes, len(angles), axis=0)
    b = a + step * np.tile(np.column_stack((np.cos(angles), np.sin(angles))), (len(probes), 1))
    rate = np.asarray(cost.lower_bound(a, b), dtype=float) / step
    rate = rate[np.isfinite(rate)]
    return 2.0 * float(rate.max()) if rate.size else 1.0


class InformedSampler:
    """Samples uniform over the water free at `clearance` and inside the informed set of `c_best`.

    `lower_bound` is the cost's admissible bound; the start and goal are the informed set's foci.
    """

    def __init__(self, grid: GridMap, clearance: float, cost, start, goal, rng: np.random.Generator):
        self.grid = grid
        self.clearance = clearance
        self.cost = cost
        self.start = np.asarray(start, dtype=float)[None, :]
        self.goal = np.asarray(goal, dtype=float)[None, :]
        self.cells = grid.free_cells(clearance)
        if len(self.cells) == 0:
            raise RivernavError(f"no water is farther than clearance={clearance} m from land on {grid.name!r}")
        rows, cols = np.divmod(self.cells, grid.shape[1])
        centres = grid.cell_to_world(np.column_stack((rows, cols)))
        self.f_centre = self.focal_sum(centres)
        # Any point of a cell lies within half a diagonal of its centre; each of the two bounds moves by at
        # most L per metre, so the focal sum by 2 L per metre.
        half_diagonal = grid.resolution * np.sqrt(0.5)
        self.slack = 2.0 * cost_lipschitz(cost, grid, centres, rng) * half_diagonal
        self._candidates = self.cells
        self._candidates_for = np.inf

    def focal_sum(self, points: np.ndarray) -> np.ndarray:
        """lb(start, x) + lb(x, goal) for each point x: the informed set is where this is below c_best."""
        n = len(points)
        return self.cost.lower_bound(np.repeat(self.start, n, 0), points) + self.cost.lower_bound(
            points, np.repeat(self.goal, n, 0)
        )

    def candidates(self, c_best: float) -> np.ndarray:
        """Free cells that may hold informed points (all free cells while no solution exists)."""
        if c_best != self._candidates_for:
            inside = self.f_centre - self.slack < c_best
            self._candidates = self.cells if not np.isfinite(c_best) else self.cells[inside]
            self._candidates_for = c_best
        return self._candidates

    def informed_area(self, c_best: float) -> float:
        """Square metres of candidate water: an upper bound on the informed free area (for the r-disc radius)."""
        return max(len(self.candidates(c_best)), 1) * self.grid.resolution**2

    def sample(self, n: int, rng: np.random.Generator, c_best: float = np.inf) -> np.ndarray:
        """n points uniform over the informed free water (fewer only if that set is empty)."""
        cells = self.candidates(c_best)
        out: list[np.ndarray] = []
        have, acceptance = 0, 1.0
        for _ in range(64):  # acceptance is high (the prefilter is tight); 64 rounds is never reached in practice
            if have >= n or len(cells) == 0:
                break
            draw = int(np.ceil((n - have) / max(acceptance, 0.02) * 1.1)) + 8
            pts = self._jittered(cells[rng.integers(0, len(cells), size=draw)], rng)
            if np.isfinite(c_best):
                keep = self.focal_sum(pts) < c_best
                acceptance = max(keep.mean(), 1e-3)
                pts = pts[keep]
            out.append(pts[: n - have])
            have += len(out[-1])
        return np.concatenate(out) if out else np.empty((0, 2))

    def _jittered(self, cells: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A uniform point inside each flat-indexed cell, kept strictly inside it at the float edge."""
        grid = self.grid
        rows, cols = np.divmod(cells, grid.shape[1])
        jitter = rng.random((len(cells), 2))
        x = (cols + jitter[:, 0]) * grid.resolution
        y = (grid.shape[0] - rows - jitter[:, 1]) * grid.resolution
        y = np.minimum(y, (grid.shape[0] - rows) * grid.resolution * (1 - 1e-12))
        x = np.minimum(x, (cols + 1) * grid.resolution * (1 - 1e-12))
        return np.column_stack((x, y))
