"""Scenario-based MPC (SB-MPC) behind the MEO-BIT* route.

Follows Johansen, Perez and Cristofaro, "Ship collision avoidance and COLREGS compliance using simulation-based
control behavior selection with predictive hazard assessment", IEEE Trans. Intelligent Transportation Systems
17(12), 2016 (the T-ITS paper's authors; NTNU's later work, Tengesdal's probabilistic PSB-MPC among it, builds
on it, and the kit's issue 23 cites the line as Johansen, Fossen and Tengesdal): a fixed, finite set of behaviours
(course offsets from the nominal course, times speed factors), each simulated over a horizon against every
target predicted at constant velocity; the behaviour of least cost is applied until the next decision.

For scenario k (offset chi, speed factor P), over the predicted times t in (0, T]:

    H(k) = max_i max_t C_i^k R_i^k(t)  +  kappa max_i mu_i^k  +  f(P, chi)  +  g(P, chi)  +  land(k)

- collision risk R_i^k(t) = (1 / t^p) (d_safe / d_i^k(t))^q where the predicted distance d_i^k(t) is within
  d_safe, else 0 (the paper's distance- and time-weighted risk: nearer and sooner weighs more);
  its cost C_i^k = K_coll |v^k - v_i|^2 (the paper: grows with the relative speed, a collision's energy);
- mu_i^k = 1 when scenario k breaks Rule 14 or 15 with target i (head-on or crossing give-way, still
  closing): it passes the target within d_close with the target on own ship's starboard side (the wrong side;
  a crossing give-way vessel passing astern has it to port) or crosses ahead of its bow within d_close;
- f(P, chi) = k_P (1 - P) + k_chi chi^2 (deviation from the nominal speed and course);
- g(P, chi) = k_dP |P - P_last| + k_dchi (chi - chi_last)^2 with a dearer k_dchi toward port (the change
  penalty: hysteresis against switching behaviours; the paper's asymmetric weights favour starboard);
- land(k): K_land if the scenario's course has land within LAND_CLEARANCE on the tentacles (the paper leaves
  static hazards to a separate term; here the same tentacles as the hybrid's land shield).

The own-ship prediction turns toward the scenario's course at the env's fastest turn (two heading steps a
step) and then holds it, over ground (the current at the vessel added); the nominal course is the bearing of
the route's next waypoint. The decision is re-taken every DECISION_STEPS env steps (and at once when a new
target comes into sensor range); between decisions the chosen offset is held on the moving nominal course,
and each step the land-safe action nearest the commanded course is sailed (the hybrid's land shield).
Our sign convention: offsets counter-clockwise positive (port), the paper's clockwise (starboard).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.avoiders.common import (
    ActionSet,
    LandShield,
    encounter_kinds,
    land_range_along,
    own_ship,
    route_course,
    sensed_targets,
    steer_action,
)
from rivernav.avoiders.velocity_obstacle import LAND_STOP, AvoiderNavigator
from rivernav.colregs.encounters import GIVE_WAY, HEAD_ON
from rivernav.env.observation import wrap_angle
from rivernav.errors import RivernavError
from rivernav.hybrid import NavigatorConfig

#: deg. The course offsets: -90..+90 in 15 deg steps, the set of Johansen et al. 2016 (13 behaviours).
COURSE_OFFSETS_DEG = tuple(float(a) for a in range(-90, 91, 15))
#: Env steps between decisions (10 s at the env's 5 s). Our choice: the paper re-decides every few seconds;
#: two steps let a 30 deg turn take effect before it is judged again.
DECISION_STEPS = 2


@dataclass(frozen=True)
class SBMPCParams:
    """SB-MPC's weights and horizon. Exponents and deviation weights are the typical values of the paper's
    line of work (NTNU's colav-simulator: p 1, q 4, k_P 2.5, k_chi 1.5, k_dP 2, k_dchi 1.0 starboard / 1.4 port);
    the distances, K_coll, kappa and K_land are ours, chosen on the tuning episodes only
    (benchmarks/results/avoiders.md)."""

    horizon_s: float = 150.0  # s: a crossing target from sensor range to past its CPA (~120 s) and some
    d_safe_radii: float = 2.0  # d_safe = 2 safe radii (100 m): the risk grows from twice the collision distance
    d_close_radii: float = 4.0  # mu counts passes within 4 safe radii (200 m): a wider pass involves no risk
    p: float = 1.0  # time exponent of R
    q: float = 4.0  # distance exponent of R
    k_coll: float = 10.0  # (m/s)^-2 x s: C = k_coll |v_rel|^2
    kappa: float = 3.0  # COLREG violation cost
    k_p: float = 2.5  # speed deviation
    k_chi: float = 1.5  # per rad^2 of course offset
    k_dp: float = 2.0  # speed change
    k_dchi_starboard: float = 1.0  # per rad^2 of offset change toward starboard
    k_dchi_port: float = 1.4  # per rad^2 toward port
    k_land: float = 50.0  # a course into land within LAND_CLEARANCE: above any other term's usual size
    land_clearance: float = 150.0  # m along the scenario's course (RuleAwareFusion's LAND_CLEARANCE)
    min_distance: float = 1.0  # m: distances are floored here so R stays finite on a predicted collision

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)
                    and value >= 0):
                raise RivernavError(f"SBMPCParams.{name} must be a finite number >= 0, got {value!r}")
        if self.horizon_s <= 0 or self.min_distance <= 0:
            raise RivernavError("SBMPCParams.horizon_s and min_distance must be > 0")


@dataclass(frozen=True)
class ScenarioCosts:
    """Every scenario's cost terms (S,) at one decision: for tests, figures and the choice."""

    offsets: np.ndarray  # rad, CCW positive
    factors: np.ndarray  # speed factors
    collision: np.ndarray
    colregs: np.ndarray
    deviation: np.ndarray
    change: np.ndarray
    land: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.collision + self.colregs + self.deviation + self.change + self.land

    @property
    def best(self) -> int:
        """The least-cost scenario (ties: the first, the starboard-most offset)."""
        return int(np.argmin(self.total))


def predict_own(own, courses: np.ndarray, factors: np.ndarray, max_turn: float, dt: float, n: int) -> tuple:
    """(positions (S, n+1, 2) m, headings (S, n) rad, velocities (S, n, 2) m/s) of own ship sailing each
    scenario: turning toward its course at `max_turn` rad a step, then holding it, at its speed factor."""
    need = wrap_angle(np.asarray(courses, float) - own.heading)
    steps = np.arange(1, n + 1)
    headings = own.heading + np.sign(need)[:, None] * np.minimum(np.abs(need)[:, None], steps[None] * max_turn)
    velocities = own.ground_velocity(headings, np.asarray(factors, float)[:, None])
    positions = np.concatenate((np.broadcast_to(own.position, (len(need), 1, 2)),
                                own.position + np.cumsum(velocities * dt, axis=1)), axis=1)
    return positions, headings, velocities


def segment_distances(rel: np.ndarray) -> np.ndarray:
    """(S, n, K) m: the least |rel| along each step, `rel` (S, n+1, K, 2) moving linearly within a step."""
    a, b = rel[:, :-1], rel[:, 1:]
    d = b - a
    dd = np.einsum("snkj,snkj->snk", d, d)
    t = np.clip(-np.einsum("snkj,snkj->snk", a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    gap = a + d * t[..., None]
    return np.hypot(gap[..., 0], gap[..., 1])


def colreg_violations(rel, headings, target_velocities, duty, d_close) -> np.ndarray:
    """(S, K) bool: scenario passes a duty target within d_close with it to starboard, or crosses ahead of its
    bow within d_close. `rel` (S, n+1, K, 2) target minus own; `headings` (S, n) own headings."""
    dist = np.hypot(rel[..., 0], rel[..., 1])  # (S, n+1, K)
    at = dist[:, 1:].argmin(axis=1) + 1  # (S, K) the step of the closest approach
    s_idx, k_idx = np.meshgrid(np.arange(rel.shape[0]), np.arange(rel.shape[2]), indexing="ij")
    r = rel[s_idx, at, k_idx]  # (S, K, 2)
    h = headings[s_idx, at - 1]
    to_starboard = (np.cos(h) * r[..., 1] - np.sin(h) * r[..., 0]) < 0  # bow x r < 0: right of the bow
    wrong_side = to_starboard & (dist[s_idx, at, k_idx] < d_close)
    course = target_velocities / np.maximum(np.hypot(*target_velocities.T), 1e-9)[:, None]  # (K, 2)
    own_seen = -rel  # own ship from each target
    side = np.sign(course[None, None, :, 0] * own_seen[..., 1] - course[None, None, :, 1] * own_seen[..., 0])
    ahead = np.einsum("kj,snkj->snk", course, own_seen) > 0
    near = dist < d_close
    flips = (side[:, 1:] * side[:, :-1] < 0) & ahead[:, 1:] & ahead[:, :-1] & (near[:, 1:] | near[:, :-1])
    return (wrong_side | flips.any(axis=1)) & duty[None]


class SBMPCAvoider:
    """Policy obs -> action: SB-MPC (module docstring) for the vessel of `env` (a `RiverEnv`)."""

    def __init__(self, env, params: SBMPCParams | None = None, offsets_deg=COURSE_OFFSETS_DEG,
                 decision_steps: int = DECISION_STEPS, land_stop: float = LAND_STOP):
        if not (isinstance(decision_steps, int) and decision_steps >= 1):
            raise RivernavError(f"decision_steps must be a whole number >= 1, got {decision_steps!r}")
        self.env, self.params, self.decision_steps = env, params or SBMPCParams(), decision_steps
        cfg = env.config
        self.actions = ActionSet.for_env(env)
        self.shield = LandShield(self.actions, cfg.world.heading_step_rad, cfg.sensing.sensor_range_m, land_stop)
        chi = np.deg2rad(np.asarray(offsets_deg, float))
        self.offsets = np.tile(chi, len(self.actions.levels))
        self.factors = np.repeat(self.actions.levels, len(chi))
        self.dt, self.max_turn = float(cfg.world.step_s), float(np.abs(self.actions.turns).max())
        self.reset()

    def reset(self) -> None:
        """A new episode: nominal behaviour, a decision at the first step."""
        self.offset, self.factor = 0.0, 1.0
        self.since, self.seen, self.last = self.decision_steps, 0, None

    def scenario_costs(self, obs, own, positions, velocities, nominal: float) -> ScenarioCosts:
        """Each scenario's cost terms for own ship `own` against the targets (world frame)."""
        pr, safe = self.params, self.env.config.world.safe_radius_m
        offsets, factors = self.offsets, self.factors
        f = pr.k_p * (1.0 - factors) + pr.k_chi * offsets**2
        d_chi = offsets - self.offset
        g = pr.k_dp * np.abs(factors - self.factor) + np.where(d_chi < 0, pr.k_dchi_starboard,
                                                                 pr.k_dchi_port) * d_chi**2
        courses = nominal + offsets
        land_free = land_range_along(obs, self.env.config.sensing.sensor_range_m,
                                     wrap_angle(courses - own.heading)) >= \
            min(pr.land_clearance, self.env.config.sensing.sensor_range_m)
        land = np.where(land_free, 0.0, pr.k_land)
        zeros = np.zeros(len(offsets))
        if not len(positions):
            return ScenarioCosts(offsets, factors, zeros, zeros, f, g, land)
        n = max(int(np.ceil(pr.horizon_s / self.dt)), 1)
        own_p, headings, own_v = predict_own(own, courses, factors, self.max_turn, self.dt, n)
        times = np.arange(n + 1) * self.dt
        targets = positions[None] + times[:, None, None] * velocities[None]  # (n+1, K, 2)
        rel = targets[None] - own_p[:, :, None, :]  # (S, n+1, K, 2)
        d = np.maximum(segment_distances(rel), pr.min_distance)  # (S, n, K)
        d_safe = pr.d_safe_radii * safe
        risk = np.where(d <= d_safe, (d_safe / d) ** pr.q, 0.0) / times[None, 1:, None] ** pr.p
        rel_speed2 = np.einsum("snkj,snkj->snk", own_v[:, :, None] - velocities[None, None],
                               own_v[:, :, None] - velocities[None, None])
        collision = (pr.k_coll * rel_speed2 * risk).max(axis=(1, 2))
        kinds = encounter_kinds(own, positions, velocities)
        closing = np.einsum("kj,kj->k", positions - own.position, velocities - own.ground_velocity(own.heading)) < 0
        duty = np.isin(kinds, (HEAD_ON, GIVE_WAY)) & closing
        mu = colreg_violations(rel, headings, velocities, duty, pr.d_close_radii * safe).any(axis=1)
        return ScenarioCosts(offsets, factors, collision, pr.kappa * mu, f, g, land)

    def decide(self, obs) -> ScenarioCosts:
        """Take a decision now: the least-cost scenario becomes the held offset and speed factor."""
        own = own_ship(self.env)
        positions, velocities = sensed_targets(self.env)
        costs = self.scenario_costs(obs, own, positions, velocities, route_course(obs, own.heading))
        best = costs.best
        self.offset, self.factor = float(costs.offsets[best]), float(costs.factors[best])
        self.since, self.seen, self.last = 0, len(positions), costs
        return costs

    def __call__(self, obs) -> int:
        count = len(sensed_targets(self.env)[0])
        if self.since >= self.decision_steps or count > self.seen:
            self.decide(obs)
        self.since += 1
        self.seen = count
        heading = float(self.env.heading)
        course = route_course(obs, heading) + self.offset
        return steer_action(self.actions, heading, course, self.factor, self.shield.safe(obs))


def sbmpc_navigator(agent=None, env=None, config: NavigatorConfig | None = None, planner_factory=None,
                    **avoider) -> AvoiderNavigator:
    """The MEO-BIT* route with `SBMPCAvoider` as the local policy (the hybrid's planning, replanning and
    episode contract; no DQN: `agent` is accepted and ignored, so every navigator factory is called alike).
    `avoider` keywords go to `SBMPCAvoider` (params, offsets_deg, decision_steps, land_stop)."""
    from rivernav.env import RiverEnv

    env = env or RiverEnv()
    return AvoiderNavigator(SBMPCAvoider(env, **avoider), planner_factory, env, config)
