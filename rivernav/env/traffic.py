"""Moving traffic: the traffic-model protocol, its registry, and the paper's linear obstacle model.

A traffic model is two small things (`TrafficModel`, `MovingTraffic`):
- its **settings**, a frozen dataclass in `TrafficConfig.model` with a `kind` (its name in flat settings,
  `{"traffic": {"kind": ...}}`), `keeps_to_fairway` (whether episodes among it start on the fairway) and
  `build(grid, traffic, own_speed, clearance_m)`, which makes
- the **traffic** that sails: `spawn` (at reset, near the route), `place` (scripted vessels), `step` (one env
  step), and the state own ship's sensing reads: `positions` (K, 2) m and `velocities` (K, 2) m/s, the true
  ones (`rivernav.env.sensing` adds the noise), with `n`, `fairway` (the lane line it sails, or None),
  `roles()` (a label per vessel) and `state()`.
`traffic_models()` lists every model by kind; docs/developers.md shows how to add one.

The paper's model (`PaperTraffic` settings, `Traffic` sailing): each obstacle moves as x <- x + v dt + w, with
v a fixed-speed velocity in a uniformly random direction and w Gaussian noise (the paper's "water flow
disturbances and uncertainties"). Every `redraw_s` seconds all directions are re-drawn. Obstacles stay on
water: a move whose track would touch land is refused, and that obstacle stays put and draws a new direction
(it "turns away"). Vessel-like traffic is `rivernav.env.vessel_traffic`'s `FairwayTraffic`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from rivernav.env.collision import tracks_clear

# The fairway's geometry: its own module, imported here for VesselTraffic and for the kit's existing readers.
from rivernav.env.fairway import (  # noqa: F401
    CENTRELINE_SMOOTHING,
    CENTRELINE_SPACING,
    Polyline,
    fairway_centreline,
    narrow_reaches,
)
from rivernav.errors import RivernavError
from rivernav.maps import GridMap

# Candidate spawn points drawn per obstacle per round; water near the path is a small part of the map.
SPAWN_CANDIDATES_PER_OBSTACLE = 40
SPAWN_ROUNDS = 5


def checked_placement(grid: GridMap, positions, velocities) -> tuple[np.ndarray, np.ndarray]:
    """Scripted traffic as (K, 2) float copies, refused unless the shapes match and every vessel is on water."""
    positions = np.array(positions, dtype=float).reshape(-1, 2)
    velocities = np.array(velocities, dtype=float).reshape(-1, 2)
    if positions.shape != velocities.shape:
        raise RivernavError(f"traffic positions {positions.shape} and velocities {velocities.shape} differ")
    if not grid.is_free(positions).all():
        raise RivernavError("traffic positions must lie on water; move the obstacles off land")
    return positions, velocities


class Traffic:
    """`n` obstacles on `grid` at `speed` m/s; `positions` and `velocities` are (n, 2) arrays."""

    def __init__(self, grid: GridMap, n: int, speed: float, noise_std: float, redraw_s: float):
        self.grid, self.n = grid, int(n)
        self.n_random = self.n  # how many `spawn` places; `place` may set any other traffic
        self.speed, self.noise_std, self.redraw_s = float(speed), float(noise_std), float(redraw_s)
        self.positions = np.zeros((self.n, 2))
        self.velocities = np.zeros((self.n, 2))
        self.clock = 0.0
        self.next_redraw = self.redraw_s

    def spawn(self, rng: np.random.Generator, near, corridor: float, avoid: np.ndarray, min_distance: float):
        """Place obstacles on water within `corridor` m of the path (`near(points)` gives distances to it),
        none within `min_distance` of `avoid`."""
        self.n = self.n_random
        chosen = np.empty((0, 2))
        for round_ in range(SPAWN_ROUNDS + 1):
            cand = self.grid.sample_free(SPAWN_CANDIDATES_PER_OBSTACLE * max(self.n, 1), rng)
            ok = np.hypot(*(cand - avoid).T) >= min_distance
            if round_ < SPAWN_ROUNDS:  # the last round gives up on the corridor rather than on the obstacle
                ok &= near(cand) <= corridor
            chosen = np.concatenate((chosen, cand[ok]))[: self.n]
            if len(chosen) == self.n:
                break
        if len(chosen) < self.n:  # a tiny map: accept any water point
            chosen = np.concatenate((chosen, self.grid.sample_free(self.n - len(chosen), rng)))
        self.positions = chosen
        self.clock, self.next_redraw = 0.0, self.redraw_s
        self.velocities = self._random_velocities(rng, self.n)

    def place(self, positions, velocities, redraw: bool = True) -> None:
        """Set the traffic explicitly (a scripted encounter); `redraw=False` holds every course."""
        positions, velocities = checked_placement(self.grid, positions, velocities)
        self.n, self.positions, self.velocities = len(positions), positions, velocities
        self.clock = 0.0
        self.next_redraw = self.redraw_s if redraw else np.inf

    def _random_velocities(self, rng: np.random.Generator, n: int) -> np.ndarray:
        heading = rng.uniform(-np.pi, np.pi, n)
        return self.speed * np.column_stack((np.cos(heading), np.sin(heading)))

    def step(self, dt: float, rng: np.random.Generator, own=None) -> None:
        """Advance every obstacle by `dt` seconds; refused moves stay put and turn. (`own`, own ship's
        (position, velocity), is not used: the paper's obstacles ignore us.)"""
        if self.n == 0:
            return
        self.clock += dt
        if self.clock >= self.next_redraw - 1e-9:
            self.velocities = self._random_velocities(rng, self.n)
            self.next_redraw += self.redraw_s
        proposed = self.positions + self.velocities * dt + rng.normal(0.0, self.noise_std, (self.n, 2))
        ok = tracks_clear(self.grid, self.positions, proposed)
        self.positions = np.where(ok[:, None], proposed, self.positions)
        blocked = ~ok
        if blocked.any():
            self.velocities[blocked] = self._random_velocities(rng, int(blocked.sum()))

    fairway = None  # the paper's obstacles keep to no lane

    def roles(self) -> list[str]:
        return ["obstacle"] * self.n

    def state(self) -> dict:
        return {"positions": self.positions.copy(), "velocities": self.velocities.copy(), "clock": self.clock}


@dataclass(frozen=True)
class PaperTraffic:
    """The paper's random obstacles (`Traffic`), a `TrafficModel`: TrafficConfig's obstacle settings set them."""

    kind: ClassVar[str] = "paper"
    keeps_to_fairway: ClassVar[bool] = False

    def build(self, grid: GridMap, traffic, own_speed: float, clearance_m: float) -> Traffic:
        """`traffic.n_obstacles` obstacles (`traffic`: a TrafficConfig) at its obstacle_speed_ratio x `own_speed`."""
        return Traffic(grid, traffic.n_obstacles, traffic.obstacle_speed_ratio * own_speed, traffic.obstacle_noise_m,
                       traffic.redraw_s)


class MovingTraffic(Protocol):
    """The traffic a model builds: what `RiverEnv` spawns, steps and senses."""

    n: int
    positions: np.ndarray  # (n, 2) m, true
    velocities: np.ndarray  # (n, 2) m/s, true
    fairway: Polyline | None  # the lane line the traffic sails (drawn by the figures), or None

    def spawn(self, rng: np.random.Generator, near, corridor: float, avoid: np.ndarray, min_distance: float): ...
    def place(self, positions, velocities, redraw: bool = True) -> None: ...
    def step(self, dt: float, rng: np.random.Generator, own=None) -> None: ...
    def roles(self) -> list[str]: ...
    def state(self) -> dict: ...


class TrafficModel(Protocol):
    """A traffic model's settings (a frozen dataclass: it is part of a hashable EnvConfig)."""

    kind: ClassVar[str]  # its name in flat settings and in traffic_models()
    keeps_to_fairway: ClassVar[bool]  # True: its vessels keep to the fairway, so sweeps start own ship on it

    def build(self, grid: GridMap, traffic, own_speed: float, clearance_m: float) -> MovingTraffic: ...


def traffic_models() -> dict[str, type]:
    """Every traffic model's settings class by kind: the one list flat settings choose from."""
    from rivernav.env.vessel_traffic import FairwayTraffic

    return {model.kind: model for model in (PaperTraffic, FairwayTraffic)}


def traffic_model_from(value) -> TrafficModel:
    """A traffic model from `value`: a model (returned as is), None (the paper's) or a dict naming one by "kind"
    (default "fairway", as a config read back from JSON or dataclasses.asdict gives it) with its settings."""
    if value is None:
        return PaperTraffic()
    if isinstance(value, dict):
        settings = dict(value)
        kind = settings.pop("kind", "fairway")
        models = traffic_models()
        if kind not in models:
            raise RivernavError(f"unknown traffic kind {kind!r}; the traffic models are {', '.join(models)}")
        try:
            return models[kind](**settings)
        except TypeError as exc:
            raise RivernavError(f"traffic {value}: {exc}") from exc
    if not (callable(getattr(value, "build", None)) and isinstance(getattr(value, "kind", None), str)):
        raise RivernavError(f"TrafficConfig.model must be a traffic model (PaperTraffic(), FairwayTraffic(), ... with "
                            f"`kind` and `build`), None or a dict with its 'kind', got {value!r}")
    return value
