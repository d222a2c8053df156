"""Greedy evaluation on seeded episodes, and the seed ranges that keep training and evaluation apart.

Episode seeds come from three disjoint ranges, so no evaluation episode (start, goal, traffic) was
ever seen in training: training episode k of run seed s uses s * 10**6 + k; the periodic validation
during training uses 10**9 + i; the reported evaluation uses 2 * 10**9 + i.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rivernav.errors import RivernavError

RUN_SEED_STRIDE = 1_000_000
VALIDATION_SEED_BASE = 1_000_000_000
EVALUATION_SEED_BASE = 2_000_000_000


def train_episode_seed(seed: int, episode: int) -> int:
    if not (0 <= seed < VALIDATION_SEED_BASE // RUN_SEED_STRIDE and 0 <= episode < RUN_SEED_STRIDE):
        raise RivernavError(f"run seed must be in [0, 1000) and episodes < 10**6, got seed={seed}, episode={episode}")
    return seed * RUN_SEED_STRIDE + episode


def validation_seeds(n: int) -> list[int]:
    return [VALIDATION_SEED_BASE + i for i in range(n)]


def evaluation_seeds(n: int) -> list[int]:
    return [EVALUATION_SEED_BASE + i for i in range(n)]


class RandomPolicy:
    """Uniformly random actions from a seeded Generator: the baseline every result is reported beside."""

    def __init__(self, n_actions: int, seed: int = 0):
        self.n_actions, self.rng = int(n_actions), np.random.default_rng(seed)

    def act(self, obs, greedy: bool = True) -> int:
        return int(self.rng.integers(self.n_actions))


def run_episode(policy, env, seed: int, options: dict | None = None) -> dict:
    """One episode with `policy.act(obs, greedy=True)`; the outcome read from the final `info`."""
    obs, info = env.reset(seed=int(seed), options=options)
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs, greedy=True))
        total, steps, done = total + float(reward), steps + 1, terminated or truncated
    collision = info.get("collision")
    success = bool(info.get("is_success", False))
    return {
        "seed": int(seed),
        "success": success,
        "outcome": "success" if success else (f"{collision} collision" if collision else "timeout"),
        "return": total,
        "steps": steps,
        "energy_used": float(info.get("energy_used", np.nan)),
        "distance_to_goal": float(info.get("distance_to_goal", np.nan)),
        "path_deviation": float(info.get("path_deviation", np.nan)),
    }


def evaluate(policy, env, seeds, options: dict | None = None) -> pd.DataFrame:
    """One row per seeded episode: success, outcome (success / land / vessel collision / timeout), return, ..."""
    return pd.DataFrame([run_episode(policy, env, s, options) for s in seeds])


def summarize(episodes: pd.DataFrame) -> dict:
    """Success rate, outcome counts and mean return of an `evaluate` table."""
    n = len(episodes)
    if n == 0:
        return {"episodes": 0, "success_rate": float("nan")}
    counts = episodes["outcome"].value_counts()
    return {
        "episodes": n,
        "success_rate": float(episodes["success"].mean()),
        "land_collisions": int(counts.get("land collision", 0)),
        "vessel_collisions": int(counts.get("vessel collision", 0)),
        "timeouts": int(counts.get("timeout", 0)),
        "mean_return": float(episodes["return"].mean()),
        "mean_steps": float(episodes["steps"].mean()),
    }
