"""The Gymnasium environment: `RiverEnv`, registered as `rivernav/RiverNav-v0` on import."""

import gymnasium as gym

from rivernav.env.config import EnvConfig, RewardConfig
from rivernav.env.observation import LABELS, OBS_DIM, SLICES, TENTACLE_NAMES, TENTACLE_OFFSETS
from rivernav.env.river_env import N_ACTIONS, RiverEnv

ENV_ID = "rivernav/RiverNav-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="rivernav.env.river_env:RiverEnv",
                 max_episode_steps=EnvConfig.max_episode_steps)

__all__ = ["ENV_ID", "LABELS", "N_ACTIONS", "OBS_DIM", "SLICES", "TENTACLE_NAMES", "TENTACLE_OFFSETS",
           "EnvConfig", "RewardConfig", "RiverEnv"]
