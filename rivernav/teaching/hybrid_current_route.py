"""Notebook 04's widget: MEO-BIT*'s energy-optimal route redrawn for a chosen river current.

`CurrentRouteExplorer.show(mean_current, direction)` is the widget's callback. The vessel always sails
the map's default start to its default goal; the current (`FlowField.from_map`, scaled to `mean_current`
m/s) flows with the vessel ("with") or against it ("against", the same field reversed, as a flood
tide reverses an ebb). Each plan is a fixed number of MEO-BIT* batches with a fixed seed, so the same
setting always gives the same route, and every route is cached by setting: moving back to a slider value
redraws without planning again.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import matplotlib.pyplot as plt
import numpy as np

from rivernav.energy import EnergyCost, LengthCost
from rivernav.errors import RivernavError
from rivernav.flow import FlowField
from rivernav.maps import load_map
from rivernav.planning import BITStar, Budget, MEOBITStar, PlanningProblem
from rivernav.plotting import ROUTE_COLOURS, draw_path

LAND_COLOUR = "#d8cba8"
DIRECTIONS = ("with", "against")  # the current flows start -> goal ("with" the vessel) or goal -> start
# The widget's current speeds, m/s (our choice: still water to 1.5 m/s, a fast inland river, in steps a student
# can see the route move over; the notebook's own `mean_current` is added when it is not one of them).
SLIDER_CURRENTS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
QUIVER_SCALE = 12.0  # arrows of the fastest current span 1/12 of the axes (our choice: readable, not crowded)


@dataclass(frozen=True)
class CurrentRoute:
    """One setting's plans: the energy-optimal route and the length-optimal one, both priced in this current."""

    mean_current: float  # m/s, discharge-weighted mean of the current
    direction: str  # "with" or "against"
    flow: FlowField
    energy_path: np.ndarray  # MEO-BIT*'s route, (N, 2) metres
    length_path: np.ndarray  # BIT*'s shortest route, the same in every current
    energy_J: float  # energy of MEO-BIT*'s route in this current
    length_route_energy_J: float  # energy of the shortest route in this current

    @property
    def saving(self) -> float:
        """Per cent of the shortest route's energy that the energy-optimal route saves."""
        return 100.0 * (1.0 - self.energy_J / self.length_route_energy_J)


