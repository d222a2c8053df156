"""The global path as the agent sees it: progress along it, distance off it, and the next waypoints.

The vessel's progress is the arc length of its projection onto the path. The projection is searched
only within a window of arc length around the previous one, so a path that doubles back close to
itself (a meander) cannot make the progress jump, and the progress reward cannot be gamed.
"""

from __future__ import annotations

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import as_points


class PathGuide:
    """A polyline path with cumulative arc length, waypoints every `spacing` metres, and windowed projection."""

    def __init__(self, path, spacing: float, window: float):
        pts = as_points(path, "path")
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(np.diff(pts, axis=0) != 0, axis=1)  # repeated points make zero-length segments
        pts = pts[keep]
        if len(pts) < 2 or not np.isfinite(pts).all():
            raise RivernavError("path must hold at least two distinct finite (x, y) points in metres")
        self.points = pts
        self.seg_start = pts[:-1]
        self.seg_vec = np.diff(pts, axis=0)
        self.seg_len = np.hypot(*self.seg_vec.T)
        self.arc = np.concatenate(([0.0], np.cumsum(self.seg_len)))  # arc length at each vertex
        self.length = float(self.arc[-1])
        self._sx, self._sy = self.seg_start[:, 0].copy(), self.seg_start[:, 1].copy()
        self._vx, self._vy = self.seg_vec[:, 0].copy(), self.seg_vec[:, 1].copy()
        self._len2 = self.seg_len**2
        self.window = float(window)
        # Waypoints every `spacing` metres after the start, the goal itself last.
        s_wp = np.arange(spacing, self.length, spacing)
        self.waypoint_arc = np.append(s_wp, self.length)
        self.waypoints = self.point_at(self.waypoint_arc)

    def point_at(self, s: np.ndarray) -> np.ndarray:
        """Points at arc lengths `s` (clipped to the path)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self.arc, s, side="right") - 1, 0, len(self.seg_len) - 1)
        t = (s - self.arc[i]) / self.seg_len[i]
        return self.seg_start[i] + t[:, None] * self.seg_vec[i]

    def project(self, point: np.ndarray, s_prev: float) -> tuple[float, float]:
        """(arc length, distance) of the nearest path point to `point` within `window` of `s_prev`."""
        lo = np.searchsorted(self.arc, s_prev - self.window, side="right") - 1
        hi = np.searchsorted(self.arc, s_prev + self.window, side="left")
        lo, hi = max(int(lo), 0), min(max(int(hi), lo + 1), len(self.seg_len))
        # Column arrays rather than (n, 2) ones: this runs every step on a handful of segments.
        px, py = point[0] - self._sx[lo:hi], point[1] - self._sy[lo:hi]
        vx, vy = self._vx[lo:hi], self._vy[lo:hi]
        t = np.minimum(np.maximum((px * vx + py * vy) / self._len2[lo:hi], 0.0), 1.0)
        dist = np.hypot(px - t * vx, py - t * vy)
        k = int(np.argmin(dist))
        s = float(self.arc[lo + k] + t[k] * self.seg_len[lo + k])
        # Keep the projection inside the window even when the nearest foot lies just outside it.
        return min(max(s, s_prev - self.window), s_prev + self.window), float(dist[k])

    def next_waypoints(self, s: float, n: int) -> np.ndarray:
        """Up to `n` waypoints (metres) strictly ahead of arc length `s`; fewer near the end."""
        i = int(np.searchsorted(self.waypoint_arc, s, side="right"))
        return self.waypoints[i : i + n]

    def distance_to(self, points: np.ndarray) -> np.ndarray:
        """Distance (metres) from each point to the whole path, all segments at once."""
        rel = points[:, None, :] - self.seg_start[None, :, :]
        t = np.clip(np.einsum("nsk,sk->ns", rel, self.seg_vec) / self.seg_len**2, 0.0, 1.0)
        gap = rel - t[..., None] * self.seg_vec[None, :, :]
        return np.hypot(gap[..., 0], gap[..., 1]).min(axis=1)
