"""Greedy evaluation on seeded episodes, and the seed ranges that keep training and evaluation apart.

Episode seeds come from three disjoint ranges, so no evaluation episode (start, goal, traffic) was
ever seen in training: training episode k of run seed s uses s * 10**6 + k; the periodic validation
during training uses 10**9 + i; the reported evaluation uses 2 * 10**9 + i. The final re-validation of
the best checkpoints (`DQNConfig.finalists`) uses 10**9 + 5 * 10**5 + i: validation seeds, apart from
the periodic ones.

Episodes are rolled by `rivernav.env.run_episode` and named by its outcomes (`rivernav.env.OUTCOMES`).
"""

from __future__ import annotations

import pandas as pd

from rivernav.env.episode import LAND, TIMEOUT, VESSEL, Policy, run_episode
from rivernav.errors import RivernavError

RUN_SEED_STRIDE = 1_000_000
VALIDATION_SEED_BASE = 1_000_000_000
EVALUATION_SEED_BASE = 2_000_000_000
FINAL_SEED_BASE = VALIDATION_SEED_BASE + 500_000  # the validation range's second half: final re-validation


def train_episode_seed(seed: int, episode: int) -> int:
    if not (0 <= seed < VALIDATION_SEED_BASE // RUN_SEED_STRIDE and 0 <= episode < RUN_SEED_STRIDE):
        raise RivernavError(f"run seed must be in [0, 1000) and episodes < 10**6, got seed={seed}, episode={episode}")
    return seed * RUN_SEED_STRIDE + episode


def validation_seeds(n: int) -> list[int]:
    return [VALIDATION_SEED_BASE + i for i in range(n)]


def final_validation_seeds(n: int) -> list[int]:
    """Seeds of the finalists' re-validation: validation seeds, none of them a periodic validation's."""
    return [FINAL_SEED_BASE + i for i in range(n)]


def evaluation_seeds(n: int) -> list[int]:
    return [EVALUATION_SEED_BASE + i for i in range(n)]


def evaluate(env, policy: Policy, seeds, options: dict | None = None) -> pd.DataFrame:
    """One row per seeded episode of `policy(obs)` (a `DQNAgent` acts greedily): `run_episode`'s fields
    without the track (seed, success, outcome, return, steps, energy_used in J, distance_to_goal, path_deviation)."""
    if not (hasattr(env, "reset") and hasattr(env, "step")) or not callable(policy):
        raise RivernavError(f"evaluate(env, policy, seeds) takes the environment first and a callable policy "
                            f"(obs -> action) second, got {type(env).__name__} and {type(policy).__name__}")
    return pd.DataFrame([run_episode(env, policy, s, options, record_track=False) for s in seeds])


def summarize(episodes: pd.DataFrame) -> dict:
    """Success rate, outcome counts and mean return of an `evaluate` table."""
    n = len(episodes)
    if n == 0:
        return {"episodes": 0, "success_rate": float("nan")}
    counts = episodes["outcome"].value_counts()
    return {
        "episodes": n,
        "success_rate": float(episodes["success"].mean()),
        "land_collisions": int(counts.get(LAND, 0)),
        "vessel_collisions": int(counts.get(VESSEL, 0)),
        "timeouts": int(counts.get(TIMEOUT, 0)),
        "mean_return": float(episodes["return"].mean()),
        "mean_steps": float(episodes["steps"].mean()),
    }
