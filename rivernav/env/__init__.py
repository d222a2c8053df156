"""The Gymnasium environment `RiverEnv` and its episode contract.

`rivernav/RiverNav-v0` is registered on import (and `import rivernav` imports this package), so
`gym.make("rivernav/RiverNav-v0")` works after `import rivernav`; without any import,
`gym.make("rivernav:rivernav/RiverNav-v0")` has Gymnasium import the package first.
"""

import gymnasium as gym

from rivernav.env.actions import action_index
from rivernav.env.config import EnvConfig, EpisodeConfig, RewardConfig, SensingConfig, TrafficConfig, WorldConfig
from rivernav.env.episode import COLLISIONS, LAND, OUTCOMES, RUNNING, SUCCESS, TIMEOUT, VESSEL, Policy, run_episode
from rivernav.env.observation import LABELS, OBS_DIM, SLICES, TENTACLE_NAMES, TENTACLE_OFFSETS, ObservationView, decode
from rivernav.env.policies import RandomPolicy, WaypointFollower
from rivernav.env.river_env import ACTION_TURNS, N_ACTIONS, RiverEnv

ENV_ID = "rivernav/RiverNav-v0"


def register() -> None:
    """Register `ENV_ID` with Gymnasium, once."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="rivernav.env.river_env:RiverEnv",
                     max_episode_steps=EpisodeConfig.max_episode_steps)


register()

__all__ = ["ACTION_TURNS", "COLLISIONS", "ENV_ID", "LABELS", "LAND", "N_ACTIONS", "OBS_DIM", "OUTCOMES", "RUNNING",
           "SLICES", "SUCCESS", "TENTACLE_NAMES", "TENTACLE_OFFSETS", "TIMEOUT", "VESSEL", "EnvConfig", "EpisodeConfig",
           "ObservationView", "Policy", "RandomPolicy", "RewardConfig", "RiverEnv", "SensingConfig", "TrafficConfig",
           "WaypointFollower", "WorldConfig", "action_index", "decode", "register", "run_episode"]
