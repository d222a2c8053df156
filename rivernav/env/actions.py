"""The env's action encoding: five heading changes (the paper's Eq. 5), optionally times speed levels.

Action `a` = heading index (a % 5) + 5 x speed index. With the default `WorldConfig.speed_levels = (1.0,)`
there is one speed level, so the action space is the paper's `Discrete(5)`; with, say, (1.0, 0.5, 0.0) it
is `Discrete(15)`: actions 0-4 are the paper's heading changes at full speed, 5-9 the same at half
speed, 10-14 at a stop (heading still changes: the kinematic vessel turns on the spot). So every
policy written for five actions still works, at full speed, on any speed-level env.

A speed level is a share of the vessel's service speed through the water. In the kinematic model a
speed change takes effect at once, as a heading change does (`SURGE_LAG_S` = 0); the dynamic rungs of
`rivernav.env.dynamics` follow a commanded speed with their own surge lag.
"""

from __future__ import annotations

import math

import numpy as np

from rivernav.errors import RivernavError

N_ACTIONS = 5  # the paper's five heading actions (Eq. 5)
ACTION_TURNS = np.array([-2, -1, 0, 1, 2])  # heading change of each action in units of d (the paper's Eq. 5)
# s, time constant of the kinematic vessel's speed response: 0, a new speed holds from the step it is
# commanded (our choice: the kinematic vessel has no inertia in yaw either; see rivernav.env.dynamics).
SURGE_LAG_S = 0.0
FULL_SPEED = 1.0  # the first speed level: the service speed, so actions 0-4 are the paper's


def check_speed_levels(levels) -> tuple[float, ...]:
    """`WorldConfig.speed_levels` as a tuple of floats, or a RivernavError: a non-empty tuple (or list) of distinct
    shares of the service speed in [0, 1], the first 1.0."""
    example = "e.g. speed_levels=(1.0, 0.5, 0.0)"
    if not isinstance(levels, tuple | list) or not levels:
        raise RivernavError(f"WorldConfig.speed_levels must be a non-empty tuple of shares of the service speed "
                            f"({example}), got {levels!r}")
    for level in levels:
        real = isinstance(level, int | float | np.integer | np.floating) and not isinstance(level, bool)
        if not (real and math.isfinite(level) and 0.0 <= level <= 1.0):
            raise RivernavError(f"WorldConfig.speed_levels holds {level!r}: each level must be a share of the service "
                                f"speed in [0, 1] ({example})")
    if levels[0] != FULL_SPEED:
        raise RivernavError(f"WorldConfig.speed_levels must start with 1.0 (full speed, so actions 0-4 stay the "
                            f"paper's), got {levels!r} ({example})")
    if len(set(levels)) != len(levels):
        raise RivernavError(f"WorldConfig.speed_levels repeats a level: {levels!r}; give each share once ({example})")
    return tuple(float(level) for level in levels)


def action_index(turn: int, speed_index: int = 0) -> int:
    """The action that turns `turn` units of d (-2..2) at speed level number `speed_index` (0 = full speed)."""
    if turn not in (-2, -1, 0, 1, 2) or isinstance(turn, bool):
        raise RivernavError(f"turn must be a whole number of heading steps in -2..2, got {turn!r}")
    if not (isinstance(speed_index, int | np.integer) and not isinstance(speed_index, bool) and speed_index >= 0):
        raise RivernavError(f"speed_index must be a whole number >= 0 (an index into speed_levels), "
                            f"got {speed_index!r}")
    return int(turn) + 2 + N_ACTIONS * int(speed_index)


def decode_action(action, n_levels: int) -> tuple[int, int]:
    """(turn in units of d, speed index) of `action`; a cheap check, `Discrete.contains` costs ~50 us."""
    try:
        index = int(action)
    except (TypeError, ValueError):
        index = -1
    n = N_ACTIONS * n_levels
    if not (0 <= index < n and index == action):
        raise RivernavError(f"action must be an int in 0..{n - 1}, got {action!r}")
    return int(ACTION_TURNS[index % N_ACTIONS]), index // N_ACTIONS
