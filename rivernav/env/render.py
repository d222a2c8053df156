"""Drawing the env: the map, the global path, the traffic, the vessel and what it senses.

`draw_state(ax, env)` draws onto any matplotlib axes (the notebooks use it); `render_rgb(env)` draws
into an off-screen Agg canvas and returns the RGB frame for `render_mode="rgb_array"`.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rivernav.env.observation import TENTACLE_OFFSETS

LAND, WATER = (0.80, 0.74, 0.60), (0.72, 0.85, 0.95)


def map_image(grid) -> np.ndarray:
    """RGB image of land and water, row 0 north (imshow with origin='upper' and `grid.extent`)."""
    return np.where(grid.occupancy[..., None], LAND, WATER)


def draw_state(ax, env, sensed: bool = True, zoom: float | None = None) -> None:
    """The map, path, waypoints, goal, traffic and vessel; with `sensed`, the rays and seen obstacles too
    (where the vessel senses them: with sensing noise, this step's noisy positions, ringed).

    `zoom` (metres) crops to a square of that half-width around the vessel.
    """
    env = env.unwrapped
    ax.imshow(map_image(env.grid), extent=env.grid.extent, origin="upper", interpolation="nearest")
    path = env.guide.points
    ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=1.2, label="global path")
    ax.plot(*env.start, "o", color="tab:green", ms=6, label="start")
    ax.plot(*env.goal, "*", color="tab:red", ms=12, label="goal")
    obstacles = env.traffic.positions
    if len(obstacles):
        ax.scatter(obstacles[:, 0], obstacles[:, 1], s=25, color="tab:orange", edgecolor="k", zorder=4,
                   label="traffic")
        ax.quiver(obstacles[:, 0], obstacles[:, 1], env.traffic.velocities[:, 0], env.traffic.velocities[:, 1],
                  color="tab:orange", angles="xy", scale_units="xy", scale=1 / 120.0, width=0.004, zorder=4)
    x, y = env.position
    if sensed:
        parts = env.last_parts
        ends = env.position + parts["rays"][:, None] * np.column_stack(
            (np.cos(env.heading + TENTACLE_OFFSETS), np.sin(env.heading + TENTACLE_OFFSETS)))
        for end in ends:
            ax.plot([x, end[0]], [y, end[1]], "-", color="0.3", lw=0.8)
        wp = parts["waypoints"]
        if len(wp):
            ax.plot(wp[:, 0], wp[:, 1], "s", color="tab:purple", ms=5, label="next waypoints")
        sensed, _ = env.sensor.sense(env.traffic.positions, env.traffic.velocities)  # the truth without noise
        for i in parts["seen"]:
            ax.plot([x, sensed[i, 0]], [y, sensed[i, 1]], ":", color="tab:orange", lw=1.2)
        if env.sensor.sigma and len(parts["seen"]):
            seen = sensed[parts["seen"]]
            ax.scatter(seen[:, 0], seen[:, 1], s=40, facecolor="none", edgecolor="tab:red", zorder=5,
                       label="as sensed (noise)")
    ax.plot(x, y, "o", color="k", ms=6, label="vessel")
    ax.annotate("", xy=(x + 120 * math.cos(env.heading), y + 120 * math.sin(env.heading)), xytext=(x, y),
                arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.5})
    if zoom:  # a square window around the vessel, slid inside the map
        w, h = env.grid.width, env.grid.height
        half = min(zoom, w / 2, h / 2)
        cx, cy = min(max(x, half), w - half), min(max(y, half), h - half)
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")


def render_rgb(env, size_px: int = 480) -> np.ndarray:
    """The current state as an (size_px, size_px, 3) uint8 RGB frame."""
    dpi = 80
    fig = Figure(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    draw_state(ax, env, sensed=True)
    ax.set_axis_off()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def frame_route(ax, env, *extra_points, margin: float = 600.0) -> None:
    """Square view around the episode's path (and any extra (N, 2) points, e.g. a track), inside the map."""
    env = env.unwrapped
    pts = np.vstack([env.guide.points, *[np.asarray(p).reshape(-1, 2) for p in extra_points]])
    (x0, y0), (x1, y1) = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    half = min(max(x1 - x0, y1 - y0) / 2, env.grid.width / 2, env.grid.height / 2)
    cx = min(max((x0 + x1) / 2, half), env.grid.width - half)
    cy = min(max((y0 + y1) / 2, half), env.grid.height - half)
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
