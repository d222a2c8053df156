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

import numpy as np

from rivernav.maps import GridMap

OBS_DIM = 36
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
    """Angle(s) in [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def to_body(vectors: np.ndarray, heading: float) -> np.ndarray:
    """World (east, north) vectors (N, 2) to body (forward, left) for a vessel with `heading`."""
    c, s = np.cos(heading), np.sin(heading)
    return np.column_stack((c * vectors[:, 0] + s * vectors[:, 1], -s * vectors[:, 0] + c * vectors[:, 1]))


def norm_clip(vectors: np.ndarray, scale: float) -> np.ndarray:
    """vectors / max(|v|, scale): below `scale` linear, beyond it the unit direction."""
    norm = np.hypot(vectors[:, 0], vectors[:, 1])
    return vectors / np.maximum(norm, scale)[:, None]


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
    obs[2] = ((heading + math.pi) % (2 * math.pi) - math.pi) / math.pi
    obs[3:5] = scaled[0]
    obs[5] = min(norm[0] / math.hypot(grid.width, grid.height), 1.0)
    obs[6 : 6 + 2 * k] = scaled[1 : 1 + k].ravel()
    if m:
        obs[16 : 16 + 4 * m] = np.hstack((scaled[1 + k : 1 + k + m], scaled[1 + k + m :])).ravel()
    rays = grid.ray_distances(position[None, :], (heading + TENTACLE_OFFSETS)[None, :], sensor_range)[0]
    obs[28:36] = 2 * rays / sensor_range - 1
    obs = np.clip(obs, -1.0, 1.0).astype(np.float32)  # float32 of a value in [-1, 1] stays in [-1, 1]
    return obs, {"rays": rays, "seen": seen, "waypoints": waypoints}
