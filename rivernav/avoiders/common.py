"""What every classical avoider reads from the env, and how its choice becomes an env action.

The avoiders see what the hybrid sees: own ship's pose and speed (the env's `position`, `heading`, `speed`
and the current at the vessel), the traffic as sensed this step (`RiverEnv.sensed_traffic()`: world-frame
positions and velocities over ground of every vessel within sensor range, with the same noise as the
observation's), the route's next waypoint and the eight land tentacles (from the 36-number state).

Actions: the env's five heading changes (`ACTION_TURNS` x `heading_step`), times the speed levels
`getattr(env.config, "speed_levels", (1.0,))` when the env has more than one: action index
`level * n_turns + turn` (`ActionSet`). The land shield is the hybrid's (`RouteFusion.land_range`): a heading
change whose tentacle range to land is under `land_stop` is dropped, unless every one would be.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.colregs.encounters import NONE, classify_pair
from rivernav.env import ACTION_TURNS, SLICES, TENTACLE_OFFSETS
from rivernav.env.observation import ray_ranges, wrap_angle
from rivernav.errors import RivernavError
from rivernav.hybrid import RouteFusion

#: m/s. A target slower than this has no heading to read from its velocity: it is classed NONE (no rule
#: applies to a vessel at rest in Rules 13-15) and avoided as an obstacle only. Our choice: well under
#: the slowest traffic (0.3 x 3 m/s) and over the 1 m position noise per 5 s step read as a velocity.
STATIONARY_SPEED = 0.1


@dataclass(frozen=True)
class OwnShip:
    """Own ship now: world position (m), env heading (rad, CCW from east), speed through water (m/s) and
    the current at the vessel (m/s, world frame)."""

    position: np.ndarray
    heading: float
    speed: float
    current: np.ndarray

    def ground_velocity(self, headings, speed_factors=1.0) -> np.ndarray:
        """(..., 2) m/s over ground when sailing each heading at each speed factor of `speed` (broadcast)."""
        headings = np.asarray(headings, float)
        water = self.speed * np.asarray(speed_factors, float)[..., None] * np.stack(
            (np.cos(headings), np.sin(headings)), -1)
        return water + self.current


def own_ship(env) -> OwnShip:
    """Own ship's state from a `RiverEnv` mid-episode."""
    current = np.asarray(env.current_at(env.position[0], env.position[1]), float)
    return OwnShip(env.position.copy(), float(env.heading), float(env.speed), current)


def sensed_targets(env) -> tuple[np.ndarray, np.ndarray]:
    """(positions (K, 2) m, velocities (K, 2) m/s), world frame: the traffic as sensed this step."""
    positions, velocities = env.sensed_traffic()
    return np.asarray(positions, float).reshape(-1, 2), np.asarray(velocities, float).reshape(-1, 2)


