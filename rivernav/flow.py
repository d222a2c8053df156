"""The river current: a steady depth-averaged velocity field over the water cells of a map.

How it is built (`FlowField.from_map`):

1. **Direction** from potential flow. The current potential phi solves Poisson's equation on the
   4-connected water cells of the body joining `upstream` and `downstream` (a graph Laplacian, SciPy
   sparse): a unit inflow spread over a disc of water at `upstream` that spans the channel, drained
   over a disc at `downstream`, no flow through the banks (Neumann: land cells are simply not
   neighbours), Laplace's equation everywhere else. Water follows -grad phi:
   along the channel, faster through narrows (continuity), nearly still in dead-end arms, where the
   potential is almost flat. Water not joined to that body gets no current at all.
2. **Cross-channel profile.** Potential flow slips along the banks, a real river does not. The bed is
   taken to deepen linearly away from the bank, depth ~ min(1, d / d_ref) at distance d, and the local
   depth-averaged speed to follow Manning's formula, U ~ depth ** (2/3) (Chow 1959, Open-Channel
   Hydraulics, ch. 5; the "local depth" idea behind lateral-distribution methods such as Shiono &
   Knight 1991, J. Fluid Mech. 222). So the speed is highest mid-channel and falls to zero at the
   banks, strongly enough that a vessel pushing upstream gains by keeping near a bank.
3. **Scale.** The field is scaled so its discharge-weighted mean speed, sum |u|^2 / sum |u| over the
   body's water cells (the speed averaged over the water as it moves past), is `mean_current` m/s. A
   plain mean over all cells would let still backwaters and open bays, which carry no flow (most of
   the inner sea on the Achao map), dilute it and inflate the channels. Local peaks are then capped at
   `peak_ratio` x the mean (rarely reached: next to a boundary disc in open water, in narrows).

`velocity(points)` interpolates bilinearly between cell centres (land cells count as still water, so
the speed also fades into the banks between cells) and is zero on land and outside the map. Tides:
`flow.scaled(-1)` reverses the stream, `FlowField.zero(grid)` is slack water.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from rivernav.errors import RivernavError
from rivernav.maps import GridMap, as_points, grid_sha256

MEAN_CURRENT = 0.5  # m/s, the kit's one default river current (discharge-weighted mean); our choice: a gentle stream
# m/s: the strongest tidal current measured (Saltstraumen, Norway, ~20 knots); a mean above it is a typo (50, 1e300)
MAX_MEAN_CURRENT = 10.0


def check_mean_current(value, name: str = "mean_current") -> float:
    """`value` as a float if it is a finite speed in 0..MAX_MEAN_CURRENT m/s, else one RivernavError."""
    real = isinstance(value, int | float | np.number) and not isinstance(value, bool | np.bool_)
    if not (real and np.isfinite(value) and 0 <= value <= MAX_MEAN_CURRENT):
        raise RivernavError(f"{name} must be a finite speed >= 0 m/s, at most {MAX_MEAN_CURRENT:g} (the strongest "
                            f"tidal current known), e.g. {MEAN_CURRENT}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class FlowConfig:
    """Knobs of `FlowField.from_map`; the defaults suit the bundled river maps."""

    # Speed ~ (d / d_ref) ** exponent across the channel: 2/3 is Manning's U ~ depth^(2/3) (Chow 1959) on a
    # bed deepening linearly from the bank; 1/7 (Prandtl's law, Chen 1991) gives a much flatter profile.
    profile_exponent: float = 2 / 3
    # d_ref, metres, where the bed reaches full depth; None = the 90th percentile of the distance to the
    # bank over the body (our choice: a global stand-in for the channel half-width, so only the widest
    # cells flow at full speed, and no cross-section needs to be measured).
    profile_distance: float | None = None
    # Local speed cap as a multiple of the mean (our choice: keeps a near-singular inflow next to a
    # boundary disc in open water from dominating max_speed, which sets EnergyCost's lower bound).
    peak_ratio: float = 3.0
    # Radius of the boundary discs as a fraction of the point's distance to the bank (our choice: 1,
    # so the inflow disc spans the channel cross-section like an inflow boundary), at least one cell.
    boundary_radius: float = 1.0


# Potential solves are cached per (grid, upstream, downstream, config): notebooks, planners and the env
# ask for the same field again and again (any mean speed), and Achao's ~330k water cells take 3-6 s.
_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_CACHE_SIZE = 16


@dataclass(frozen=True, eq=False)
class FlowField:
    """Current velocity (m/s, x east and y north) at each cell centre of `grid`; zero on land."""

    grid: GridMap
    u: np.ndarray  # HxW, m/s toward east
    v: np.ndarray  # HxW, m/s toward north
    description: str = ""

    def __post_init__(self):
        u = np.array(self.u, dtype=float)
        v = np.array(self.v, dtype=float)
        if u.shape != self.grid.shape or v.shape != self.grid.shape:
            raise RivernavError(f"u and v must have the map's shape {self.grid.shape}, got {u.shape} and {v.shape}")
        if not (np.isfinite(u).all() and np.isfinite(v).all()):
            raise RivernavError("u and v must be finite everywhere (use 0 for still water)")
        u[self.grid.occupancy] = 0.0
        v[self.grid.occupancy] = 0.0
        for name, arr in (("u", u), ("v", v)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        # Cell values padded by one still-water ring, stacked for a single gather in `velocity`.
        object.__setattr__(self, "_padded", np.pad(np.stack((u, v), axis=-1), ((1, 1), (1, 1), (0, 0))))
        # The field never changes, so its peak is found once: every EnergyCost reads it (a replan makes one).
        object.__setattr__(self, "_max_speed", float(np.hypot(u, v).max()))

    # ----- constructors ----------------------------------------------------------------------
    @classmethod
    def zero(cls, grid: GridMap) -> FlowField:
        """Still water everywhere (slack tide, a lake)."""
        return cls(grid, np.zeros(grid.shape), np.zeros(grid.shape), "still water")

    @classmethod
    def from_map(
        cls,
        grid: GridMap,
        mean_current: float = MEAN_CURRENT,
        upstream=None,
        downstream=None,
        config: FlowConfig | None = None,
    ) -> FlowField:
        """A river current from `upstream` to `downstream` (x, y metres), `mean_current` m/s on average.

        The average is discharge-weighted (sum |u|^2 / sum |u| over the water body), so still bays do not
        count; mean_current = 0 gives still water. upstream and downstream default to the map's
        `default_start` and `default_goal`, so planning from the default start to the default goal runs
        with the stream.
        """
        config = config or FlowConfig()
        _check_config(config)
        mean_current = check_mean_current(mean_current)
        upstream = _endpoint(grid, upstream, grid.default_start, "upstream", "default_start")
        downstream = _endpoint(grid, downstream, grid.default_goal, "downstream", "default_goal")
        desc = f"current {mean_current:g} m/s (discharge-weighted mean) from {_fmt(upstream)} to {_fmt(downstream)} m"
        if mean_current == 0:
            return cls(grid, np.zeros(grid.shape), np.zeros(grid.shape), desc)
        u_unit, v_unit = _unit_field(grid, upstream, downstream, config)
        raw = np.hypot(u_unit, v_unit)
        gain = mean_current / _discharge_weighted_mean(raw[_body_mask(grid, upstream)])
        factor = np.minimum(gain, config.peak_ratio * mean_current / np.maximum(raw, 1e-300))
        return cls(grid, u_unit * factor, v_unit * factor, desc)

    def scaled(self, factor: float) -> FlowField:
        """The same field times `factor` (e.g. -1 for the reversed tidal stream, 0 for slack water)."""
        real = isinstance(factor, int | float | np.integer | np.floating) and not isinstance(factor, bool)
        if not (real and np.isfinite(factor)):
            raise RivernavError(f"factor must be a finite number, got {factor}")
        return FlowField(self.grid, self.u * factor, self.v * factor, f"{factor:g} x ({self.description})")

    # ----- queries ---------------------------------------------------------------------------
    @property
    def speed(self) -> np.ndarray:
        """HxW current speed in m/s at the cell centres."""
        return np.hypot(self.u, self.v)

    @property
    def max_speed(self) -> float:
        """An upper bound of |velocity(p)| over the whole map (bilinear weights never exceed the corners)."""
        return self._max_speed

    def discharge_mean_speed(self) -> float:
        """Discharge-weighted mean speed over the water, sum |u|^2 / sum |u| (m/s; 0 for still water)."""
        return _discharge_weighted_mean(self.speed[~self.grid.occupancy])

    def velocity(self, points) -> np.ndarray:
        """(N, 2) current in m/s at the points: bilinear between cell centres, zero on land and outside."""
        pts = as_points(points)
        h, w = self.grid.shape
        cc = _centre_coords(self.grid, pts)
        cc = np.clip(np.nan_to_num(cc, nan=-2.0), -1.0, np.array([w, h], dtype=float))
        lo = np.floor(cc).astype(np.int64)
        frac = cc - lo
        c0, r0 = lo[:, 0] + 1, lo[:, 1] + 1  # +1 for the padding ring
        c1, r1 = np.minimum(c0 + 1, w + 1), np.minimum(r0 + 1, h + 1)
        fx, fy = frac[:, :1], frac[:, 1:]
        pad = self._padded
        out = (pad[r0, c0] * (1 - fx) + pad[r0, c1] * fx) * (1 - fy) + (pad[r1, c0] * (1 - fx) + pad[r1, c1] * fx) * fy
        on_water = np.isfinite(pts).all(axis=1)
        on_water[on_water] = self.grid.is_free(pts[on_water])
        out[~on_water] = 0.0
        return out

    def __repr__(self) -> str:
        return f"FlowField({self.grid.name!r}, {self.description}, max {self.max_speed:.2f} m/s)"


# ----- building the field --------------------------------------------------------------------
@lru_cache(maxsize=4)
def flow_for(grid: GridMap, mean_current: float) -> FlowField:
    """The river current on `grid` for planning and simulation alike (cached: one map serves many episodes).

    A map without `default_start`/`default_goal` has no upstream and downstream, so no current: still water.
    """
    if mean_current == 0 or grid.default_start is None or grid.default_goal is None:
        return FlowField.zero(grid)
    return FlowField.from_map(grid, mean_current=mean_current)


def _check_config(config: FlowConfig) -> None:
    if not (np.isfinite(config.profile_exponent) and config.profile_exponent > 0):
        raise RivernavError(f"profile_exponent must be > 0, got {config.profile_exponent}")
    if config.profile_distance is not None and not (config.profile_distance > 0):
        raise RivernavError(f"profile_distance must be a positive distance in metres, got {config.profile_distance}")
    if not (config.peak_ratio > 1):
        raise RivernavError(f"peak_ratio must be > 1 (the cap is a multiple of the mean), got {config.peak_ratio}")
    if not (config.boundary_radius > 0):
        raise RivernavError(f"boundary_radius must be > 0, got {config.boundary_radius}")


def _centre_coords(grid: GridMap, pts: np.ndarray) -> np.ndarray:
    """Continuous (col, row) with cell centres at integers; row 0 is the north edge (as `occupancy`)."""
    return np.column_stack((pts[:, 0] / grid.resolution - 0.5, grid.shape[0] - pts[:, 1] / grid.resolution - 0.5))


def _fmt(p) -> str:
    return f"({p[0]:.0f}, {p[1]:.0f})"


def _endpoint(grid: GridMap, point, default, what: str, attr: str) -> tuple[float, float]:
    if point is None:
        point = default
    if point is None:
        raise RivernavError(f"map {grid.name!r} has no {attr}; pass {what}=(x, y) in metres on water")
    return tuple(float(c) for c in grid.validate_point(point, what))


def _body_mask(grid: GridMap, upstream) -> np.ndarray:
    labels = grid.components(0.0)
    r, c = grid.world_to_cell([upstream])[0]
    return labels == labels[r, c]


def _unit_field(grid: GridMap, upstream, downstream, config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """-grad phi times the bank profile, before scaling to the mean speed (cached in memory; read from
    `rivernav.flow_store` when `make class` stored this very solve)."""
    key = (grid_sha256(grid.occupancy), grid.resolution, upstream, downstream, config)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        from rivernav import flow_store  # `make class` stores the solves of the bundled maps

        stored = flow_store.load(grid, upstream, downstream, config)
        _CACHE[key] = stored if stored is not None else _solve_unit_field(grid, upstream, downstream, config)
    return _CACHE[key]


def _solve_unit_field(grid: GridMap, upstream, downstream, config: FlowConfig):
    if not grid.connected([upstream], [downstream])[0]:
        raise RivernavError(
            f"upstream {_fmt(upstream)} and downstream {_fmt(downstream)} m are not in the same body of "
            f"water on map {grid.name!r}; pick two points the river joins"
        )
    body = _body_mask(grid, upstream)
    source = _disc(grid, upstream, body, config.boundary_radius)
    sink = _disc(grid, downstream, body, config.boundary_radius)
    if (source & sink).any():
        raise RivernavError(
            f"upstream {_fmt(upstream)} and downstream {_fmt(downstream)} m are too close: their boundary "
            "discs overlap; move them apart or lower FlowConfig.boundary_radius"
        )
    phi = _potential(body, source, sink)
    gx, gy = _gradient(phi, body, grid.resolution)
    profile = _bank_profile(grid.distance_field, body, config)
    return -gx * profile, -gy * profile


def _disc(grid: GridMap, point, body: np.ndarray, fraction: float) -> np.ndarray:
    """Water cells of the body within `fraction` x (the point's distance to the bank) of the point."""
    radius = max(fraction * float(grid.clearance([point])[0]), grid.resolution)
    h, w = grid.shape
    rows, cols = np.ogrid[0:h, 0:w]
    centre = _centre_coords(grid, as_points(point))[0]
    return body & ((cols - centre[0]) ** 2 + (rows - centre[1]) ** 2 <= (radius / grid.resolution) ** 2)


def _potential(body: np.ndarray, source: np.ndarray, sink: np.ndarray) -> np.ndarray:
    """Potential of a unit inflow spread over `source` and drained over `sink`, no flux through banks.

    Solves L phi = q on the body's 4-neighbour graph Laplacian L (Neumann at land by construction),
    q = +1/|source| on source cells and -1/|sink| on sink cells. Spreading the inflow over a disc that
    spans the channel, rather than fixing phi there, keeps the current defined (and finite) inside the
    discs too: it builds up across the inflow disc and dies away across the outflow disc.
    """
    h, w = body.shape
    index = np.full(body.shape, -1, dtype=np.int64)
    index[body] = np.arange(body.sum())
    n = int(body.sum())
    pairs = []
    for dr, dc in ((0, 1), (1, 0)):  # each neighbour pair once
        a, b = (slice(0, h - dr), slice(0, w - dc)), (slice(dr, h), slice(dc, w))
        link = body[a] & body[b]
        pairs.append((index[a][link], index[b][link]))
    i = np.concatenate([p[0] for p in pairs])
    j = np.concatenate([p[1] for p in pairs])
    adjacency = sparse.csr_matrix((np.ones(2 * i.size), (np.concatenate((i, j)), np.concatenate((j, i)))), (n, n))
    lap = sparse.diags(np.asarray(adjacency.sum(axis=1)).ravel()) - adjacency
    q = source[body] / source.sum() - sink[body] / sink.sum()
    # L is singular (phi is defined up to a constant): pin phi = 0 at one sink cell and drop its equation.
    pin = int(np.flatnonzero(sink[body])[0])
    keep = np.flatnonzero(np.arange(n) != pin)
    phi_body = np.zeros(n)
    phi_body[keep] = spsolve(lap[keep][:, keep].tocsc(), q[keep])
    phi = np.zeros(body.shape)
    phi[body] = phi_body
    return phi


def _gradient(phi: np.ndarray, body: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """d(phi)/dx (east) and d(phi)/dy (north), averaging the one-sided differences to water neighbours."""
    grads = []
    for axis, sign in ((1, 1.0), (0, -1.0)):  # columns grow east; rows grow south, so y = -row
        fwd = np.zeros_like(phi)
        bwd = np.zeros_like(phi)
        has_fwd = np.zeros_like(body)
        has_bwd = np.zeros_like(body)
        n = phi.shape[axis]
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(0, n - 1), slice(1, n)
        lo, hi = tuple(lo), tuple(hi)
        link = body[lo] & body[hi]
        diff = np.where(link, phi[hi] - phi[lo], 0.0)
        fwd[lo], has_fwd[lo] = diff, link
        bwd[hi], has_bwd[hi] = diff, link
        count = has_fwd.astype(float) + has_bwd
        grads.append(sign * (fwd + bwd) / np.maximum(count, 1) / resolution * body)
    return grads[0], grads[1]


def _bank_profile(distance: np.ndarray, body: np.ndarray, config: FlowConfig) -> np.ndarray:
    d_ref = config.profile_distance or float(np.percentile(distance[body], 90))
    return np.minimum(distance / d_ref, 1.0) ** config.profile_exponent * body


def _discharge_weighted_mean(speed: np.ndarray) -> float:
    total = float(speed.sum())
    return float((speed**2).sum()) / total if total > 0 else 0.0


# ----- storing the bundled maps' currents (make class) -----------------------------------------
def store_currents(map_names, folder=None) -> list:
    """Solve the current of each named map at its default start and goal and store it (`rivernav.flow_store`)."""
    from rivernav import flow_store
    from rivernav.maps import load_map

    written = []
    for name in map_names:
        grid = load_map(name)
        if grid.default_start is None or grid.default_goal is None:
            continue  # no upstream and downstream: still water, nothing to solve
        config = FlowConfig()
        upstream = _endpoint(grid, None, grid.default_start, "upstream", "default_start")
        downstream = _endpoint(grid, None, grid.default_goal, "downstream", "default_goal")
        field = _solve_unit_field(grid, upstream, downstream, config)
        written.append(flow_store.save(grid, upstream, downstream, config, field, folder))
    return written
