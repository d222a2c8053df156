"""A velocity-obstacle avoider behind the MEO-BIT* route, with COLREG constraints on the velocity set.

Follows Fiorini and Shiller, "Motion planning in dynamic environments using velocity obstacles", Int. J.
Robotics Research 17(7), 1998 (the truncated velocity obstacle), and Kuwata, Wolf, Zarzhitsky and Huntsberger,
"Safe maritime autonomous navigation with COLREGS, using velocity obstacles", IEEE J. Oceanic Eng. 39(1),
2014 (COLREG constraints on the velocity set, the desired velocity from the route, the least-bad fallback).

Each target B at relative position r = p_B - p_A with velocity v_B forbids the own velocities v whose
relative velocity w = v - v_B would bring own ship within R of B within the horizon T, holding both velocities:

    VO_B = { v : min over t in [0, T] of | r - w t | < R },   R = safe radius x (1 + VO_MARGIN_RADII).

A cone with its apex at v_B, its axis along r and half-angle asin(R / |r|), cut off at the time horizon
(velocities that would take longer than T to get there are free). Kuwata's COLREG set adds, for a head-on
or crossing give-way target (Rules 14, 15), the velocities that would pass it on the wrong side, leaving
it to starboard (r x w > 0: w turns counter-clockwise of the line of sight), closer than
COLREG_RISK_RADII safe radii; and for a crossing stand-on target the turns to port (Rule 17(c)).

The candidates are the env's actions (five heading changes, times the speed levels if the env has
several), each the velocity over ground it would sail in the next step. The avoider picks the land-safe
candidate nearest the route's desired velocity (nominal speed toward the next waypoint) outside every VO
and the COLREG set; if none is, the one of least penetration (metres of R its closest approach falls short
of, the deepest over the targets) plus COLREG_FALLBACK_SHARE of the cone's margin (R minus the safe radius)
for a COLREG-forbidden one: at 1, a wrong-side pass is taken only when every right-side candidate would
come within the bare safe radius. No target in sensor range: the route's velocity, as the waypoint
follower steers. The candidates are one step's headings, so an avoidance that needs a 60 deg turn takes
two steps, each the best of its five.

The reciprocal variant (RVO: each vessel takes half the avoidance) is not used: the env's traffic never
reacts to us, so the half it would leave to the other vessel is never taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.avoiders.common import ActionSet, LandShield, encounter_kinds, own_ship, route_course, sensed_targets
from rivernav.colregs.compliance import RISK_DCPA_RADII
from rivernav.colregs.encounters import GIVE_WAY, HEAD_ON, STAND_ON
from rivernav.env.observation import wrap_angle
from rivernav.errors import RivernavError
from rivernav.hybrid import HybridNavigator, NavigatorConfig

#: s. The truncation time of every cone (Fiorini and Shiller's time horizon). Our choice: 120 s (24 steps)
#: covers a head-on target from the 500 m sensor range in (closing at 6 m/s it arrives in ~80 s) and a
#: crossing one (~120 s at right angles), so the avoider acts as soon as a target is sensed.
VO_HORIZON_S = 120.0
#: The cone's radius beyond the env's safe radius, in safe radii: R = 50 m x 1.7 = 85 m. Chosen on the tuning
#: variants only (benchmarks/results/avoiders.md): of 0.5 and 0.7, both without a collision, the one with the
#: larger closest approach (85 m against 75 m over 44 variants).
VO_MARGIN_RADII = 0.7
#: A wrong-side pass is a COLREG violation when closer than this many safe radii (150 m): the kit's risk of
#: collision (rivernav.colregs.compliance.RISK_DCPA_RADII); a wider pass on either side involves no risk.
COLREG_RISK_RADII = RISK_DCPA_RADII
#: A COLREG-forbidden candidate pays this share of the cone's margin (R - safe radius) in the fallback: at 1, a
#: wrong-side pass is taken only when every right-side one would come within the bare safe radius.
COLREG_FALLBACK_SHARE = 1.0
#: m of penetration per m/s of distance to the desired velocity, breaking ties in the fallback (our choice:
#: small, so separation decides and the route only among equals).
DEVIATION_TIEBREAK = 0.5
#: rad. A candidate heading further left of own ship's than this is a turn to port (Rule 17(c)): one degree,
#: our choice, so that holding course (0 up to rounding) never counts as one.
PORT_TURN_RAD = np.deg2rad(1.0)
#: m: the hybrid's land shield distance (NavigatorConfig.land_stop_m).
LAND_STOP = NavigatorConfig.land_stop_m


def closest_approach_within(rel_position: np.ndarray, rel_velocity: np.ndarray, horizon: float):
    """(distance (A, K) m, time (A, K) s) of the closest approach within [0, horizon] s.

    `rel_position` (K, 2): target minus own ship; `rel_velocity` (A, K, 2): own velocity minus the target's,
    per candidate; the gap at time t is rel_position - rel_velocity t."""
    w = np.asarray(rel_velocity, float)
    r = np.asarray(rel_position, float)[None]
    speed2 = np.einsum("akj,akj->ak", w, w)
    t = np.clip(np.einsum("akj,akj->ak", r, w) / np.maximum(speed2, 1e-12), 0.0, horizon)
    gap = r - w * t[..., None]
    return np.hypot(gap[..., 0], gap[..., 1]), t


@dataclass(frozen=True)
class VOAssessment:
    """One decision's working, per candidate action (A) and target (K): for tests and figures."""

    velocities: np.ndarray  # (A, 2) m/s over ground
    desired: np.ndarray  # (2,) m/s over ground
    penetration: np.ndarray  # (A, K) m: R minus the closest approach within the horizon, 0 outside the VO
    forbidden: np.ndarray  # (A,) bool: in the COLREG set
    land_safe: np.ndarray  # (A,) bool
    action: int
    tier: str  # "free", "least penetration" or "clear" (no target sensed)


