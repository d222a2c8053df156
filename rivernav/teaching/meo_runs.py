"""Notebook 04's measurements of MEO-BIT*: the current a route meets, and a timed plan."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from rivernav.planning import MEOBITStar

SAMPLE_STEP_M = 5.0  # our choice: a route's mean current is read at points about 5 m apart along it


def points_along(path, step_m: float = SAMPLE_STEP_M) -> np.ndarray:
    """Points about `step_m` apart along the polyline (each segment's ends included, at least two per segment)."""
    path = np.asarray(path, dtype=float)
    return np.concatenate([a + np.linspace(0, 1, max(int(np.hypot(*(b - a)) / step_m), 2))[:, None] * (b - a)
                           for a, b in zip(path[:-1], path[1:])])


def mean_current_on(flow, path, step_m: float = SAMPLE_STEP_M) -> float:
    """The mean current speed [m/s] along the route, sampled every `step_m`."""
    return float(np.hypot(*flow.velocity(points_along(path, step_m)).T).mean())


def route_current(table: pd.DataFrame, way: str, k: int) -> float:
    """The mean current of the k-th planner's route (0: BIT*, 1: MEO-BIT*) in direction `way` of the routes table."""
    return float(table[(table.direction == way)]["mean current on route [m/s]"].iloc[k])


def timed_plan(problem, budget, *, seed: int, batch_size: int, workers: int, lookahead: bool):
    """(result, wall seconds) of one MEO-BIT* plan with `workers` threads, with or without the lookahead."""
    planner = MEOBITStar(seed=seed, workers=workers, batch_size=batch_size, lookahead=lookahead)
    tic = time.perf_counter()
    result = planner.plan(problem, budget)
    return result, time.perf_counter() - tic
