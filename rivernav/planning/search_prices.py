"""Edge prices left to BIT*'s compiled search: the turn-free energy of an edge computed when the search first
needs it, with the very arithmetic the batch's up-front pricing would have used.

For a cost it must price (energy), BIT*'s edge pass decides, for every useful edge whose price the cache does
not hold, how it is priced: on its own (a `FORWARD` job: the track from its tail) or, when both directions
could help and neither is priced, both from one pass over the segment owned by the lower stable id (a `BOTH`
job: the owner's direction is that pass's forward half, the other's its backward half). Up front, every such
job is priced before the search, though the search reads only the edges that pass its first cheap test.

With prices left to the search (`BITStar.search_prices`) the pass takes the same decisions and writes, instead
of a price, how the price is to be made: `TAIL` (the forward track from the edge's own tail, what a FORWARD
job and a BOTH job's owner half compute) or `HEAD` (the backward half of the pass from the edge's head, a BOTH
job's other half); the cache stores these marks as it would store the prices, so a later batch reads them as it
would read a price. The search, about to use an edge's price, finds a mark and computes the price there
(`price_edge`): the same `track_time` loop body on the same two end points (a segment's time depends on its own
end points alone), times the same power. Every price the search reads is then bit for bit the one the up-front
pricing gives (tests), so pops, tree, path and costs are unchanged; the prices it made go to the cache at the
end of the batch, replacing the marks. An edge the search never reaches is never priced.

Only for `EnergyCost` with a current (its `TrackTimer`) and a search on its own (no lookahead preparing the
next batch while this one is searched: the cache is written only between batches).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rivernav.track_time import PAD, bilinear, inverse_speed

TAIL, HEAD = -1.0, -2.0  # marks in place of a price (prices are >= 0): from the edge's tail, or from its head
# No pricing kernel (the search never meets a mark): placeholders of the kernel's types.
NO_KERNEL = (np.zeros((1, 2)), np.zeros(1, np.bool_), 0, 0, 1.0, 1.0, 1.0, 0.0)


def kernel(cost) -> tuple | None:
    """(uv, land, h, w, resolution, speed, spacing, power) that price `cost`'s edges in compiled code, or None when
    the cost is not an `EnergyCost` with a current (its edges are then priced up front, as ever)."""
    from rivernav.energy import EnergyCost

    timer = getattr(cost, "_timer", None)
    if type(cost) is not EnergyCost or timer is None:
        return None
    return (timer.uv, timer.land, timer.h, timer.w, timer.resolution, timer.speed, timer.spacing, float(cost.power))


@njit(nogil=True, cache=True)
def track_seconds(uv, land, h, w, resolution, speed, spacing, ax, ay, bx, by, backward):
    """Seconds a -> b (or b -> a, `backward`, from the same samples): `track_time._track_times`'s loop body for one
    segment, operation for operation, so the result is bit for bit its forward (or backward) entry."""
    stride = w + 2 * PAD
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    if length == 0.0:
        return 0.0
    pieces = max(math.ceil(length / spacing), 1)
    step_x, step_y = dx / (resolution * pieces), dy / (resolution * pieces)
    tx, ty = dx / length, dy / length
    total = 0.0
    for k in range(pieces):
        px = min(max(ax / resolution + (k + 0.5) * step_x, -1.0), w + 1.0) + PAD
        py = min(max(ay / resolution + (k + 0.5) * step_y, -1.0), h + 1.0) + PAD
        cu = cv = 0.0
        if not land[int(py) * stride + int(px)]:
            px, py = px - 0.5, py - 0.5
            jx, jy = int(px), int(py)
            i00 = jy * stride + jx
            cu = bilinear(uv, 0, i00, stride, px - jx, py - jy)
            cv = bilinear(uv, 1, i00, stride, px - jx, py - jy)
        along, across = cu * tx + cv * ty, cu * ty - cv * tx
        slack = speed * speed - across * across
        crab = math.sqrt(max(slack, 0.0))
        total += inverse_speed(crab - along, slack) if backward else inverse_speed(along + crab, slack)
    return total * (length / pieces)


@njit(nogil=True, cache=True)
def price_edge(pricing, X, u, v, mark):
    """The turn-free price of u -> v that `mark` (TAIL or HEAD) says how to make (J)."""
    uv, land, h, w, resolution, speed, spacing, power = pricing
    if mark == TAIL:
        t = track_seconds(uv, land, h, w, resolution, speed, spacing, X[u, 0], X[u, 1], X[v, 0], X[v, 1], False)
    else:
        t = track_seconds(uv, land, h, w, resolution, speed, spacing, X[v, 0], X[v, 1], X[u, 0], X[u, 1], True)
    return power * t


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the kernel, with the planners' types."""
    X = np.array([[0.5, 0.5], [1.5, 0.5]])
    pricing = (np.zeros((36, 2)), np.zeros(36, np.bool_), 2, 2, 1.0, 1.0, 0.5, 1.0)
    price_edge(pricing, X, 0, 1, TAIL)
    price_edge(pricing, X, 0, 1, HEAD)
