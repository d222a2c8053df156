"""Synthetic teaching maps, built from plain geometry (no randomness, so always the same grid)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from rivernav.maps.grid import GridMap


def _cell_centres(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Column and row coordinates of every cell centre of a size x size grid."""
    rows, cols = np.mgrid[0:size, 0:size] + 0.5
    return cols, rows


def river_bend(size: int = 200, resolution: float = 10.0) -> GridMap:
    """A quarter-circle river bend from the west edge to the south edge, with an island mid-bend.

    200 x 200 cells at 10 m: a 2 km square. Channel 60 cells (600 m) wide; the island splits the
    bend into two passages of about 18 cells each.
    """
    cols, rows = _cell_centres(size)
    s = size / 200.0
    # Bend centred on the south-west corner: radius r measured from (col 0, row `size`).
    r = np.hypot(cols, size - rows)
    water = (r > 90 * s) & (r < 150 * s)
    island_c = np.array([120 * s * np.cos(np.pi / 4), size - 120 * s * np.sin(np.pi / 4)])
    island = np.hypot(cols - island_c[0], rows - island_c[1]) < 12 * s
    land = ~water | island
    start = (5 * s * resolution, (120 * s) * resolution)  # west end, mid-channel (y measured north)
    goal = (120 * s * resolution, 5 * s * resolution)  # south end, mid-channel
    return GridMap(
        land,
        resolution,
        name="river_bend",
        provenance={"source": "synthetic: rivernav.maps.synthetic.river_bend", "licence": "MIT"},
        default_start=start,
        default_goal=goal,
    )


def meander(size: int = 800, resolution: float = 25.0) -> GridMap:
    """An 800 x 800 meandering river (20 km at 25 m) with islands, narrow passages and dead-end arms.

    The centre line is a sine of 1.5 periods across the map; the channel is 30 cells wide with two
    islands that leave 6-cell passages, one 7-cell narrows, and two side arms that lead nowhere, so
    planners must find the way through rather than along the widest water.
    """
    cols, rows = _cell_centres(size)
    k = size / 800.0
    x = np.linspace(0, size, 8 * size)
    centre = np.column_stack((x, size / 2 + 250 * k * np.sin(2 * np.pi * 1.5 * x / size)))
    dist, nearest = cKDTree(centre).query(np.column_stack((cols.ravel(), rows.ravel())))
    dist, along = dist.reshape(cols.shape), centre[nearest, 0].reshape(cols.shape)
    half_width = np.full(cols.shape, 15.0 * k)
    narrows = np.abs(along - 0.62 * size) < 12 * k
    half_width[narrows] = 3.5 * k
    water = dist < half_width
    for frac, length in ((0.18, 30), (0.85, 20)):  # dead-end side arms, straight north from the channel
        cx = frac * size
        cy = size / 2 + 250 * k * np.sin(2 * np.pi * 1.5 * cx / size)
        water |= (np.abs(cols - cx) < 5 * k) & (rows < cy) & (rows > cy - (15 + length * 4) * k)
    land = ~water
    for frac in (0.33, 0.48):  # islands on the centre line: two passages of ~6 cells each side
        i = int(frac * (len(centre) - 1))
        land |= np.hypot(cols - centre[i, 0], rows - centre[i, 1]) < 9 * k
    start_cell = centre[int(0.01 * len(centre))]
    goal_cell = centre[int(0.99 * len(centre))]
    to_world = lambda c: (float(c[0] * resolution), float((size - c[1]) * resolution))  # noqa: E731
    return GridMap(
        land,
        resolution,
        name="meander",
        provenance={"source": "synthetic: rivernav.maps.synthetic.meander", "licence": "MIT"},
        default_start=to_world(start_cell),
        default_goal=to_world(goal_cell),
    )
