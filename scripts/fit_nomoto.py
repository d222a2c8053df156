"""Fit the Nomoto rung's K', T' and neutral rudder angle (rivernav.env.dynamics) to the KVLCC2's published manoeuvres.

Targets: the KVLCC2's +35-degree advance and tactical diameter and its first and second +10/10 overshoots as
computed with the MMG standard method by Yasukawa & Yoshimura (2015) (`rivernav.env.mmg.PUBLISHED`), by
Nelder-Mead on the sum of squared relative errors, the model integrated at 0.1 s sub-steps (at 45.5 m).
The -35 degree turn, the -10/10 and the +-20/20 zig-zags are left out of the fit: they are its checks.
Run: PYTHONPATH=. python scripts/fit_nomoto.py   (a few minutes; prints the constants to paste)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from rivernav.env import dynamics, manoeuvres, mmg

STEP_S = 0.1


def indices(model) -> np.ndarray:
    turn = manoeuvres.turning_indices(manoeuvres.turning_circle(model, step=STEP_S))
    first, second = manoeuvres.overshoots(manoeuvres.zigzag(model, 10.0, step=STEP_S), 10.0)
    return np.array([turn["advance"], turn["tactical_diameter"], first, second])


def main() -> None:
    published = mmg.PUBLISHED["mmg"]
    target = np.array([*published["turn+35"], *published["zigzag+10"]])
    nomoto = dynamics.make_dynamics("nomoto", 3.0)

    def error(p) -> float:
        if p[0] <= 0 or p[1] <= 0:
            return 10.0
        dynamics.NOMOTO_K, dynamics.NOMOTO_T, dynamics.NOMOTO_RUDDER_BIAS = p
        return float(np.sum(((indices(nomoto) - target) / target) ** 2))

    start = [dynamics.NOMOTO_K, dynamics.NOMOTO_T, dynamics.NOMOTO_RUDDER_BIAS]
    fit = minimize(error, start, method="Nelder-Mead", options={"maxiter": 200, "xatol": 1e-4, "fatol": 1e-7})
    k, t, bias = fit.x
    error(fit.x)
    print(f"published advance, tactical diameter (L), +10/10 overshoots (deg): {np.round(target, 3)}")
    print(f"fit   {np.round(indices(nomoto), 3)}")
    print(f"NOMOTO_K = {k:.3f}\nNOMOTO_T = {t:.3f}\nNOMOTO_RUDDER_BIAS = {bias:.5f}  # {math.degrees(bias):.2f} deg")


if __name__ == "__main__":
    main()
