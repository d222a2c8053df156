"""Time to run straight tracks through a gridded current: the vectorised integral behind `EnergyCost`.

A vessel holding a track with unit tangent t at speed V through the water, in a current c, makes good
g = c.t + sqrt(V^2 - |c x t|^2) over the ground (see `rivernav.energy.ground_speed`). The time of a
segment is the integral of ds / g along it, taken by the midpoint rule on n equal pieces (n = ceil(length
/ spacing), at least 1), with the current interpolated bilinearly between cell centres exactly as
`FlowField.velocity` does (still water on land, outside the map and in a ring around it). A piece where
g <= 0 makes the whole segment impossible: infinite time.

This is the planners' hot path (a BIT* batch on an 800 x 800 map asks for ~10^4 segments and ~10^5
current samples), so it is a compiled loop (`numba`, `nogil`): one segment at a time, one sample at a
time, no temporaries, and no GIL for the whole call, so MEO-BIT*'s worker threads run it on two cores
at once. (Vectorised NumPy would lay the samples of many segments out flat and take dozens of short steps
per pass, each giving the GIL up and taking it back: slower even on one core; benchmarks/results/history.md.)
`times_both` prices a segment in both directions from one pass (the current at
the samples is shared). Each segment's time depends only on its own end points, so it is bit-for-bit the
same however segments are grouped into calls or split across threads (what makes MEO-BIT* with 1 and 2
workers give the same result).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rivernav.errors import RivernavError

# Calls with at most this many segments go through a memo of segment times: the search asks again and again
# for the same few segments (the best path's cost after every improvement, a rewired vertex's children),
# where NumPy's per-call overhead, not the samples, is the cost. Our choice: 256 rows keeps key-building
# cheaper than the kernel; the memo is cleared at MEMO_SIZE entries to bound memory (~10 MB).
MEMO_ROWS = 256
MEMO_SIZE = 1 << 16
PAD = 2  # rings of still water (counted as land) around the grids, so clipped samples index without checks


class TrackTimer:
    """Seconds to run segments a[i] -> b[i] at `speed` m/s through the water in `flow`, sampled every `spacing` m."""

    def __init__(self, flow, speed: float, spacing: float):
        grid = flow.grid
        self.h, self.w = grid.shape
        self.resolution = float(grid.resolution)
        self.speed = float(speed)
        self.spacing = float(spacing)
        self.stride = self.w + 2 * PAD
        # South-up (row 0 at the south edge) so that cell units grow with x and y; flattened for 1-D gathers.
        # (u, v) side by side per cell: one cache line serves both components of a corner.
        u, v = (np.pad(np.asarray(c, dtype=float)[::-1], PAD).ravel() for c in (flow.u, flow.v))
        self.uv = np.column_stack((u, v))
        self.land = np.pad(grid.occupancy[::-1], PAD, constant_values=True).ravel()
        self._memo: dict[bytes, float] = {}

    def times(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(N,) seconds for (N, 2) start and end points in metres (inf where the current forbids the track)."""
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise RivernavError("segment end points must be finite (x, y) in metres; drop NaN or inf rows first")
        if len(a) <= MEMO_ROWS:
            return self._memoised(a, b)
        return self._compute(a, b)

    def _memoised(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """`_compute` through the memo; exact, since a segment's time never depends on its company."""
        rows = np.ascontiguousarray(np.column_stack((a, b)), dtype=float)
        keys = rows.view(np.dtype((np.void, rows.itemsize * 4))).ravel().tolist()
        memo = self._memo
        out = np.array([memo.get(k, np.nan) for k in keys])
        todo = np.flatnonzero(np.isnan(out))
        if len(todo):
            out[todo] = fresh = self._compute(a[todo], b[todo])
            if len(memo) + len(todo) > MEMO_SIZE:
                memo.clear()
            memo.update(zip((keys[i] for i in todo), fresh.tolist()))
        return out

    def times_both(self, a: np.ndarray, b: np.ndarray):
        """(times a -> b, times b -> a) from one set of samples: both runs see the same current at the same
        points, with the along- and across-track components negated, so the gathers and the interpolation
        (most of the work) are shared. Equal to `times(b, a)` up to rounding (the sum runs the other way).
        """
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise RivernavError("segment end points must be finite (x, y) in metres; drop NaN or inf rows first")
        return self._compute(a, b, both=True)

    def _compute(self, a: np.ndarray, b: np.ndarray, both: bool = False):
        a = np.ascontiguousarray(a, dtype=float)
        b = np.ascontiguousarray(b, dtype=float)
        times = _track_times(self.uv, self.land, self.h, self.w, self.resolution, self.speed, self.spacing,
                             a, b, both)
        return (times[0], times[1]) if both else times[0]


@njit(nogil=True, cache=True)
def _track_times(uv, land, h, w, resolution, speed, spacing, a, b, both):
    """(2, N): seconds a[i] -> b[i], and b[i] -> a[i] if `both` (else 0), by the midpoint rule through the
    padded south-up current grid uv (cells x (u, v); still water where `land`)."""
    stride = w + 2 * PAD
    out = np.zeros((2, len(a)))
    for i in range(len(a)):
        dx, dy = b[i, 0] - a[i, 0], b[i, 1] - a[i, 1]
        length = math.hypot(dx, dy)
        if length == 0.0:
            continue  # no distance takes no time, even in a current the vessel cannot stem
        pieces = max(math.ceil(length / spacing), 1)
        step_x, step_y = dx / (resolution * pieces), dy / (resolution * pieces)  # one piece, in cell units
        tx, ty = dx / length, dy / length
        forward = backward = 0.0
        for k in range(pieces):
            # Anything off the map reads the padding (land, still water). Shifted by PAD every coordinate
            # is positive, so truncating to an integer is flooring and lands in the padded grids directly.
            px = min(max(a[i, 0] / resolution + (k + 0.5) * step_x, -1.0), w + 1.0) + PAD
            py = min(max(a[i, 1] / resolution + (k + 0.5) * step_y, -1.0), h + 1.0) + PAD
            cu = cv = 0.0  # still water on land (the bilinear blend would reach a little way into it)
            if not land[int(py) * stride + int(px)]:
                px, py = px - 0.5, py - 0.5  # cell centres at integers
                jx, jy = int(px), int(py)
                i00 = jy * stride + jx
                cu = _bilinear(uv, 0, i00, stride, px - jx, py - jy)
                cv = _bilinear(uv, 1, i00, stride, px - jx, py - jy)
            along, across = cu * tx + cv * ty, cu * ty - cv * tx
            slack = speed * speed - across * across  # the same both ways: |c x t| does not change sign
            crab = math.sqrt(max(slack, 0.0))
            forward += _inverse_speed(along + crab, slack)
            if both:
                backward += _inverse_speed(crab - along, slack)
        out[0, i] = forward * (length / pieces)
        out[1, i] = backward * (length / pieces)
    return out


@njit(nogil=True, cache=True, inline="always")
def _bilinear(values, k, i00, stride, fx, fy):
    """Bilinear blend of the four cell centres around a point, from the south-west corner's flat index."""
    south = values[i00, k] + fx * (values[i00 + 1, k] - values[i00, k])
    north = values[i00 + stride, k] + fx * (values[i00 + stride + 1, k] - values[i00 + stride, k])
    return south + fy * (north - south)


@njit(nogil=True, cache=True, inline="always")
def _inverse_speed(ground, slack):
    """1 / ground speed; infinite where the track cannot be made good (the segment becomes impossible)."""
    if slack < 0.0 or ground <= 0.0:
        return math.inf
    return 1.0 / ground


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache `_track_times`, with exactly the
    argument types `TrackTimer` passes (another type would compile another version inside a planning budget)."""
    cells = np.array([[0.5, 0.5], [1.5, 0.5]])
    _track_times(np.zeros((16, 2)), np.zeros(16, dtype=bool), 2, 2, 1.0, 1.0, 0.5, cells, cells[::-1].copy(), True)


# One segment's pieces, for compiled callers elsewhere (`rivernav.planning.search_prices`, which prices one edge
# with this module's arithmetic).
bilinear, inverse_speed = _bilinear, _inverse_speed
