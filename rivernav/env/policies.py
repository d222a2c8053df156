"""Two reference policies on the observation alone: the baselines a learnt agent must beat.

- `random_policy`: uniform actions (what an untrained DQN does at epsilon = 1).
- `WaypointFollower`: steer toward the next waypoint of the global path (the goal once none
  remain), picking the heading change closest to the waypoint's bearing. It ignores traffic and land:
  it shows what path guidance alone achieves, so the DQN's job is the avoidance on top.
"""

from __future__ import annotations

import numpy as np

from rivernav.env.observation import SLICES

# Heading change of each action in units of the heading step d (the paper's Eq. 5 reading).
ACTION_TURNS = np.array([-2, -1, 0, 1, 2])


def random_policy(rng: np.random.Generator):
    """A policy drawing uniform actions from `rng`."""
    return lambda obs: int(rng.integers(len(ACTION_TURNS)))


class WaypointFollower:
    """Turn toward the first observed waypoint; `heading_step` is the env's d in radians."""

    def __init__(self, heading_step: float):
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


def run_episode(env, policy, seed: int, options: dict | None = None, max_steps: int | None = None) -> dict:
    """Roll one episode; returns its outcome, return, steps, energy and the vessel's track."""
    obs, info = env.reset(seed=seed, options=options)
    track, total, steps = [env.unwrapped.position.copy()], 0.0, 0
    done = False
    while not done and (max_steps is None or steps < max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        track.append(env.unwrapped.position.copy())
        total, steps, done = total + reward, steps + 1, terminated or truncated
    outcome = "goal" if info["is_success"] else info["collision"] or ("time" if done else "unfinished")
    return {"seed": seed, "outcome": outcome, "return": total, "steps": steps,
            "energy_MJ": info["energy_used"] / 1e6, "track": np.array(track)}
