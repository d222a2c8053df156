"""Reference solution to exercise 1: the informed-set transform of Gammell et al. (IROS 2014), in 2-D.

Uniform in the unit disc (radius sqrt(u), so equal areas get equal counts), stretched to the semi-axes
(c_best / 2, sqrt(c_best^2 - d^2) / 2), rotated onto the start->goal direction, shifted to the midpoint.
A linear map scales every area by the same factor, so uniform stays uniform.
"""

import numpy as np

from rivernav.errors import RivernavError


def sample_informed(start, goal, c_best, n, rng):
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    d = float(np.hypot(*(goal - start)))
    if not c_best >= d:
        raise RivernavError(f"c_best = {c_best} is shorter than the start-goal distance {d:.3f}: no such path")
    radius = np.sqrt(rng.random(n))
    angle = rng.uniform(0, 2 * np.pi, n)
    disc = np.column_stack((radius * np.cos(angle), radius * np.sin(angle)))
    axes = np.array([c_best / 2, np.sqrt(c_best**2 - d**2) / 2])
    major = (goal - start) / d
    rotation = np.column_stack((major, [-major[1], major[0]]))  # columns: major and minor axis directions
    return (disc * axes) @ rotation.T + (start + goal) / 2
