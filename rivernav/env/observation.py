"""The paper's 36-dim state vector, built with NumPy in one pass, every entry in [-1, 1].

Layout (index: meaning, normalisation):

- 0-2 ego: x, y scaled by the map extent to [-1, 1] (2 x / width - 1, 2 y / height - 1); heading
  wrapped to [-pi, pi) and divided by pi. The paper gives the ego state three numbers, so the heading
  is one angle rather than (cos, sin); the wrap at +-pi is the price.
- 3-5 goal: (dx, dy) in the vessel's body frame (forward, left) divided by max(distance, sensor
  range), so direction is kept at any distance and resolved finely within the last 500 m; then the
  distance over the map diagonal, in [0, 1].
- 6-15 the next five waypoints of the global path, (forward, left) each, scaled like the goal; zeros
  when fewer remain (paper).
- 16-27 the three nearest moving obstacles within sensor range, nearest first: relative position
  (forward, left) / sensor range, then relative velocity (obstacle minus own velocity over ground, body
  frame) / velocity scale (2 x vessel speed, a head-on closing speed), norm-clipped to 1; zeros when
  fewer are in range (paper).
- 28-35 eight range tentacles to land, 2 d / range - 1 (-1 touching land, +1 nothing within range),
  in the paper's order: front, front-45, right, rear-45, rear, rear+45, left, front+45, where the
  signed angles are counter-clockwise from the bow (so "front-45" is front-right).

Relative vectors are in the body frame so a policy learnt heading east also works heading north, and
on another map: what matters for steering is where things are relative to the bow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rivernav.maps import GridMap

OBS_DIM = 36
N_WAYPOINTS = 5  # paper: the next five waypoints (10 of the 36 numbers)
N_OBSERVED_OBSTACLES = 3  # paper: the three nearest moving obstacles (12 of the 36 numbers)
SLICES = {
    "ego": slice(0, 3),
    "goal": slice(3, 6),
    "waypoints": slice(6, 16),
    "obstacles": slice(16, 28),
    "tentacles": slice(28, 36),
}
# Counter-clockwise offsets from the bow, in the paper's order.
TENTACLE_OFFSETS = np.deg2rad([0.0, -45.0, -90.0, -135.0, 180.0, 135.0, 90.0, 45.0])
TENTACLE_NAMES = ["front", "front-45", "right", "rear-45", "rear", "rear+45", "left", "front+45"]
LABELS = (
    ["ego x", "ego y", "ego heading"]
    + ["goal fwd", "goal left", "goal dist"]
    + [f"wp{i} {c}" for i in range(1, 6) for c in ("fwd", "left")]
    + [f"obs{i} {c}" for i in range(1, 4) for c in ("fwd", "left", "v fwd", "v left")]
    + [f"ray {n}" for n in TENTACLE_NAMES]
)


def wrap_angle(angle):
    """Angle(s) in [-pi, pi): a float for a float (the env's per-step heading), an array for an array."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def nearest_obstacles(position: np.ndarray, obstacles: np.ndarray, k: int, sensor_range: float) -> np.ndarray:
    """Indices of up to `k` obstacles within `sensor_range`, nearest first."""
    if len(obstacles) == 0:
        return np.empty(0, dtype=np.int64)
    dist = np.hypot(*(obstacles - position).T)
    order = np.argsort(dist, kind="stable")[:k]
    return order[dist[order] <= sensor_range]


def observe(
    grid: GridMap,
    position: np.ndarray,
    heading: float,
    ground_velocity: np.ndarray,
    goal: np.ndarray,
    waypoints: np.ndarray,
    obstacle_pos: np.ndarray,
    obstacle_vel: np.ndarray,
    sensor_range: float,
    velocity_scale: float,
) -> tuple[np.ndarray, dict]:
    """The 36-dim float32 observation and its raw parts (metres) for drawing and tests."""
    seen = nearest_obstacles(position, obstacle_pos, 3, sensor_range)
    k, m = len(waypoints), len(seen)
    # Every relative vector at once: goal, waypoints, obstacle positions, obstacle velocities.
    rel = np.concatenate(((goal - position)[None], waypoints - position, obstacle_pos[seen] - position,
                          obstacle_vel[seen] - ground_velocity))
    c, s = math.cos(heading), math.sin(heading)
    body = rel @ np.array([[c, -s], [s, c]])  # rows (east, north) -> (forward, left)
    norm = np.hypot(body[:, 0], body[:, 1])
    scale = np.full(len(body), sensor_range)
    scale[1 + k + m :] = velocity_scale
    scaled = body / np.maximum(norm, scale)[:, None]
    obs = np.zeros(OBS_DIM)
    obs[0] = 2 * position[0] / grid.width - 1
    obs[1] = 2 * position[1] / grid.height - 1
    obs[2] = wrap_angle(heading) / math.pi
    obs[3:5] = scaled[0]
    obs[5] = min(norm[0] / math.hypot(grid.width, grid.height), 1.0)
    obs[6 : 6 + 2 * k] = scaled[1 : 1 + k].ravel()
    if m:
        obs[16 : 16 + 4 * m] = np.hstack((scaled[1 + k : 1 + k + m], scaled[1 + k + m :])).ravel()
    rays = tentacle_ranges(grid, position, heading, sensor_range)
    obs[28:36] = 2 * rays / sensor_range - 1
    obs = np.clip(obs, -1.0, 1.0).astype(np.float32)  # float32 of a value in [-1, 1] stays in [-1, 1]
    return obs, {"rays": rays, "seen": seen, "waypoints": waypoints}


def tentacle_ranges(grid: GridMap, position: np.ndarray, heading: float, sensor_range: float) -> np.ndarray:
    """Metres to land along the eight tentacles (`TENTACLE_NAMES` order), capped at `sensor_range`.

    Equal, to the last bit, to `grid.ray_distances(position[None], (heading + TENTACLE_OFFSETS)[None],
    sensor_range)[0]`: the same grid-line crossings and the same float arithmetic, compiled, walking each
    axis's lines outwards and stopping at its first blocked cell instead of testing every line in range.
    """
    angles = heading + TENTACLE_OFFSETS
    blocked = grid.padded_south_up(0.0)
    origin = grid.to_cell_coords(position[None, :])[0]
    steps = _ray_steps(blocked.flat, blocked.h, blocked.w, origin[0], origin[1], np.cos(angles), np.sin(angles),
                       sensor_range / grid.resolution)
    return steps * grid.resolution


@njit(cache=True, nogil=True, error_model="numpy")
def _ray_steps(flat, h, w, ou, ov, du, dv, max_steps):
    """Cells from (ou, ov) along each unit direction (du[i], dv[i]) to the first blocked cell, at most max_steps.

    Lines of constant u fix the entered column (the row is where the ray crosses the line), lines of constant
    v the entered row; the nearest blocked crossing of either family ends the ray, and a blocked start cell
    gives 0 (`rivernav.maps.raster.ray_cast`, written one ray and one line at a time).
    """
    lines = int(math.ceil(max_steps)) + 1
    out = np.empty(len(du))
    start_blocked = _blocked_at(flat, h, w, int(math.floor(ov)), int(math.floor(ou)))
    for i in range(len(du)):
        first = min(_first_crossing(flat, h, w, ou, ov, du[i], dv[i], lines, True),
                    _first_crossing(flat, h, w, ov, ou, dv[i], du[i], lines, False))
        out[i] = min(0.0 if start_blocked else first, max_steps)
    return out


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _first_crossing(flat, h, w, o, o_across, d, d_across, lines, fixes_column):
    """Ray parameter t of the first blocked cell entered across the lines of one axis (inf if none in range).

    Along one axis t grows with every line, so the first blocked crossing is that axis's nearest one."""
    forward = d > 0
    base = math.floor(o)
    for j in range(lines):
        line = base + 1 + j if forward else base - j
        t = (line - o) / d
        if not math.isfinite(t):
            return math.inf
        entered = int(line - (0.0 if forward else 1.0))
        across = int(math.floor(o_across + t * d_across))
        row, col = (across, entered) if fixes_column else (entered, across)
        if _blocked_at(flat, h, w, row, col):
            return t
    return math.inf


@njit(cache=True, nogil=True, inline="always")
def _blocked_at(flat, h, w, row, col):
    """`rivernav.maps.raster.PaddedGrid.at` for one cell: off the grid reads the blocked border."""
    return flat[(min(max(row, -1), h) + 1) * (w + 2) + min(max(col, -1), w) + 1]


def ray_ranges(obs: np.ndarray, sensor_range: float) -> np.ndarray:
    """Metres to land along the eight tentacles (`TENTACLE_NAMES` order): the inverse of 2 d / range - 1."""
    return (np.asarray(obs, float)[..., SLICES["tentacles"]] + 1.0) * sensor_range / 2.0


def observed_obstacles(obs: np.ndarray, sensor_range: float, velocity_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(positions m, relative velocities m/s), body frame (forward, left), of the obstacles in the state,
    nearest first; the empty (all-zero) slots left out.

    Positions within sensor range are exact; a relative speed beyond `velocity_scale` was norm-clipped
    when observed and reads as that speed.
    """
    block = np.asarray(obs, float)[SLICES["obstacles"]].reshape(3, 4)
    block = block[block.any(axis=1)]
    return block[:, :2] * sensor_range, block[:, 2:] * velocity_scale


@dataclass(frozen=True)
class ObservationView:
    """One state, decoded by name: body-frame vectors (forward, left) and distances in metres.

    `goal` and `waypoints` keep the observation's scaling (direction exact, length capped at 1 beyond
    the sensor range); `goal_distance` is the fraction of the map diagonal.
    """

    position: np.ndarray  # (x, y) scaled to [-1, 1] by the map extent
    heading: float  # radians, CCW from east, in [-pi, pi)
    goal: np.ndarray  # (2,)
    goal_distance: float
    waypoints: np.ndarray  # (k, 2), the observed ones (all-zero slots left out)
    obstacle_positions: np.ndarray  # (m, 2) metres
    obstacle_velocities: np.ndarray  # (m, 2) m/s, obstacle minus own velocity over ground
    rays: np.ndarray  # (8,) metres to land, `TENTACLE_NAMES` order


def decode(obs: np.ndarray, sensor_range: float, velocity_scale: float) -> ObservationView:
    """The named view of one 36-number state (the inverse of `observe`'s scaling where it is invertible)."""
    obs = np.asarray(obs, float)
    waypoints = obs[SLICES["waypoints"]].reshape(-1, 2)
    positions, velocities = observed_obstacles(obs, sensor_range, velocity_scale)
    return ObservationView(
        position=obs[0:2].copy(), heading=float(obs[2] * math.pi), goal=obs[3:5].copy(), goal_distance=float(obs[5]),
        waypoints=waypoints[waypoints.any(axis=1)], obstacle_positions=positions, obstacle_velocities=velocities,
        rays=ray_ranges(obs, sensor_range),
    )
