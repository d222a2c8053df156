"""Line-of-sight smoothing of a polyline: greedy shortcuts that never raise the path's cost.

A grid path zig-zags along 8 headings; most of its waypoints can go. From each anchor we look ahead
for the farthest later waypoint that is in sight (`grid.segments_free` at the clearance, exact) and
whose shortcut does not cost more than the stretch of path it replaces, and jump there.

The cost test is local but exact for any `SegmentCost`: a shortcut from waypoint i to j changes only
the segments between them and the turns at i and j, so we compare
    cost(prev -> i -> j -> next)   against   cost(prev -> i -> i+1 -> ... -> j -> next)
(the segment prev -> i and j -> next appear on both sides; their turning terms are what can differ).
Each accepted shortcut therefore lowers or keeps the cost of the whole path.
"""

from __future__ import annotations

import numpy as np

from rivernav.maps import GridMap, as_points

# Waypoints tested per vectorised visibility query. Our choice: one query of 64 segments costs about
# as much as a few single ones, and a whole window out of sight is our cue to stop looking farther.
LOOKAHEAD_WINDOW = 64
# Relative slack on the "does not raise the cost" test, so float rounding on collinear waypoints
# (where the shortcut costs exactly the same) does not block a harmless shortcut.
COST_SLACK = 1e-12


def _segment_costs(cost, a: np.ndarray, b: np.ndarray, prev: np.ndarray) -> np.ndarray:
    return np.asarray(cost.segment_costs(a, b, prev), dtype=float)


def shortcut_path(path, grid: GridMap, cost, clearance: float = 0.0, window: int = LOOKAHEAD_WINDOW) -> np.ndarray:
    """The polyline with greedy line-of-sight shortcuts taken; its end points are kept exactly."""
    path = as_points(path, "path")
    n = len(path)
    if n <= 2:
        return path.copy()
    nan = np.full((1, 2), np.nan)
    # original[m]: cost of segment m -> m+1 with its original predecessor m-1 (turning at m included).
    original = _segment_costs(cost, path[:-1], path[1:], np.vstack((nan, path[:-2])))
    prefix = np.concatenate(([0.0], np.cumsum(original)))  # prefix[k] = sum of original[:k]
    keep, prev, i = [0], nan[0], 0
    while i < n - 1:
        best = i + 1
        anchor = path[i : i + 1]
        first_seg = _segment_costs(cost, anchor, path[i + 1 : i + 2], prev[None])[0]
        for lo in range(i + 2, n, window):
            js = np.arange(lo, min(n, lo + window))
            visible = grid.segments_free(np.repeat(anchor, len(js), axis=0), path[js], clearance)
            if not visible.any():
                break
            js = js[visible]
            new = _segment_costs(cost, np.repeat(anchor, len(js), axis=0), path[js], np.repeat(prev[None], len(js), 0))
            old = first_seg + prefix[js] - prefix[i + 1]  # segments i+1 -> ... -> j, original predecessors
            inner = js < n - 1
            if inner.any():  # the segment leaving j: its turn at j sees i instead of j-1
                jn = js[inner]
                new[inner] += _segment_costs(cost, path[jn], path[jn + 1], np.repeat(anchor, len(jn), axis=0))
                old[inner] += original[jn]
            ok = new <= old + COST_SLACK * np.abs(old)
            if ok.any():
                best = int(js[ok].max())
        keep.append(best)
        prev, i = path[i], best
    return path[keep]
