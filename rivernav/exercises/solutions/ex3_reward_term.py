"""Reference solution to exercise 3: a smooth quadratic penalty between the safe and the caution radius.

p(gap) = -k (1 - s)^2 with s = (gap - safe) / (caution - safe) clipped to [0, 1]: zero with zero slope at
the caution radius (no cliff), steepest near the safe radius, and -k at and inside it. k = 2.5 keeps a
vessel that lingers at the safe radius forever (-k / (1 - 0.9) = -25) better off than one that collides
(-50), and a full pass through the caution zone costs a few steps' worth of progress.
"""

import numpy as np

WORST_STEP = 2.5  # our choice: half the -5 per step at which lingering would equal a collision (gamma 0.9)


def proximity_penalty(gap, safe_radius, caution_radius):
    s = np.clip((np.asarray(gap, dtype=float) - safe_radius) / (caution_radius - safe_radius), 0.0, 1.0)
    return -WORST_STEP * (1.0 - s) ** 2


def shaping(gap_before, gap_after, gamma, safe_radius=50.0, caution_radius=150.0):
    return gamma * proximity_penalty(gap_after, safe_radius, caution_radius) - proximity_penalty(
        gap_before, safe_radius, caution_radius)
