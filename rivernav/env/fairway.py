"""The fairway of a river map: its centre line (the middle of the main channel, from the map's default start
to its default goal), arc-length access to a polyline, and the narrow reaches along it. Fairway traffic
(`rivernav.env.traffic.VesselTraffic`) sails lanes beside this line; the COLREG runs start own ship on it."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import GridMap

#: m between the centreline's points; cells averaged along it to smooth the staircase of grid steps.
CENTRELINE_SPACING = 100.0
CENTRELINE_SMOOTHING = 9


@lru_cache(maxsize=4)
def fairway_centreline(grid: GridMap, clearance: float) -> np.ndarray:
    """The fairway's centre line, from the map's default start to its default goal (downstream).

    The cheapest 8-connected grid path on water at least `clearance` m from land (or the map's edge),
    each step costing its length / (distance to land)^2: far from both banks is cheap, so the path
    follows the middle of the channel (the ridge of the distance field), where the shortest route would
    cut every bend close to its inner bank. Smoothed along the path and resampled every CENTRELINE_SPACING m.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    if grid.default_start is None or grid.default_goal is None:
        raise RivernavError(f"map {grid.name!r} has no default start and goal, so no fairway; use "
                            "PaperTraffic() there, or a map with a main channel")
    from scipy import ndimage

    water = np.pad(~grid.occupancy, 1, constant_values=False)  # the map's edge counts as a bank
    depth = ndimage.distance_transform_edt(water)[1:-1, 1:-1] * grid.resolution
    free = depth >= max(clearance, grid.resolution)
    index = np.full(depth.shape, -1)
    index[free] = np.arange(int(free.sum()))
    rows, cols, weights = [], [], []
    ra, ca = np.nonzero(free)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # each undirected edge once, then both ways
        rb, cb = ra + dr, ca + dc
        ok = (rb < depth.shape[0]) & (cb >= 0) & (cb < depth.shape[1])
        ok[ok] = free[rb[ok], cb[ok]]
        a, b = (ra[ok], ca[ok]), (rb[ok], cb[ok])
        cost = np.hypot(dr, dc) * grid.resolution * 0.5 * (depth[a] ** -2.0 + depth[b] ** -2.0)
        rows += [index[a], index[b]]
        cols += [index[b], index[a]]
        weights += [cost, cost]
    n = int(free.sum())
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    start, goal = (int(index[tuple(grid.world_to_cell([p])[0])]) for p in (grid.default_start, grid.default_goal))
    if start < 0 or goal < 0:
        raise RivernavError(f"map {grid.name!r}: the default start or goal lies within {clearance} m of land")
    _, previous = dijkstra(graph, indices=start, return_predecessors=True)
    if previous[goal] < 0:
        raise RivernavError(f"no fairway between the default start and goal of map {grid.name!r}")
    chain = [goal]
    while chain[-1] != start:
        chain.append(int(previous[chain[-1]]))
    cells = np.argwhere(free)[np.array(chain[::-1])]
    points = grid.cell_to_world(cells)
    k = CENTRELINE_SMOOTHING
    if len(points) > k:
        padded = np.concatenate((np.repeat(points[:1], k // 2, 0), points, np.repeat(points[-1:], k // 2, 0)))
        points = np.column_stack([np.convolve(padded[:, i], np.ones(k) / k, mode="valid") for i in range(2)])
    line = Polyline(points)
    return line.frame(np.linspace(0.0, line.length, max(int(line.length / CENTRELINE_SPACING), 2) + 1))[0]


class Polyline:
    """Arc-length access to a polyline: point, unit tangent and left normal at arc lengths s."""

    def __init__(self, points: np.ndarray):
        points = np.asarray(points, dtype=float)
        keep = np.concatenate(([True], np.hypot(*np.diff(points, axis=0).T) > 1e-9))
        self.points = points[keep]
        seg = np.diff(self.points, axis=0)
        self.seg_length = np.hypot(*seg.T)
        self.tangents = seg / self.seg_length[:, None]
        self.arc = np.concatenate(([0.0], np.cumsum(self.seg_length)))
        self.length = float(self.arc[-1])

    def frame(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points, tangents, left normals) at arc lengths `s` (clipped to the line)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self.arc, s, side="right") - 1, 0, len(self.tangents) - 1)
        t = self.tangents[i]
        return self.points[i] + (s - self.arc[i])[..., None] * t, t, np.stack((-t[..., 1], t[..., 0]), axis=-1)


def narrow_reaches(arc: np.ndarray, width: np.ndarray, narrows_width: float) -> np.ndarray:
    """(M, 2) arc-length intervals [top, bottom] (m) where the channel's `width` across the centre line, at
    the centre line's points `arc`, is below `narrows_width`; each run of such points widened by half a
    point spacing either way. None when `narrows_width` is 0."""
    narrow = np.asarray(width) < narrows_width
    if not narrow.any():
        return np.empty((0, 2))
    half = 0.5 * float(np.median(np.diff(arc))) if len(arc) > 1 else 0.0
    edges = np.diff(np.concatenate(([0], narrow.astype(int), [0])))
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return np.column_stack((np.maximum(arc[first] - half, 0.0), np.minimum(arc[last] + half, arc[-1])))
