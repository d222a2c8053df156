"""Reference solution to exercise 4: epsilon_n = start * decay**n, solved for n and for decay."""

import math


def decays_to_floor(epsilon_start, epsilon_decay, epsilon_min):
    """Smallest n with start * decay**n <= floor."""
    if epsilon_start <= epsilon_min:
        return 0
    n = math.log(epsilon_min / epsilon_start) / math.log(epsilon_decay)
    # Round up, but not past an n that is whole up to rounding (1.0 * 0.5**3 == 0.125 exactly).
    return math.ceil(n - 1e-9)


def decay_for(epsilon_start, epsilon_min, n):
    """The decay d with start * d**n = floor."""
    return (epsilon_min / epsilon_start) ** (1.0 / n)


def floor_episode(steps_per_episode, epsilon_start, epsilon_decay, epsilon_min):
    """Per-step decay: the floor arrives after decays_to_floor steps, in episode ceil(steps / episode length)."""
    return max(1, math.ceil(decays_to_floor(epsilon_start, epsilon_decay, epsilon_min) / steps_per_episode))
