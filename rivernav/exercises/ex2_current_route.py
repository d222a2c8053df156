"""Exercise 2: change the current and predict the route. Which side of the island does the energy-optimal
route take in slack water, with the stream, and against it?

The river (`island_reach`): a straight reach 3.2 km long and 800 m wide, flowing west to east, with a
long island near its north bank. North of the island runs a straight, narrow (100 m) side channel; south
of it the wide (350 m) main channel, which bows around the island and is longer. The current averages
1 m/s, fastest mid-channel in the main channel. The vessel sails from
the west end to the east end at 3 m/s through the water.

The check plans each case with the kit (`FlowField` -> `EnergyCost` -> `AStar`) twice, once with each
passage closed off, so it knows the optimal passage and by how much it wins, and compares that with the
student's prediction.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from rivernav.energy import EnergyCost
from rivernav.exercises.feedback import Feedback
from rivernav.flow import FlowField
from rivernav.maps import GridMap

NAME = "Exercise 2 (change the current, predict the route)"
CASES = ("slack water", "with the stream", "against the stream")
PASSAGES = ("north", "south")
RESOLUTION = 10.0  # m per cell; our choice: 100 x 320 cells plan in a fraction of a second
RIVER_Y = (100.0, 900.0)  # m, the banks of the straight reach
ISLAND = (1600.0, 650.0, 900.0, 200.0)  # m: centre x, centre y, semi-axis along and across the river
START, GOAL = (100.0, 700.0), (3100.0, 700.0)  # m, west end to east end, north of mid-river
MEAN_CURRENT = 1.0  # m/s, a brisk river (2 knots); our choice: at the default 0.5 the routes differ by ~2 %
CLEARANCE = 20.0  # m kept from land (two cells)
# Relative error accepted in the energy-ratio estimate. Our choice: the back-of-envelope (V + c) / (V - c) with
# the river's mean current is ~18 % high (the planner finds faster water downstream and slower water upstream);
# an estimate from the currents the routes actually meet lands within a few per cent.
RATIO_TOLERANCE = 0.2


def island_reach(close: str | None = None) -> GridMap:
    """The exercise's river; `close="north"` or `"south"` fills that passage with land across the island's middle."""
    h, w = int(1000 / RESOLUTION), int(3200 / RESOLUTION)
    rows, cols = np.mgrid[0:h, 0:w] + 0.5
    x, y = cols * RESOLUTION, (h - rows) * RESOLUTION
    cx, cy, ax, ay = ISLAND
    island = ((x - cx) / ax) ** 2 + ((y - cy) / ay) ** 2 < 1
    land = (y < RIVER_Y[0]) | (y > RIVER_Y[1]) | island
    if close is not None:
        dam = np.abs(x - cx) < 2 * RESOLUTION
        land |= dam & ((y > cy) if close == "north" else (y < cy))
    name = "island_reach" if close is None else f"island_reach ({close} passage closed)"
    return GridMap(land, RESOLUTION, name=name, provenance={"source": "rivernav.exercises.ex2_current_route"},
                   default_start=START, default_goal=GOAL)


def flows(grid: GridMap, mean_speed: float = MEAN_CURRENT) -> dict[str, FlowField]:
    """The current of each case: still water, the river's own stream (west to east), the stream reversed."""
    stream = FlowField.from_map(grid, mean_speed=mean_speed)
    return {"slack water": FlowField.zero(grid), "with the stream": stream, "against the stream": stream.scaled(-1)}