class CurrentRouteExplorer:
    """Plans (cached per setting) and draws the energy-optimal route for a current speed and direction."""

    def __init__(self, map_name: str = "river_bend", seed: int = 0, batch_size: int = 200, n_batches: int = 4,
                 clearance: float = 0.0):
        if int(n_batches) < 1 or int(batch_size) < 1:
            raise RivernavError(f"n_batches and batch_size must be positive, got {n_batches} and {batch_size}")
        self.grid = load_map(map_name)
        self.seed, self.batch_size, self.n_batches = int(seed), int(batch_size), int(n_batches)
        self.clearance = clearance
        self.start, self.goal = self.grid.default_start, self.grid.default_goal
        self._routes: dict[tuple[float, str], CurrentRoute] = {}
        self.plans = 0  # planner runs so far (tests check that the widget's cached path plans nothing)
        self._length_path = self._plan(LengthCost(), BITStar)
        self._live = None

    def _plan(self, cost, planner_class) -> np.ndarray:
        problem = PlanningProblem(self.grid, self.start, self.goal, cost=cost, clearance=self.clearance)
        planner = planner_class(seed=self.seed, batch_size=self.batch_size)
        self.plans += 1
        result = planner.plan(problem, Budget(batches=self.n_batches, seconds=600.0))  # the cap only stops a stall
        if not result.solved:
            raise RivernavError(f"{planner.name} found no route on {self.grid.name!r} in {self.n_batches} batches; "
                                "raise n_batches")
        return result.path

    def flow(self, mean_current: float, direction: str) -> FlowField:
        """The river current of a setting: `mean_current` m/s, flowing with or against the vessel."""
        if direction not in DIRECTIONS:
            raise RivernavError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
        if not (np.isfinite(mean_current) and mean_current >= 0):
            raise RivernavError(f"mean_current must be >= 0 m/s, got {mean_current}")
        flow = FlowField.from_map(self.grid, mean_current=float(mean_current))
        return flow.scaled(-1.0) if direction == "against" and mean_current > 0 else flow

    def route(self, mean_current: float, direction: str = "with") -> CurrentRoute:
        """The setting's routes, planned once and then taken from the cache (still water: one plan for both
        directions, since the field is the same)."""
        key = (round(float(mean_current), 6), direction)
        if key[0] == 0 and key not in self._routes and direction in DIRECTIONS:
            still = self.route(0.0, "with" if direction == "against" else "against") if any(
                k[0] == 0 for k in self._routes) else None
            if still is not None:
                self._routes[key] = replace(still, direction=direction)
        if key not in self._routes:
            flow = self.flow(mean_current, direction)
            energy = EnergyCost(flow)
            path = self._plan(energy, MEOBITStar)
            self._routes[key] = CurrentRoute(key[0], direction, flow, path, self._length_path,
                                             energy.path_cost(path), energy.path_cost(self._length_path))
        return self._routes[key]

    @property
    def cached(self) -> int:
        """How many settings have been planned so far."""
        return len(self._routes)

    def precompute(self, currents=SLIDER_CURRENTS, directions=DIRECTIONS) -> int:
        """Plan every setting of `currents` x `directions` now (each a fixed number of batches, so the same
        setting is the same route on any machine); returns how many settings are cached."""
        for current in currents:
            for direction in directions:
                self.route(current, direction)
        return self.cached

    def png(self, mean_current: float, direction: str = "with") -> bytes:
        """One setting drawn in place (`LiveRoutes`) as PNG bytes; planned first only if not cached."""
        if self._live is None:
            self._live = LiveRoutes(self)
        return self._live.png(mean_current, direction)

    def widget(self, mean_current: float = 0.5, direction: str = "against"):
        """A current slider and a direction toggle over the routes: every setting planned and drawn now, so a move
        only shows a picture. First drawn at `mean_current`, `direction`."""
        import ipywidgets as widgets

        from rivernav.teaching.live_frames import stacked_widget

        currents = tuple(sorted({*SLIDER_CURRENTS, round(float(mean_current), 6)}))
        self.precompute(currents)
        flows = widgets.ToggleButtons(options=list(DIRECTIONS), value=direction, description="flows")
        slider = widgets.SelectionSlider(options=currents, value=round(float(mean_current), 6),
                                         description="current [m/s]",
                                         style={"description_width": "initial"})
        frames = [[self.png(current, d) for current in currents] for d in DIRECTIONS]
        return stacked_widget(frames, [flows, slider], note="move a control: that setting's routes (planned and "
                                                             "drawn when the cell ran) are shown here")

    def draw(self, ax, route: CurrentRoute) -> None:
        """The current's speed on the water, both routes, and the energy saving in the title."""
        grid = self.grid
        speed = np.where(grid.occupancy, np.nan, np.hypot(route.flow.u, route.flow.v))
        extent = [e / 1e3 for e in grid.extent]
        ax.set_facecolor(LAND_COLOUR)  # land cells are NaN, so the axes' colour shows through
        ax.imshow(speed, extent=extent, origin="upper", cmap="Blues", interpolation="nearest",
                  vmin=0.0, vmax=max(route.flow.max_speed, 1e-9))
        step = max(grid.shape[0] // 14, 1)
        rows, cols = np.mgrid[step // 2 : grid.shape[0] : step, step // 2 : grid.shape[1] : step]
        water = ~grid.occupancy[rows, cols]
        xy = grid.cell_to_world(np.column_stack((rows[water], cols[water])))
        if route.mean_current > 0:
            uv = route.flow.velocity(xy)
            ax.quiver(*(xy / 1e3).T, *uv.T, color="0.35", scale=12 * route.flow.max_speed, width=0.004)
        draw_path(ax, route.length_path, color=ROUTE_COLOURS["length"], label="BIT* (shortest)")
        draw_path(ax, route.energy_path, color=ROUTE_COLOURS["energy"], label="MEO-BIT* (least energy)")
        ax.plot(*(np.asarray(self.start) / 1e3), "o", color="k", ms=7, label="start")
        ax.plot(*(np.asarray(self.goal) / 1e3), "*", color="k", ms=11, label="goal")
        ax.set_title(f"current {route.mean_current:.2f} m/s {route.direction} the vessel: "
                     f"{route.energy_J / 1e6:.2f} MJ, {route.saving:.1f} % saved")
        ax.set(xlabel="x east [km]", ylabel="y north [km]")
        ax.legend(loc="lower left", fontsize=8)

    def show(self, mean_current: float = 0.5, direction: str = "with"):
        """The widget's callback: plan (or take from the cache) and draw one setting; returns the figure."""
        route = self.route(mean_current, direction)
        fig, ax = plt.subplots(figsize=(6.5, 6))
        self.draw(ax, route)
        return fig


class LiveRoutes:
    """`CurrentRouteExplorer.draw` on one figure redrawn in place: axes fixed to the map, the current's speed,
    its arrows, both routes, the endpoints, legend and title set per setting; each setting's frame kept."""

    def __init__(self, explorer: CurrentRouteExplorer):
        from rivernav.teaching.live_frames import FrameCache, LiveFrame

        self.explorer, grid = explorer, explorer.grid
        self.live = LiveFrame((6.5, 6))
        ax = self.live.figure.add_subplot()
        extent = [e / 1e3 for e in grid.extent]
        ax.set_facecolor(LAND_COLOUR)  # land cells are NaN, so the axes' colour shows through
        self.speed = ax.imshow(np.zeros(grid.shape), extent=extent, origin="upper", cmap="Blues",
                               interpolation="nearest", vmin=0.0, vmax=1.0)
        step = max(grid.shape[0] // 14, 1)
        rows, cols = np.mgrid[step // 2 : grid.shape[0] : step, step // 2 : grid.shape[1] : step]
        water = ~grid.occupancy[rows, cols]
        self.arrow_xy = grid.cell_to_world(np.column_stack((rows[water], cols[water])))
        zeros = np.zeros(len(self.arrow_xy))
        self.arrows = ax.quiver(*(self.arrow_xy / 1e3).T, zeros, zeros, color="0.35", scale=QUIVER_SCALE,
                                width=0.004)
        self.length, = ax.plot([], [], lw=2, color=ROUTE_COLOURS["length"], label="BIT* (shortest)")
        self.energy, = ax.plot([], [], lw=2, color=ROUTE_COLOURS["energy"], label="MEO-BIT* (least energy)")
        ends = [ax.plot(*(np.asarray(explorer.start) / 1e3), "o", color="k", ms=7, label="start")[0],
                ax.plot(*(np.asarray(explorer.goal) / 1e3), "*", color="k", ms=11, label="goal")[0]]
        ax.set(xlim=extent[:2], ylim=extent[2:], xlabel="x east [km]", ylabel="y north [km]")
        ax.set_title("current 0.00 m/s with the vessel: 0.00 MJ, 0.0 % saved")
        legend = ax.legend(loc="lower left", fontsize=8)
        self.live.figure.tight_layout()
        self.title = ax.title
        self.live.moving(self.speed, self.arrows, self.length, self.energy, *ends, legend, self.title)
        self.frames = FrameCache(self._draw)

    def update(self, mean_current: float, direction: str) -> CurrentRoute:
        """Set the moving artists to one setting (planned now if the explorer has not cached it)."""
        route, grid = self.explorer.route(mean_current, direction), self.explorer.grid
        fastest = max(route.flow.max_speed, 1e-9)
        speed = np.hypot(route.flow.u, route.flow.v) / fastest  # the colour scale spans 0 to this field's fastest
        self.speed.set_data(np.where(grid.occupancy, np.nan, speed))
        self.arrows.set_visible(route.mean_current > 0)
        if route.mean_current > 0:
            self.arrows.set_UVC(*(route.flow.velocity(self.arrow_xy) / fastest).T)
        self.length.set_data(*(route.length_path / 1e3).T)
        self.energy.set_data(*(route.energy_path / 1e3).T)
        self.title.set_text(f"current {route.mean_current:.2f} m/s {direction} the vessel: "
                            f"{route.energy_J / 1e6:.2f} MJ, {route.saving:.1f} % saved")
        return route

    def _draw(self, key: tuple) -> bytes:
        self.update(*key)
        return self.live.png()

    def png(self, mean_current: float, direction: str = "with") -> bytes:
        return self.frames((round(float(mean_current), 6), direction))


def informed_ellipse(start, goal, focal_limit: float, n: int = 200) -> np.ndarray:
    """Boundary of {x : |x - start| + |x - goal| < focal_limit}, (n, 2): the informed set of a cost whose lower
    bound is proportional to distance (length: focal_limit = c_best; energy: c_best / lower bound per metre)."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    focal = np.hypot(*(goal - start))
    if not focal_limit >= focal * (1 - 1e-12):  # equal: the straight segment itself (a flat ellipse)
        raise RivernavError(f"focal_limit {focal_limit:.1f} must be at least the start-goal distance {focal:.1f}")
    a, b = focal_limit / 2.0, np.sqrt(max(focal_limit**2 - focal**2, 0.0)) / 2.0
    angle = np.arctan2(*(goal - start)[::-1])
    t = np.linspace(0.0, 2.0 * np.pi, n)
    local = np.column_stack((a * np.cos(t), b * np.sin(t)))
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return (start + goal) / 2.0 + local @ rotation.T
