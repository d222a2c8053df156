"""Notebook 05's timing of an executor: the median wall time of a batch of calls."""

from __future__ import annotations

import statistics
import time


def wall_seconds(executor, fn, calls, repeats: int) -> float:
    """Median wall time to run every call in `calls` on `executor` over `repeats` runs (one warm-up run first)."""
    list(executor.map(fn, *zip(*calls)))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        list(executor.map(fn, *zip(*calls)))
        times.append(time.perf_counter() - start)
    return statistics.median(times)
