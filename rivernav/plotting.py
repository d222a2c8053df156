"""Matplotlib drawings of maps, routes and episodes. Drawing only: nothing here computes a result."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from rivernav.maps import GridMap

LAND = ListedColormap(["#dbe9f4", "#8c7b5e"])  # water, land
ROUTE_COLOURS = {"length": "#1f77b4", "energy": "#d62728", "trajectory": "#2ca02c", "dqn": "#9467bd"}


def draw_map(ax, grid: GridMap, endpoints: bool = True, km: bool = True, start=None, goal=None):
    """The occupancy grid in metres (or km), north up, with a start and goal: `start` and `goal` (metres) if
    given, else the map's default start and goal if it has them."""
    scale = 1e-3 if km else 1.0
    ext = [e * scale for e in grid.extent]
    ax.imshow(grid.occupancy, cmap=LAND, extent=ext, origin="upper", interpolation="nearest", vmin=0, vmax=1)
    start = grid.default_start if start is None else start
    goal = grid.default_goal if goal is None else goal
    if endpoints and start is not None and goal is not None:
        ax.plot(*(np.array(start) * scale), "o", color="#2ca02c", ms=8, label="start", zorder=5)
        ax.plot(*(np.array(goal) * scale), "*", color="#d62728", ms=13, label="goal", zorder=5)
    unit = "km" if km else "m"
    ax.set_xlabel(f"x east [{unit}]")
    ax.set_ylabel(f"y north [{unit}]")
    ax.set_aspect("equal")
    return ax


def draw_path(ax, path, km: bool = True, **style):
    """A polyline in metres, drawn in km by default."""
    path = np.asarray(path, dtype=float)
    if len(path):
        scale = 1e-3 if km else 1.0
        ax.plot(path[:, 0] * scale, path[:, 1] * scale, **{"lw": 2, **style})
    return ax


def draw_episode(ax, grid: GridMap, record, title: str | None = None, km: bool = True):
    """The planned route, the sailed trajectory and where the episode ended."""
    draw_map(ax, grid, endpoints=False, km=km)
    draw_path(ax, record.planned_path, km=km, color=ROUTE_COLOURS["energy"], ls="--", lw=1.5, label="last plan")
    draw_path(ax, record.trajectory, km=km, color=ROUTE_COLOURS["trajectory"], label="sailed")
    scale = 1e-3 if km else 1.0
    end = record.trajectory[-1] * scale
    ax.plot(*end, "X" if not record.success else "*", color="k", ms=10, label=record.outcome)
    ax.set_title(title or f"seed {record.seed}: {record.outcome}, {record.replans} replans")
    return ax


def zoom_to(ax, points, margin: float = 500.0, km: bool = True):
    """Limit the axes to the points' bounding box plus a margin (metres)."""
    pts = np.asarray(points, dtype=float)
    scale = 1e-3 if km else 1.0
    lo, hi = (pts.min(axis=0) - margin) * scale, (pts.max(axis=0) + margin) * scale
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    return ax


def new_figure(ncols: int = 1, size: float = 5.0, **kw):
    """A row of square axes, a consistent size across notebooks."""
    fig, axes = plt.subplots(1, ncols, figsize=(size * ncols, size), **kw)
    return fig, axes


def animate_episode(grid: GridMap, record, margin: float = 600.0, every: int = 1, interval: int = 80):
    """A matplotlib animation of an episode: the vessel's track growing, traffic moving, the route."""
    from matplotlib.animation import FuncAnimation

    fig, ax = plt.subplots(figsize=(6, 6))
    draw_map(ax, grid, endpoints=False)
    draw_path(ax, record.planned_path, color=ROUTE_COLOURS["energy"], ls="--", lw=1.2, label="route")
    zoom_to(ax, np.vstack((record.trajectory, record.planned_path)), margin)
    (track,) = ax.plot([], [], color=ROUTE_COLOURS["trajectory"], lw=2, label="vessel")
    (boats,) = ax.plot([], [], "o", color="#ff7f0e", ms=6, label="traffic")
    ax.legend(loc="lower left")
    frames = range(0, len(record.trajectory), max(1, every))

    def update(i):
        t = record.trajectory[: i + 1] / 1000
        track.set_data(t[:, 0], t[:, 1])
        if record.traffic:
            b = record.traffic[min(i, len(record.traffic) - 1)] / 1000
            boats.set_data(b[:, 0], b[:, 1])
        ax.set_title(f"step {i}: {record.outcome if i == len(record.trajectory) - 1 else 'sailing'}")
        return track, boats

    return fig, FuncAnimation(fig, update, frames=frames, interval=interval, blit=False)
