"""rivernav: energy-optimised BIT* and a Deep Q-Network for vessels in inland waterways."""

from rivernav.errors import RivernavError
from rivernav.maps import GridMap, load_map

__all__ = ["GridMap", "RivernavError", "load_map"]
__version__ = "0.1.0"
