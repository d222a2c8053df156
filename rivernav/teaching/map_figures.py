"""Notebook 01's map drawing and map numbers: land grey, water white, and what each real map measures."""

from __future__ import annotations

import numpy as np

from rivernav.maps import load_map


def draw_land(ax, grid, title: str = ""):
    """The map's land in grey and water in white, in km, titled with `title` or the map's name."""
    ax.imshow(grid.occupancy, extent=np.array(grid.extent) / 1000, cmap="Greys", vmin=0, vmax=1.6)
    ax.set(xlabel="x east [km]", ylabel="y north [km]", title=title or grid.name)


def map_numbers(name: str, clearance_m: float) -> dict:
    """One bundled map's size, resolution, water share, free share at `clearance_m` and start-goal distance."""
    g = load_map(name)
    s, t = np.array(g.default_start), np.array(g.default_goal)
    return {"map": name, "cells": f"{g.shape[0]}x{g.shape[1]}", "m_per_cell": g.resolution,
            "km": f"{g.width / 1000:.1f} x {g.height / 1000:.1f}", "water_%": round(100 * g.water_fraction, 1),
            f"free_at_{clearance_m:g}m_%": round(100 * (~g.blocked(clearance_m)).mean(), 1),
            "start_goal_km": round(np.hypot(*(t - s)) / 1000, 2)}
