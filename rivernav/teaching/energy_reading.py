"""Notebook 02's reading of the resistance curves: how fast power grows with speed."""

from __future__ import annotations

import numpy as np


def power_exponent(speeds_m_s, power_w, i: int, j: int) -> float:
    """The exponent n of P ~ V^n between the i-th and j-th speed: log(P_j / P_i) / log(V_j / V_i)."""
    return float(np.log(power_w[j] / power_w[i]) / np.log(speeds_m_s[j] / speeds_m_s[i]))
