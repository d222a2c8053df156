"""Moving traffic: the paper's linear obstacle model, vectorised over all obstacles.

Each obstacle moves as x <- x + v dt + w, with v a fixed-speed velocity in a uniformly random
direction and w Gaussian noise (the paper's "water flow disturbances and uncertainties"). Every
`redraw_s` seconds all directions are re-drawn. Obstacles stay on water: a move whose track would
touch land is refused, and that obstacle stays put and draws a new direction (it "turns away").
"""

from __future__ import annotations

import numpy as np

from rivernav.env.collision import tracks_clear
from rivernav.errors import RivernavError
from rivernav.maps import GridMap

# Candidate spawn points drawn per obstacle per round; water near the path is a small part of the map.
SPAWN_CANDIDATES_PER_OBSTACLE = 40
SPAWN_ROUNDS = 5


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
        positions = np.asarray(positions, dtype=float).reshape(-1, 2)
        velocities = np.asarray(velocities, dtype=float).reshape(-1, 2)
        if positions.shape != velocities.shape:
            raise RivernavError(f"traffic positions {positions.shape} and velocities {velocities.shape} differ")
        if not self.grid.is_free(positions).all():
            raise RivernavError("traffic positions must lie on water; move the obstacles off land")
        self.n, self.positions, self.velocities = len(positions), positions.copy(), velocities.copy()
        self.clock = 0.0
        self.next_redraw = self.redraw_s if redraw else np.inf

    def _random_velocities(self, rng: np.random.Generator, n: int) -> np.ndarray:
        heading = rng.uniform(-np.pi, np.pi, n)
        return self.speed * np.column_stack((np.cos(heading), np.sin(heading)))

    def step(self, dt: float, rng: np.random.Generator) -> None:
        """Advance every obstacle by `dt` seconds; refused moves stay put and turn."""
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

    def state(self) -> dict:
        return {"positions": self.positions.copy(), "velocities": self.velocities.copy(), "clock": self.clock}
