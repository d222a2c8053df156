"""Small stand-in tasks for measuring executors: one that holds the GIL, one that mostly releases it."""

from __future__ import annotations

import numpy as np


def python_loop(n: int) -> int:
    """Pure-Python arithmetic: holds the GIL throughout, so threads serialise and processes do not."""
    total = 0
    for i in range(n):
        total += i * i % 7
    return total


def numpy_kernel(n: int, seed: int) -> float:
    """Sorting and elementwise work on n random numbers: NumPy releases the GIL inside each call."""
    values = np.random.default_rng(seed).random(n)
    values.sort()
    return float(np.sqrt(values * values + 1.0).sum())
