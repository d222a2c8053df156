"""A per-step COLREG compliance signal for a learner: must own ship turn to starboard now, and did it?

`starboard_duty` says, for each observed target, whether own ship is bound to alter to starboard at
this moment: the encounter is head-on (Rule 14: "each shall alter her course to starboard") or a
crossing in which own ship gives way (Rules 15, 16: keep out of the way and avoid crossing ahead of a
target on the starboard side, i.e. pass astern of it, which is a starboard turn), and there is a risk of
collision (Rule 7): the closest approach on both present courses lies ahead (TCPA > 0) and within
`risk_dcpa` m (`RISK_DCPA_RADII` safe radii, the compliance check's own threshold). Overtaking is left
out: Rule 13 lets the overtaking vessel pass on either side.

`breaches_duty` is the step's verdict: under such a duty, any step that does not turn to starboard (a
port turn, or holding course while the risk lasts) breaches it. Holding course is counted too because
the risk only ends when the alteration is large enough to open the CPA ("substantial", Rule 8(b)), so a
learner is pushed to keep turning until it is. `RiverEnv` pays `RewardConfig.colregs_breach` per breaching
step (off by default).
"""

from __future__ import annotations

import numpy as np

from rivernav.colregs.cpa import cpa_tcpa
from rivernav.colregs.encounters import GIVE_WAY, HEAD_ON, classify_pair

#: The encounter classes in which own ship must alter to starboard (Rules 14 and 15).
STARBOARD_DUTY_CLASSES = (HEAD_ON, GIVE_WAY)
#: m/s. A target slower than this has no course to read its aspect from; it raises no duty.
MIN_TARGET_SPEED = 0.05


def starboard_duty(p_own, heading_own: float, v_own, p_targets, v_targets, risk_dcpa: float) -> np.ndarray:
    """(K,) bool: for each target, whether own ship must alter to starboard now (see the module doc).

    Positions (K, 2) m and velocities (K, 2) m/s over ground; `heading_own` is the env's heading (rad,
    counter-clockwise from east), a target's heading is its course over ground.
    """
    p_targets = np.asarray(p_targets, dtype=float).reshape(-1, 2)
    v_targets = np.asarray(v_targets, dtype=float).reshape(-1, 2)
    if not len(p_targets):
        return np.zeros(0, dtype=bool)
    dcpa, tcpa = cpa_tcpa(np.asarray(p_own, dtype=float), np.asarray(v_own, dtype=float), p_targets, v_targets)
    moving = np.hypot(*v_targets.T) >= MIN_TARGET_SPEED
    risk = moving & (tcpa > 0) & (dcpa < risk_dcpa)
    duty = np.zeros(len(p_targets), dtype=bool)
    if risk.any():
        idx = np.flatnonzero(risk)
        kinds = np.atleast_1d(classify_pair(np.asarray(p_own, dtype=float), heading_own, p_targets[idx],
                                            np.arctan2(v_targets[idx, 1], v_targets[idx, 0])))
        duty[idx] = np.isin(kinds, STARBOARD_DUTY_CLASSES)
    return duty


def breaches_duty(duty, turn: float) -> bool:
    """Whether a step with heading change `turn` (env convention: positive = counter-clockwise = to port)
    breaches a starboard duty toward any target (`duty` from `starboard_duty`): only a starboard turn does not."""
    return bool(np.any(duty)) and turn >= 0
