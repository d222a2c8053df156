"""Throughput of GridMap.segments_free and ray_distances against a naive per-segment Python loop.

Both sides run in this process, interleaved, on the same random segments/rays, and must agree; the
figure that matters is the ratio (this box is shared, so absolute times drift).

    .venv/bin/python benchmarks/maps.py [--map achao] [--n 20000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from rivernav import load_map


def naive_segment_free(blocked, res, h, a, b) -> bool:
    """Amanatides-Woo walk of one segment, cell by cell, in plain Python (the baseline)."""
    x0, y0, x1, y1 = a[0] / res, a[1] / res, b[0] / res, b[1] / res
    cx, cy = math.floor(x0), math.floor(y0)
    ex, ey = math.floor(x1), math.floor(y1)
    dx, dy = x1 - x0, y1 - y0
    sx, sy = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    tdx = abs(1 / dx) if dx else math.inf
    tdy = abs(1 / dy) if dy else math.inf
    tx = ((cx + (sx > 0)) - x0) / dx if dx else math.inf
    ty = ((cy + (sy > 0)) - y0) / dy if dy else math.inf
    w = len(blocked[0])
    while True:
        row = h - 1 - cy
        if not (0 <= row < h and 0 <= cx < w) or blocked[row][cx]:
            return False
        if cx == ex and cy == ey:
            return True
        if tx < ty:
            cx, tx = cx + sx, tx + tdx
        else:
            cy, ty = cy + sy, ty + tdy


def naive_ray(occupancy, res, h, p, heading, max_range) -> float:
    """Walk one ray cell by cell in plain Python; distance to the first land cell."""
    dx, dy = math.cos(heading), math.sin(heading)
    x0, y0 = p[0] / res, p[1] / res
    cx, cy = math.floor(x0), math.floor(y0)
    sx, sy = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    tdx = abs(1 / dx) if dx else math.inf
    tdy = abs(1 / dy) if dy else math.inf
    tx = ((cx + (sx > 0)) - x0) / dx if dx else math.inf
    ty = ((cy + (sy > 0)) - y0) / dy if dy else math.inf
    t, limit, w = 0.0, max_range / res, len(occupancy[0])
    while t <= limit:
        row = h - 1 - cy
        if not (0 <= row < h and 0 <= cx < w) or occupancy[row][cx]:
            return min(t, limit) * res
        if tx < ty:
            t, cx, tx = tx, cx + sx, tx + tdx
        else:
            t, cy, ty = ty, cy + sy, ty + tdy
    return max_range


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="meander")
    ap.add_argument("--n", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--length", type=float, default=500.0, help="mean segment length, metres")
    args = ap.parse_args()
    grid = load_map(args.map)
    rng = np.random.default_rng(0)
    a = grid.sample_free(args.n, rng)
    b = a + rng.normal(0, args.length, a.shape)
    heads = rng.uniform(-np.pi, np.pi, args.n)
    blocked_rows = grid.blocked(0.0).tolist()  # list-of-lists: the fastest plain-Python lookup
    h, res = grid.shape[0], grid.resolution
    ours_s, naive_s, ours_r, naive_r = [], [], [], []
    for _ in range(args.repeats):
        t, free = timed(lambda: grid.segments_free(a, b))
        ours_s.append(t)
        t, free_naive = timed(lambda: [naive_segment_free(blocked_rows, res, h, p, q) for p, q in zip(a, b)])
        naive_s.append(t)
        t, dist = timed(lambda: grid.ray_distances(a, heads, 500.0))
        ours_r.append(t)
        t, dist_naive = timed(lambda: [naive_ray(blocked_rows, res, h, p, th, 500.0) for p, th in zip(a, heads)])
        naive_r.append(t)
    agree_s = np.mean(free == np.array(free_naive))
    agree_r = np.mean(np.abs(dist - np.array(dist_naive)) < 1e-6 * res + 1e-9)
    per_m = 1e6 / args.n
    print(f"map {grid.name} {grid.shape}, {args.n} segments (mean length {args.length:.0f} m) and rays (500 m)")
    rows = (("segments_free", ours_s, naive_s, agree_s), ("ray_distances", ours_r, naive_r, agree_r))
    for what, ours, naive, agree in rows:
        ours, naive = np.median(ours), np.median(naive)
        print(f"{what}: {ours * per_m:6.2f} s per million; naive loop {naive * per_m:6.2f} s"
              f"  -> {naive / ours:5.1f}x faster (agree {100 * agree:.2f} %)")


if __name__ == "__main__":
    main()