def passage_of(path: np.ndarray) -> str:
    """'north' or 'south': the side of the island where the path crosses the island's middle."""
    path = np.asarray(path, float)
    cx, cy = ISLAND[:2]
    crossing = np.flatnonzero(np.diff(np.sign(path[:, 0] - cx)) != 0)
    if len(crossing) == 0:
        return "none"
    a, b = path[crossing[0]], path[crossing[0] + 1]
    y = a[1] + (cx - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
    return "north" if y > cy else "south"


def _plan(grid: GridMap, flow: FlowField):
    from rivernav.planning import AStar, PlanningProblem

    return AStar().plan(PlanningProblem(grid, START, GOAL, EnergyCost(flow), clearance=CLEARANCE), budget=30.0)


def solve(mean_speed: float = MEAN_CURRENT) -> dict:
    """Plan every case: {case: {"route": PlanResult, "passage": str, "north": J, "south": J}} (cached)."""
    return _solve(float(mean_speed))


@lru_cache(maxsize=4)
def _solve(mean_speed: float) -> dict:
    # Every route passes the island north or south, so the optimum is the cheaper of the best route with the
    # south passage closed and the best with the north one closed: two plans per case give the verdict and
    # the margin at once.
    closed = {p: island_reach(close="south" if p == "north" else "north") for p in PASSAGES}
    out = {}
    for case, flow in flows(island_reach(), mean_speed).items():
        routes = {passage: _plan(only, flow) for passage, only in closed.items()}  # the flow is sampled by position
        best = min(PASSAGES, key=lambda p: routes[p].cost)
        out[case] = {"route": routes[best], "passage": best, **{p: routes[p].cost for p in PASSAGES}}
    return out


def check(prediction: dict, energy_ratio: float | None = None, mean_speed: float = MEAN_CURRENT) -> Feedback:
    """Compare `prediction` ({case: "north" | "south"}) and an optional estimate of E(against) / E(with)."""
    fb = Feedback(NAME)
    answers = {str(k).strip().lower(): str(v).strip().lower() for k, v in dict(prediction).items()}
    if all(answers.get(case, "?") in ("?", "", "...") for case in CASES):
        fb.attempted, fb.todo = False, "every prediction is still '?'"
        return fb
    results = solve(mean_speed)
    for case in CASES:
        said, res = answers.get(case), results[case]
        if said not in PASSAGES:
            fb.ok(False, "", f"{case}: predict 'north' or 'south', got {said!r} (keys must be {list(CASES)})")
            continue
        margin = abs(res["north"] - res["south"]) / min(res["north"], res["south"])
        costs = f"north {res['north'] / 1e6:.2f} MJ, south {res['south'] / 1e6:.2f} MJ ({100 * margin:.0f} % apart)"
        fb.ok(said == res["passage"], f"{case}: {said}, right ({costs})",
              f"{case}: you said {said}, the energy-optimal route takes the {res['passage']} passage ({costs}). "
              + _hint(case))
    if energy_ratio is not None:
        _check_ratio(fb, energy_ratio, results, float(mean_speed))
    return fb


def _hint(case: str) -> str:
    return {
        "slack water": "Without a current energy is power x time at a fixed speed, so the shortest way wins.",
        "with the stream": "A following current adds to the ground speed; the fastest water is mid-channel in "
                           "the wide main channel, and it can pay for the longer way round.",
        "against the stream": "A head current subtracts from the ground speed; the slowest water is near the "
                              "banks and in the narrow channel (shallow, so slow, by Manning's formula).",
    }[case]


def _check_ratio(fb: Feedback, estimate: float, results: dict, mean_speed: float) -> None:
    actual = results["against the stream"]["route"].cost / results["with the stream"]["route"].cost
    speed = EnergyCost().speed
    naive = (speed + mean_speed) / (speed - mean_speed)
    error = abs(float(estimate) - actual) / actual
    fb.ok(error <= RATIO_TOLERANCE, f"energy ratio against / with the stream: you estimated {float(estimate):.2f}, "
          f"planned {actual:.2f}",
          f"energy ratio against / with the stream: you estimated {float(estimate):.2f}, the planned routes give "
          f"{actual:.2f} ({100 * error:.0f} % off). At a fixed speed V through the water the energy per metre is "
          "P(V) / ground speed, so the ratio is about (V + c) / (V - c) for the current c the routes meet")
    fb.note(f"(V + c) / (V - c) with V = {speed:g} m/s and the mean current c = {mean_speed:g} m/s gives {naive:.2f}; "
            f"the planned {actual:.2f} is lower because each route picks its water: the fast middle of the main "
            "channel downstream, the slow narrow channel and bank water upstream")


def plot(results: dict | None = None, mean_speed: float = MEAN_CURRENT):
    """The current speed over the river, with each case's planned route if `results` (from `solve`) is given."""
    import matplotlib.pyplot as plt

    grid = island_reach()
    stream = flows(grid, mean_speed)["with the stream"]
    fig, ax = plt.subplots(figsize=(11, 4))
    speed = np.ma.masked_array(grid.south_up(stream.speed), grid.south_up(grid.occupancy))
    cmap = plt.get_cmap("Blues").with_extremes(bad="tan")  # land in tan
    image = ax.imshow(speed, origin="lower", extent=grid.extent, cmap=cmap)
    fig.colorbar(image, ax=ax, label="current speed (m/s), flowing west -> east")
    ax.plot(*np.array([START, GOAL]).T, "k*", ms=12)
    for case, style in zip(CASES, ("k--", "g-", "r-")):
        if results is not None:
            ax.plot(*results[case]["route"].path.T, style, lw=2, label=case)
    if results is not None:
        ax.legend(loc="lower right")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(grid.name)
    return fig