class VelocityObstacleAvoider:
    """Policy obs -> action: the VO choice above for the vessel of `env` (a `RiverEnv`)."""

    def __init__(self, env, horizon: float = VO_HORIZON_S, margin_radii: float = VO_MARGIN_RADII,
                 colregs: bool = True, land_stop: float = LAND_STOP, fallback_share: float = COLREG_FALLBACK_SHARE):
        for name, value in (("horizon", horizon), ("margin_radii", margin_radii), ("fallback_share", fallback_share)):
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise RivernavError(f"VelocityObstacleAvoider {name} must be a finite number >= 0, got {value!r}")
        self.env, self.horizon, self.colregs = env, float(horizon), bool(colregs)
        cfg = env.config
        self.radius = cfg.world.safe_radius_m * (1.0 + float(margin_radii))
        self.risk_distance = COLREG_RISK_RADII * cfg.world.safe_radius_m
        self.colreg_fallback = float(fallback_share) * cfg.world.safe_radius_m * float(margin_radii)  # m
        self.actions = ActionSet.for_env(env)
        self.shield = LandShield(self.actions, cfg.world.heading_step_rad, cfg.sensing.sensor_range_m, land_stop)
        self.last: VOAssessment | None = None

    def reset(self) -> None:
        """Nothing carries over between decisions; kept so every avoider resets alike."""
        self.last = None

    def assess(self, obs) -> VOAssessment:
        """The decision with its working (see `VOAssessment`)."""
        own = own_ship(self.env)
        positions, velocities = sensed_targets(self.env)
        acts = self.actions
        cand = own.ground_velocity(own.heading + acts.turn, acts.factor)  # (A, 2)
        desired = own.ground_velocity(route_course(obs, own.heading))
        deviation = np.hypot(*(cand - desired).T)
        land_safe = self.shield.safe(obs)
        if not len(positions):
            action = int(np.argmin(np.where(land_safe, deviation, np.inf)))
            return VOAssessment(cand, desired, np.zeros((len(acts), 0)), np.zeros(len(acts), bool), land_safe,
                                action, "clear")
        penetration, forbidden = self.cones(own, positions, velocities, cand)
        outside = (penetration <= 0).all(axis=1)
        free = outside & ~forbidden & land_safe
        if free.any():
            action = int(np.argmin(np.where(free, deviation, np.inf)))
            return VOAssessment(cand, desired, penetration, forbidden, land_safe, action, "free")
        score = penetration.max(axis=1) + self.colreg_fallback * forbidden + DEVIATION_TIEBREAK * deviation
        action = int(np.argmin(np.where(land_safe, score, np.inf)))
        return VOAssessment(cand, desired, penetration, forbidden, land_safe, action, "least penetration")

    def cones(self, own, positions, velocities, cand) -> tuple[np.ndarray, np.ndarray]:
        """((C, K) m each candidate velocity `cand` (C, 2) lies inside each target's truncated, inflated cone,
        0 outside; (C,) whether it is in the COLREG set): the velocity obstacles of the sensed targets."""
        rel_p = positions - own.position
        rel_v = cand[:, None, :] - velocities[None]
        distance, _ = closest_approach_within(rel_p, rel_v, self.horizon)
        penetration = np.maximum(self.radius - distance, 0.0)
        forbidden = self.colreg_set(own, positions, velocities, rel_p, rel_v, distance) if self.colregs else \
            np.zeros(len(cand), bool)
        return penetration, forbidden

    def colreg_set(self, own, positions, velocities, rel_p, rel_v, distance) -> np.ndarray:
        """(A,) bool: candidates in Kuwata's COLREG set (module docstring), for targets still closing.

        `rel_v` (A, K, 2) are the candidates' velocities minus the targets', `distance` (A, K) their closest
        approaches within the horizon; a candidate turns to port when its heading is left of own ship's."""
        kinds = encounter_kinds(own, positions, velocities)
        now = own.ground_velocity(own.heading)
        closing = np.einsum("kj,kj->k", rel_p, velocities - now) < 0
        cross = rel_p[None, :, 0] * rel_v[..., 1] - rel_p[None, :, 1] * rel_v[..., 0]  # (A, K): r x w
        give_way = np.isin(kinds, (HEAD_ON, GIVE_WAY)) & closing
        wrong_side = (cross > 0) & (distance < self.risk_distance) & give_way[None]
        held, _ = closest_approach_within(rel_p, (now - velocities)[None], self.horizon)  # course and speed held
        stand_on = np.isin(kinds, (STAND_ON,)) & closing & (held[0] < self.risk_distance)
        water = rel_v[:, 0] + velocities[0] - own.current  # (A, 2): each candidate through the water
        turn = wrap_angle(np.arctan2(water[:, 1], water[:, 0]) - own.heading)
        port_turn = (turn > PORT_TURN_RAD)[:, None] & stand_on[None]
        return (wrong_side | port_turn).any(axis=1)

    def __call__(self, obs) -> int:
        self.last = self.assess(obs)
        return self.last.action


class AvoiderNavigator(HybridNavigator):
    """A HybridNavigator whose policy (a classical avoider) is reset at each new episode."""

    def navigate(self, *args, **kw):
        self.policy.reset()
        return super().navigate(*args, **kw)


def velocity_obstacle_navigator(agent=None, env=None, config: NavigatorConfig | None = None,
                                planner_factory=None, **avoider) -> AvoiderNavigator:
    """The MEO-BIT* route with `VelocityObstacleAvoider` as the local policy (the hybrid's planning,
    replanning and episode contract; no DQN: `agent` is accepted and ignored, so every navigator factory
    is called alike). `avoider` keywords go to `VelocityObstacleAvoider` (horizon, margin_radii, ...)."""
    from rivernav.env import RiverEnv

    env = env or RiverEnv()
    return AvoiderNavigator(VelocityObstacleAvoider(env, **avoider), planner_factory, env, config)
