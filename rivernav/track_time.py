"""Time to run straight tracks through a gridded current: the vectorised integral behind `EnergyCost`.

A vessel holding a track with unit tangent t at speed V through the water, in a current c, makes good
g = c.t + sqrt(V^2 - |c x t|^2) over the ground (see `rivernav.energy.ground_speed`). The time of a
segment is the integral of ds / g along it, taken by the midpoint rule on n equal pieces (n = ceil(length
/ spacing), at least 1), with the current interpolated bilinearly between cell centres exactly as
`FlowField.velocity` does (still water on land, outside the map and in a ring around it). A piece where
g <= 0 makes the whole segment impossible: infinite time.

This is the planners' hot path (a BIT* batch on an 800 x 800 map asks for ~10^4 segments and ~10^6
current samples), so the samples of many segments are laid out in one flat array and processed in
passes of ~`SAMPLES_PER_PASS`, with one gather per bilinear corner from flat padded arrays and one
`np.add.reduceat` per pass. Per sample this is ~35 plain NumPy steps, against ~100 (with 2-D fancy
indexing and bounds masks) for `FlowField.velocity` plus the projection; `times_both` prices a segment in
both directions from one pass (the current at the samples is shared). Each segment's arithmetic
depends only on its own end points and its local sample index, so a segment's time is bit-for-bit the
same however the segments are split into passes or across threads (what makes MEO-BIT* with 1 and 2
workers give the same result).
"""

from __future__ import annotations

import numpy as np

from rivernav.errors import RivernavError

