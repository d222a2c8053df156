"""The env's vessel, route planner and current: `rivernav.energy`, A* and a scalar fast path of `rivernav.flow`.

The route planner remembers the routes it solved: an episode seed draws the same start and goal every
time, and validation and evaluation replay the same seeds over and over (every validation of a training
run, every policy of an evaluation report), so each of their routes is planned once per process.

The env asks for the current at one point per step. `FlowField.velocity` is vectorised for many
points and costs ~50-100 us for one; `PointCurrent` gives the same bilinear value for a single point
in plain Python (a few us), and the tests hold it equal to `FlowField.velocity`.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from functools import lru_cache

import numpy as np

from rivernav.energy import LengthCost, VesselModel
from rivernav.flow import FlowField
from rivernav.planning import AStar, PlanningProblem, PlanResult

ROUTE_MEMO_SIZE = 512  # solved routes kept: a validation set (20) and an evaluation set (100) with room to spare


def default_vessel() -> VesselModel:
    return VesselModel()


class RoutePlanner:
    """A* (grid optimum, smoothed) that answers a problem it has solved before from memory.

    Only length-cost problems are remembered (the env's; a stateless cost gives the same route for the
    same grid, start, goal and clearance); the last `ROUTE_MEMO_SIZE` solved ones, least recently used
    dropped first. A remembered path is read-only, so no caller can change what the next one gets.
    """

    def __init__(self):
        self.astar = AStar()
        self.memo: OrderedDict = OrderedDict()

    def plan(self, problem: PlanningProblem, budget=None) -> PlanResult:
        if type(problem.cost) is not LengthCost:
            return self.astar.plan(problem, budget)
        key = (id(problem.grid), problem.start, problem.goal, float(problem.clearance))
        known = self.memo.get(key)
        if known is not None and known[0] is problem.grid:  # the grid itself, not a new one at a reused id
            self.memo.move_to_end(key)
            return known[1]
        result = self.astar.plan(problem, budget)
        if result.solved:
            result.path.setflags(write=False)
            self.memo[key] = (problem.grid, result)
            if len(self.memo) > ROUTE_MEMO_SIZE:
                self.memo.popitem(last=False)
        return result


@lru_cache(maxsize=1)
def route_planner() -> RoutePlanner:
    """One shared route planner, so its per-map water graph is built once per process and its routes kept."""
    return RoutePlanner()


class PointCurrent:
    """`flow.velocity` at a single point: bilinear between cell centres, zero on land and outside."""

    def __init__(self, flow: FlowField):
        grid = flow.grid
        self.h, self.w = grid.shape
        self.res = grid.resolution
        self.land = grid.occupancy
        # Cell values with a still-water ring, as FlowField does, so edge cells blend toward zero.
        self.u = np.pad(flow.u, 1)
        self.v = np.pad(flow.v, 1)

    def __call__(self, x: float, y: float) -> tuple[float, float]:
        col, row = x / self.res, self.h - y / self.res  # continuous cell coordinates
        if not (0.0 <= col < self.w and 0.0 <= row < self.h) or self.land[int(row), int(col)]:
            return 0.0, 0.0
        cx, cy = col - 0.5, row - 0.5  # centre coordinates: cell centres at integers
        c0, r0 = math.floor(cx), math.floor(cy)
        fx, fy = cx - c0, cy - r0
        c0, r0 = c0 + 1, r0 + 1  # the padding ring
        c1, r1 = min(c0 + 1, self.w + 1), min(r0 + 1, self.h + 1)
        u, v = self.u.item, self.v.item  # item(): a Python float without an array round trip
        w00, w01, w10, w11 = (1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy
        return (
            u(r0, c0) * w00 + u(r0, c1) * w01 + u(r1, c0) * w10 + u(r1, c1) * w11,
            v(r0, c0) * w00 + v(r0, c1) * w01 + v(r1, c0) * w10 + v(r1, c1) * w11,
        )
