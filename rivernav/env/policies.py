"""Two reference policies on the observation alone: the baselines a learnt agent must beat.

Both are `Policy`s (observation -> action), as the DQN agent and the navigators' fused policies are:

- `RandomPolicy`: uniform actions (what an untrained DQN does at epsilon = 1).
- `WaypointFollower`: steer toward the next waypoint of the global path (the goal once none
  remain), picking the heading change closest to the waypoint's bearing. It ignores traffic and land:
  it shows what path guidance alone achieves, so the DQN's job is the avoidance on top.
"""

from __future__ import annotations

import numpy as np

from rivernav.env.observation import SLICES
from rivernav.env.river_env import ACTION_TURNS, N_ACTIONS
from rivernav.errors import RivernavError, is_count


class RandomPolicy:
    """Uniformly random actions from `seed` (an int, or a `np.random.Generator` to draw from)."""

    def __init__(self, n_actions: int = N_ACTIONS, seed: int | np.random.Generator = 0):
        if not is_count(n_actions, 1):
            raise RivernavError(f"n_actions must be a whole number >= 1, e.g. {N_ACTIONS}, got {n_actions!r}")
        if not (is_count(seed) or isinstance(seed, np.random.Generator)):
            raise RivernavError(f"seed must be a whole number >= 0 or a numpy.random.Generator, got {seed!r}")
        self.n_actions, self.rng = int(n_actions), np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray) -> int:
        return int(self.rng.integers(self.n_actions))


class WaypointFollower:
    """Turn toward the first observed waypoint; `heading_step` is the env's d in radians."""

    def __init__(self, heading_step: float):
        real = isinstance(heading_step, int | float | np.integer | np.floating) and not isinstance(heading_step, bool)
        if not (real and np.isfinite(heading_step) and heading_step > 0):
            raise RivernavError(f"heading_step must be a positive angle in radians, the env's d (e.g. "
                                f"WaypointFollower(env.config.world.heading_step_rad)), got {heading_step!r}")
        self.heading_step = float(heading_step)

    def __call__(self, obs: np.ndarray) -> int:
        return int(np.argmin(self.turn_errors(obs)))

    def turn_errors(self, obs: np.ndarray) -> np.ndarray:
        """|heading change of each action - bearing of the next waypoint|, radians (the hybrid ranks by it)."""
        target = obs[SLICES["waypoints"]][:2]
        if not target.any():  # no waypoint left: head for the goal
            target = obs[SLICES["goal"]][:2]
        bearing = float(np.arctan2(target[1], target[0]))  # body frame: CCW from the bow
        return np.abs(ACTION_TURNS * self.heading_step - bearing)
