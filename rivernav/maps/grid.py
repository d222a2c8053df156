"""`GridMap`: an occupancy grid of a waterway in metres, with vectorised collision queries.

Frame: x east, y north, in metres; the map's south-west corner is the origin. Cell (row, col) covers
x in [col, col + 1) * resolution and y in [(H - row - 1), (H - row)) * resolution, so row 0 is the
north edge, as in an image of the map.

Clearance rule (used by every query): a point is free at clearance c when the cell containing it is
water and the distance from that cell's centre to the nearest land cell's centre is greater than c.
Outside the map counts as land. `segments_free` is exact under this rule: it visits every cell the
segment touches (a supercover), so no sampled point of a segment reported free can be blocked.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import ndimage

from rivernav.errors import RivernavError
from rivernav.maps import raster


def as_points(points, name: str = "points") -> np.ndarray:
    """Points as a float (N, 2) array; a single (x, y) becomes shape (1, 2)."""
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise RivernavError(f"{name} must be (x, y) numbers in metres, or an (N, 2) array of them, "
                            f"got {points!r}") from None
    if pts.ndim == 1:
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise RivernavError(f"{name} must have shape (N, 2) or (2,), got {np.shape(points)}")
    return pts


def _check_clearance(clearance: float) -> float:
    clearance = float(clearance)
    if not np.isfinite(clearance) or clearance < 0:
        raise RivernavError(f"clearance must be a finite distance >= 0 metres, got {clearance}")
    return clearance


def _near(cells: np.ndarray, clearance: float, resolution: float) -> np.ndarray:
    """Cells whose centre lies within `clearance` metres of a True cell's centre (the True cells included).

    The distance transform runs on the True cells' bounding box grown by more than `clearance`: every True
    cell lies inside it, so distances there are exact, and every cell outside is farther than `clearance`.
    """
    rows, cols = np.nonzero(cells)
    margin = int(np.floor(clearance / resolution)) + 1
    r0, c0 = max(rows.min() - margin, 0), max(cols.min() - margin, 0)
    r1, c1 = min(rows.max() + margin + 1, cells.shape[0]), min(cols.max() + margin + 1, cells.shape[1])
    window = ndimage.distance_transform_edt(~cells[r0:r1, c0:c1]) * resolution
    out = np.zeros(cells.shape, dtype=bool)
    out[r0:r1, c0:c1] = ~(window > clearance)
    return out


def _near_points(cells: np.ndarray, rc: np.ndarray, clearance: float, resolution: float) -> np.ndarray:
    """For each (row, col) in `rc`, whether a True cell's centre lies within `clearance` metres of its centre:
    `_near(cells, ...)[rc]` (the same Euclidean distances, the same comparison), from a window round each cell."""
    h, w = cells.shape
    margin = int(np.floor(clearance / resolution)) + 1
    out = np.zeros(len(rc), dtype=bool)
    for i, (r, c) in enumerate(rc):
        r0, c0 = max(r - margin, 0), max(c - margin, 0)
        rows, cols = np.nonzero(cells[r0:min(r + margin + 1, h), c0:min(c + margin + 1, w)])
        if len(rows) and 0 <= r < h and 0 <= c < w:
            distance = np.sqrt(((rows + r0 - r) ** 2 + (cols + c0 - c) ** 2).astype(float)) * resolution
            out[i] = bool((~(distance > clearance)).any())
    return out


_POINTWISE = 16  # up to this many points, `is_free` on a map with extra land asks per point


@dataclass(eq=False)
class GridMap:
    """A waterway as a boolean occupancy grid (True = land) with `resolution` metres per cell."""

    occupancy: np.ndarray
    resolution: float
    name: str = "unnamed"
    provenance: dict = field(default_factory=dict)
    default_start: tuple[float, float] | None = None
    default_goal: tuple[float, float] | None = None

    def __post_init__(self):
        occ = np.asarray(self.occupancy)
        if occ.ndim != 2 or min(occ.shape) < 2:
            raise RivernavError(f"occupancy must be a 2-D array of at least 2x2 cells, got {occ.shape}")
        if occ.dtype != bool:
            if not np.isin(occ, (0, 1)).all():
                raise RivernavError("occupancy must be boolean (True = land) or 0/1 values")
            occ = occ.astype(bool)
        res = self.resolution
        real = isinstance(res, int | float | np.integer | np.floating) and not isinstance(res, bool)
        if not (real and np.isfinite(res) and res > 0):
            raise RivernavError(f"resolution must be a positive number of metres per cell, got {self.resolution}")
        if occ.all():
            raise RivernavError(f"map {self.name!r} has no water cells")
        self.occupancy = np.ascontiguousarray(occ)
        self.occupancy.setflags(write=False)
        self.resolution = float(self.resolution)
        self._blocked_cache: dict[float, np.ndarray] = {}
        self._components_cache: dict[float, np.ndarray] = {}
        self._free_cache: dict[float, np.ndarray] = {}
        self._padded_cache: dict[float, raster.PaddedGrid] = {}
        self._overlay: tuple[GridMap, np.ndarray] | None = None  # (base map, extra land): see `with_extra_land`

    def with_extra_land(self, extra: np.ndarray, name: str | None = None) -> GridMap:
        """This map with the cells of `extra` (HxW bool) made land, e.g. vessels stamped in for a replan.

        Its blocked cells come from this map's (cached) ones and the extra cells' neighbourhood alone, so a
        replan does not pay for a distance transform of the whole map; they equal those of
        `GridMap(occupancy | extra)`, whose full distance field is still computed if asked for.
        """
        extra = np.asarray(extra, dtype=bool)
        if extra.shape != self.shape:
            raise RivernavError(f"extra land must have the map's shape {self.shape}, got {extra.shape}")
        merged = GridMap(self.occupancy | extra, self.resolution, name=name or f"{self.name}+extra",
                         default_start=self.default_start, default_goal=self.default_goal)
        if extra.any():
            merged._overlay = (self, extra)
        return merged

    @classmethod
    def from_array(cls, occupancy, resolution: float, name: str = "unnamed", **kw) -> GridMap:
        """A map from any 2-D array of land (True/1) and water (False/0) cells."""
        return cls(np.asarray(occupancy), resolution, name=name, **kw)

    # ----- geometry of the frame -------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.occupancy.shape

    @property
    def width(self) -> float:
        """East-west extent in metres."""
        return self.shape[1] * self.resolution

    @property
    def height(self) -> float:
        """North-south extent in metres."""
        return self.shape[0] * self.resolution

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) in metres, for matplotlib's imshow."""
        return (0.0, self.width, 0.0, self.height)

    def to_cell_coords(self, points) -> np.ndarray:
        """Continuous (col, row-from-south) coordinates in cell units, for `raster` on a south-up grid.

        Both axes grow with x and y, so a cell spans [c, c+1) x [s, s+1) with s = H - 1 - row: the same
        half-open rule as the metric frame, also on the map's edges.
        """
        return as_points(points) / self.resolution

    def south_up(self, grid: np.ndarray) -> np.ndarray:
        """A (H, W) array viewed with row 0 at the south edge (what `raster` indexes)."""
        return grid[::-1]

    def world_to_cell(self, points) -> np.ndarray:
        """Integer (row, col) of the cells containing the points (may lie outside the grid)."""
        cs = np.floor(self.to_cell_coords(points)).astype(np.int64)
        return np.column_stack((self.shape[0] - 1 - cs[:, 1], cs[:, 0]))

    def cell_to_world(self, cells) -> np.ndarray:
        """Centres (x, y) in metres of cells given as (row, col)."""
        rc = np.asarray(cells, dtype=float).reshape(-1, 2)
        return np.column_stack(((rc[:, 1] + 0.5) * self.resolution, (self.shape[0] - rc[:, 0] - 0.5) * self.resolution))

    def inside(self, points) -> np.ndarray:
        pts = as_points(points)
        return (pts[:, 0] >= 0) & (pts[:, 0] < self.width) & (pts[:, 1] >= 0) & (pts[:, 1] < self.height)

    # ----- fields over the grid -------------------------------------------------------------
    @cached_property
    def distance_field(self) -> np.ndarray:
        """Metres from each cell centre to the nearest land cell centre (0 on land)."""
        field_m = ndimage.distance_transform_edt(~self.occupancy) * self.resolution
        field_m.setflags(write=False)
        return field_m

    def blocked(self, clearance: float = 0.0) -> np.ndarray:
        """Cells that are land or within `clearance` metres of land (cached per clearance)."""
        clearance = _check_clearance(clearance)
        if clearance not in self._blocked_cache:
            if self._overlay is None:
                mask = ~(self.distance_field > clearance)
            else:
                base, extra = self._overlay
                mask = base.blocked(clearance) | _near(extra, clearance, self.resolution)
            mask.setflags(write=False)
            self._blocked_cache[clearance] = mask
        return self._blocked_cache[clearance]

    def padded_south_up(self, clearance: float = 0.0) -> raster.PaddedGrid:
        """`blocked(clearance)` viewed south-up with a blocked border: what `raster` walks over."""
        clearance = _check_clearance(clearance)
        if clearance not in self._padded_cache:
            self._padded_cache[clearance] = raster.PaddedGrid(self.south_up(self.blocked(clearance)))
        return self._padded_cache[clearance]

    @cached_property
    def water_fraction(self) -> float:
        return float((~self.occupancy).mean())

    # ----- vectorised queries ----------------------------------------------------------------
    def is_free(self, points, clearance: float = 0.0) -> np.ndarray:
        """True where a point lies on water more than `clearance` metres from land."""
        rc = self.world_to_cell(points)
        clearance = _check_clearance(clearance)
        if self._overlay is not None and clearance not in self._blocked_cache and len(rc) <= _POINTWISE:
            # A few points on a replan's map (its start and goal): asked of the base map and the extra cells
            # near each point, without blocking the whole map (a replan refused here never needs that mask).
            base, extra = self._overlay
            return base.is_free(points, clearance) & ~_near_points(extra, rc, clearance, self.resolution)
        return ~raster.lookup(self.blocked(clearance), rc[:, 0], rc[:, 1])

    def clearance(self, points) -> np.ndarray:
        """Distance to land in metres of each point (its cell's distance field; 0 on land or outside)."""
        rc = self.world_to_cell(points)
        h, w = self.shape
        ok = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
        out = np.zeros(len(rc))
        out[ok] = self.distance_field[rc[ok, 0], rc[ok, 1]]
        return out

    def segments_free(self, a, b, clearance: float = 0.0) -> np.ndarray:
        """True for each segment a[i] -> b[i] that touches no cell blocked at `clearance`."""
        a, b = as_points(a, "a"), as_points(b, "b")
        if a.shape != b.shape:
            raise RivernavError(f"a and b must hold the same number of points, got {a.shape} and {b.shape}")
        blocked = self.padded_south_up(clearance)
        return raster.segments_clear(blocked, self.to_cell_coords(a), self.to_cell_coords(b))

    def ray_distances(self, points, headings, max_range: float) -> np.ndarray:
        """Metres from each point along each heading (radians, CCW from east) to land, capped at max_range.

        points (N, 2) and headings (N,) or (N, K) for K rays per point; returns the shape of headings.
        """
        pts = as_points(points)
        if not (np.isfinite(max_range) and max_range > 0):
            raise RivernavError(f"max_range must be a positive distance in metres, got {max_range}")
        hd = np.asarray(headings, dtype=float)
        squeeze = hd.ndim == 1
        hd = hd.reshape(len(pts), -1)
        origin = np.repeat(self.to_cell_coords(pts), hd.shape[1], axis=0)
        direction = np.column_stack((np.cos(hd.ravel()), np.sin(hd.ravel())))
        steps = raster.ray_cast(self.padded_south_up(0.0), origin, direction, max_range / self.resolution)
        out = (steps * self.resolution).reshape(hd.shape)
        return out[:, 0] if squeeze and out.shape[1] == 1 else out

    def sample_free(self, n: int, rng: np.random.Generator, clearance: float = 0.0) -> np.ndarray:
        """n points drawn uniformly over the free water (a random free cell, then uniform inside it)."""
        if n < 0:
            raise RivernavError(f"n must be >= 0, got {n}")
        free = self.free_cells(clearance)
        if len(free) == 0:
            raise RivernavError(f"no water is farther than clearance={clearance} m from land on {self.name!r}")
        pick = free[rng.integers(0, len(free), size=n)]
        rows, cols = np.divmod(pick, self.shape[1])
        jitter = rng.random((n, 2))
        x = (cols + jitter[:, 0]) * self.resolution
        y = (self.shape[0] - rows - jitter[:, 1]) * self.resolution
        # Jitter in [0, 1) keeps the point inside its cell except at the float edge; clip to be sure.
        y = np.minimum(y, (self.shape[0] - rows) * self.resolution - 1e-9 * self.resolution)
        return np.column_stack((x, y))

    def free_cells(self, clearance: float = 0.0) -> np.ndarray:
        """Flat indices (row * width + col) of the cells free at `clearance`."""
        clearance = _check_clearance(clearance)
        if clearance not in self._free_cache:
            self._free_cache[clearance] = np.flatnonzero(~self.blocked(clearance))
        return self._free_cache[clearance]

    def components(self, clearance: float = 0.0) -> np.ndarray:
        """Label of each free cell's 4-connected water body (0 = blocked), as `segments_free` moves."""
        clearance = _check_clearance(clearance)
        if clearance not in self._components_cache:
            labels, _ = ndimage.label(~self.blocked(clearance))
            self._components_cache[clearance] = labels
        return self._components_cache[clearance]

    def connected(self, a, b, clearance: float = 0.0) -> np.ndarray:
        """True where a[i] and b[i] are free and joined by free water at `clearance`."""
        labels = self.components(clearance)
        ra, rb = self.world_to_cell(a), self.world_to_cell(b)
        la = raster.lookup(labels, ra[:, 0], ra[:, 1], outside=0)
        lb = raster.lookup(labels, rb[:, 0], rb[:, 1], outside=0)
        return (la > 0) & (la == lb)

    def validate_point(self, point, what: str = "point", clearance: float = 0.0) -> np.ndarray:
        """The point as an array, or a RivernavError saying why it cannot be used."""
        p = as_points(point, what)
        if len(p) != 1 or not np.isfinite(p).all():
            raise RivernavError(f"{what} must be one finite (x, y) in metres, got {point}")
        x, y = p[0]
        if not self.inside(p)[0]:
            raise RivernavError(
                f"{what} ({x:.1f}, {y:.1f}) m is outside map {self.name!r}, which spans "
                f"x in [0, {self.width:.0f}) and y in [0, {self.height:.0f}) m"
            )
        if not self.is_free(p, clearance)[0]:
            where = "on land" if not self.is_free(p)[0] else f"within clearance {clearance} m of land"
            raise RivernavError(
                f"{what} ({x:.1f}, {y:.1f}) m is {where} on map {self.name!r}; "
                f"pick a water point, e.g. map.sample_free(1, rng, clearance={clearance})"
            )
        return p[0]

    def __repr__(self) -> str:
        h, w = self.shape
        return (
            f"GridMap({self.name!r}, {h}x{w} cells at {self.resolution:g} m, "
            f"{self.width / 1000:.1f} x {self.height / 1000:.1f} km, water {100 * self.water_fraction:.1f} %)"
        )