def encounter_kinds(own: OwnShip, positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """(K,) own ship's encounter class with each target (`rivernav.colregs.encounters`), NONE at rest."""
    if not len(positions):
        return np.array([], dtype=object)
    target_heading = np.arctan2(velocities[:, 1], velocities[:, 0])
    kinds = np.atleast_1d(classify_pair(own.position, own.heading, positions, target_heading)).astype(object)
    kinds[np.hypot(*velocities.T) < STATIONARY_SPEED] = NONE
    return kinds


def route_course(obs: np.ndarray, heading: float) -> float:
    """Env heading (rad) toward the route's next waypoint in the state (the goal once none is left)."""
    obs = np.asarray(obs, float)
    target = obs[SLICES["waypoints"]][:2]
    if not target.any():
        target = obs[SLICES["goal"]][:2]
    return float(wrap_angle(heading + np.arctan2(target[1], target[0])))


def land_range_along(obs: np.ndarray, sensor_range: float, offsets) -> np.ndarray:
    """(C,) m: land along each course offset from the bow (rad, CCW): its two bracketing tentacles' ranges
    interpolated by angle as a weighted harmonic mean (the shorter ray weighs more: errs toward caution),
    as `RouteFusion.land_range` does for the five heading changes."""
    rays = np.maximum(ray_ranges(obs, sensor_range), 1e-9)
    step = 2.0 * np.pi / len(TENTACLE_OFFSETS)  # 45 deg, the tentacles' spacing
    position = np.mod(np.asarray(offsets, float), 2.0 * np.pi) / step  # in tentacle steps, CCW from the bow
    lower = np.floor(position).astype(int) % len(TENTACLE_OFFSETS)
    upper = (lower + 1) % len(TENTACLE_OFFSETS)
    weight = position - np.floor(position)
    angle_index = np.mod(np.round(TENTACLE_OFFSETS / step).astype(int), len(TENTACLE_OFFSETS))
    ray_at = np.empty(len(TENTACLE_OFFSETS))
    ray_at[angle_index] = rays  # ranges by CCW angle index: 0 deg, 45, 90, ...
    return 1.0 / ((1.0 - weight) / ray_at[lower] + weight / ray_at[upper])


class ActionSet:
    """The env's actions as (heading change rad, speed factor) pairs; index = level * n_turns + turn."""

    def __init__(self, heading_step: float, speed_levels=(1.0,), n_actions: int | None = None):
        self.turns = ACTION_TURNS * float(heading_step)  # rad, CCW positive: negative = starboard
        self.levels = np.asarray(tuple(speed_levels), float)
        if not len(self.levels) or not (np.isfinite(self.levels).all() and (self.levels > 0).all()):
            raise RivernavError(f"speed_levels must be positive speed factors, e.g. (1.0,), got {speed_levels!r}")
        n = len(self.turns) * len(self.levels)
        if n_actions is not None and n_actions != n:
            raise RivernavError(f"the env has {n_actions} actions but {len(self.turns)} heading changes x "
                                f"{len(self.levels)} speed levels make {n}; the avoiders read action index as "
                                f"level * {len(self.turns)} + turn")
        self.turn = np.tile(self.turns, len(self.levels))  # per action
        self.factor = np.repeat(self.levels, len(self.turns))  # per action

    @classmethod
    def for_env(cls, env) -> ActionSet:
        levels = getattr(env.config, "speed_levels", (1.0,)) or (1.0,)
        return cls(env.config.world.heading_step_rad, levels, int(env.action_space.n))

    def __len__(self) -> int:
        return len(self.turn)


class LandShield:
    """The hybrid's land shield on the env's heading changes (`RouteFusion.land_range`), repeated per level."""

    def __init__(self, actions: ActionSet, heading_step: float, sensor_range: float, land_stop: float):
        if not (np.isfinite(land_stop) and land_stop >= 0):
            raise RivernavError(f"land_stop must be a finite number of metres >= 0, got {land_stop!r}")
        self.actions, self.land_stop = actions, float(land_stop)
        self.fusion = RouteFusion(lambda obs: np.zeros(len(ACTION_TURNS)), heading_step, sensor_range, 0.0, land_stop)

    def safe(self, obs: np.ndarray) -> np.ndarray:
        """(actions,) bool: land-safe actions; all of them if none is (nothing is left to choose)."""
        ok = np.tile(self.fusion.land_range(obs) >= self.land_stop, len(self.actions.levels))
        return ok if ok.any() else np.ones(len(self.actions), dtype=bool)


def steer_action(actions: ActionSet, heading: float, course: float, factor: float, allowed: np.ndarray) -> int:
    """The allowed action whose new heading lands closest to `course` (rad), at the speed level nearest
    `factor`; the nearest level among the allowed ones first, then the turn."""
    want = float(wrap_angle(course - heading))
    miss = np.abs(actions.turn - np.clip(want, actions.turns.min(), actions.turns.max()))
    level_gap = np.abs(actions.factor - factor)
    score = np.where(allowed, level_gap * 1e3 + miss, np.inf)  # level first: a whole level outweighs any turn
    return int(np.argmin(score))