# Default samples per vectorised pass: big enough that NumPy's per-call overhead (and the GIL it holds) is a
# small part of the kernel time, small enough that the ~20 temporaries stay in a core's L2 cache. Our choice,
# measured on the Achao map: 2^13-2^14 fastest, 2^16 ~1.3x slower. (`EnergyCost` passes its SAMPLES_PER_CHUNK.)
SAMPLES_PER_PASS = 1 << 14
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
        self.u = np.pad(np.asarray(flow.u, dtype=float)[::-1], PAD).ravel()
        self.v = np.pad(np.asarray(flow.v, dtype=float)[::-1], PAD).ravel()
        self.land = np.pad(grid.occupancy[::-1], PAD, constant_values=True).ravel()
        self._memo: dict[bytes, float] = {}

    def times(self, a: np.ndarray, b: np.ndarray, samples_per_pass: int = SAMPLES_PER_PASS) -> np.ndarray:
        """(N,) seconds for (N, 2) start and end points in metres (inf where the current forbids the track).

        Segments are processed in passes of about `samples_per_pass` samples (a longer segment is a pass
        of its own); the result does not depend on it.
        """
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise RivernavError("segment end points must be finite (x, y) in metres; drop NaN or inf rows first")
        if len(a) <= MEMO_ROWS:
            return self._memoised(a, b, samples_per_pass)
        return self._compute(a, b, samples_per_pass)

    def _memoised(self, a: np.ndarray, b: np.ndarray, samples_per_pass: int) -> np.ndarray:
        """`_compute` through the memo; exact, since a segment's time never depends on its company."""
        rows = np.ascontiguousarray(np.column_stack((a, b)), dtype=float)
        keys = rows.view(np.dtype((np.void, rows.itemsize * 4))).ravel().tolist()
        memo = self._memo
        out = np.array([memo.get(k, np.nan) for k in keys])
        todo = np.flatnonzero(np.isnan(out))
        if len(todo):
            out[todo] = fresh = self._compute(a[todo], b[todo], samples_per_pass)
            if len(memo) + len(todo) > MEMO_SIZE:
                memo.clear()
            memo.update(zip((keys[i] for i in todo), fresh.tolist()))
        return out

    def times_both(self, a: np.ndarray, b: np.ndarray, samples_per_pass: int = SAMPLES_PER_PASS):
        """(times a -> b, times b -> a) from one set of samples: both runs see the same current at the same
        points, with the along- and across-track components negated, so the gathers and the interpolation
        (most of the work) are shared. Equal to `times(b, a)` up to rounding (the sum runs the other way).
        """
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise RivernavError("segment end points must be finite (x, y) in metres; drop NaN or inf rows first")
        return self._compute(a, b, samples_per_pass, both=True)

    def _compute(self, a: np.ndarray, b: np.ndarray, samples_per_pass: int, both: bool = False):
        delta = b - a
        length = np.hypot(delta[:, 0], delta[:, 1])
        pieces = np.maximum(np.ceil(length / self.spacing), 1).astype(np.int64)
        ends = np.cumsum(pieces)
        totals = np.empty((2 if both else 1, len(a)))
        if len(a):
            cuts = np.searchsorted(ends, np.arange(samples_per_pass, ends[-1], samples_per_pass), side="right")
            bounds = np.unique(np.concatenate(([0], cuts, [len(a)])))
            for lo, hi in zip(bounds[:-1], bounds[1:]):
                part = slice(lo, hi)
                totals[:, part] = self._inverse_speed_sums(a[part], delta[part], length[part], pieces[part], both)
        with np.errstate(invalid="ignore"):
            times = totals * (length / pieces)
        times[:, length == 0] = 0.0  # no distance takes no time, even in a current the vessel cannot stem
        return (times[0], times[1]) if both else times[0]

    def _inverse_speed_sums(self, a, delta, length, pieces, both: bool) -> list[np.ndarray]:
        """Sum over each segment's midpoint samples of 1 / ground speed (inf where a sample cannot be made);
        with `both`, also for the segment run backwards."""
        first = np.cumsum(pieces) - pieces
        m = int(pieces.sum())
        # The segment each sample belongs to, by a cumulative sum over segment starts. Per-segment values are
        # then spread to their samples with `take`: unlike `np.repeat`, it releases the GIL (measured), and
        # this loop must run GIL-free to run on two cores at once.
        starts = np.zeros(m, dtype=np.intp)
        starts[first[1:]] = 1
        owner = np.cumsum(starts)
        spread = lambda values: np.take(values, owner)  # noqa: E731
        # Local sample index k = 0..n-1 of each sample within its own segment (integers: exact).
        middle = (np.arange(m) - spread(first)) + 0.5  # k + 1/2: the piece's midpoint, in pieces
        step = delta / (self.resolution * pieces[:, None])  # one piece, in cell units
        sx = spread(a[:, 0] / self.resolution) + middle * spread(step[:, 0])
        sy = spread(a[:, 1] / self.resolution) + middle * spread(step[:, 1])
        # Anything off the map reads the padding (land, still water); inside the map nothing is clipped,
        # so every index below is in range and `take(mode="clip")` skips NumPy's bounds checks. Shifted by
        # PAD, every coordinate is positive: truncating to an integer is then flooring, and lands in the
        # padded grids directly.
        px = np.clip(sx, -1.0, self.w + 1.0, out=sx)
        py = np.clip(sy, -1.0, self.h + 1.0, out=sy)
        px += PAD
        py += PAD
        land = np.take(self.land, py.astype(np.intp) * self.stride + px.astype(np.intp), mode="clip")
        px -= 0.5  # cell centres at integers
        py -= 0.5
        jx, jy = px.astype(np.intp), py.astype(np.intp)
        fx, fy = px - jx, py - jy
        i00 = jy * self.stride + jx
        corners = (i00, i00 + 1, i00 + self.stride, i00 + (self.stride + 1))  # south-west, -east, north-west, -east
        u = _bilinear(self.u, corners, fx, fy)
        v = _bilinear(self.v, corners, fx, fy)
        u[land] = 0.0  # still water on land (the bilinear blend reaches a little way into land cells)
        v[land] = 0.0
        safe = np.where(length > 0, length, 1.0)
        tx, ty = spread(delta[:, 0] / safe), spread(delta[:, 1] / safe)
        along = u * tx + v * ty
        across = u * ty - v * tx
        slack = self.speed * self.speed - across * across  # the same both ways: |c x t| does not change sign
        cannot = slack < 0
        crab = np.sqrt(np.maximum(slack, 0.0))
        return [_inverse_sum(sign * along + crab, cannot, first) for sign in ((1.0, -1.0) if both else (1.0,))]


def _inverse_sum(ground: np.ndarray, cannot: np.ndarray, first: np.ndarray) -> np.ndarray:
    """Per segment (samples from `first`), the sum of 1 / ground speed, inf if any sample cannot be made good."""
    with np.errstate(divide="ignore"):
        inverse = 1.0 / ground
    inverse[cannot | (ground <= 0)] = np.inf
    return np.add.reduceat(inverse, first)


def _bilinear(values: np.ndarray, corners, fx: np.ndarray, fy: np.ndarray) -> np.ndarray:
    p00, p01, p10, p11 = (np.take(values, i, mode="clip") for i in corners)
    south = p00 + fx * (p01 - p00)
    north = p10 + fx * (p11 - p10)
    return south + fy * (north - south)
