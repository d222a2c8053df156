"""Waterway maps: the occupancy grid, its collision queries, and the bundled and held-out maps."""

from rivernav.maps.grid import GridMap, as_points
from rivernav.maps.library import (
    bundled_map_names,
    grid_sha256,
    is_held_out,
    load_map,
    read_map,
    unseen_map_names,
    write_map,
)

__all__ = ["GridMap", "as_points", "bundled_map_names", "grid_sha256", "is_held_out", "load_map", "read_map",
           "unseen_map_names", "write_map"]
