"""A rule-aware hybrid: the hybrid's fusion, with COLREG duties per vessel for give-way and stand-on.

`RuleAwareFusion` wraps the hybrid's `RouteFusion` (same DQN, same land and vessel shields). Each step it
reads every sensed vessel with its identity (`rivernav.colregs_runs.duties`: the env's tracks) and keeps a
`DutyBook`: a vessel's class (head-on, crossing give-way or stand-on, overtaking, being overtaken) is frozen
on the first step it is a risk of collision (holding course passes it within ENTRY_DISTANCE) and held until
it is past and clear. While a risk's class is not yet read (a young track), own ship holds its course. Then:

- give-way (head-on, crossing give-way, overtaking; Rules 8, 13-16): when holding course does not pass every
  sensed vessel at `risk_distance`, it commits to one manoeuvre: the smallest starboard alteration of at
  least MIN_ALTERATION_DEG (Rule 8(b): substantial, one manoeuvre) that clears every vessel without crossing
  ahead of a crossing one (Rules 14, 15) and has SEA_ROOM free of land, found by sailing each candidate
  forward (`manoeuvre_separations`); a port alteration only when every duty is an overtaking; with neither,
  holding course at a slower speed level that clears (Rule 8(e), when the env has speed levels), and last the
  land-free alteration that passes farthest (Rule 2(b)). It holds the course until the give-way duties are
  past and clear and the way back to the route clears (Rule 8(d)), at least MIN_HOLD_STEPS and at most
  MAX_HOLD_STEPS steps, and ends it early if land closes to LAND_CLEARANCE; no manoeuvre starts within
  GOAL_APPROACH of the goal;
- stand-on (crossing stand-on, being overtaken; Rule 17): keeps course and speed while the other closes to its
  CPA within STAND_ON_HORIZON and is beyond STAND_ON_RANGE, or holding on still passes it at EXTREMIS_PASS;
  nearer, the safe heading and speed away from it that pass farthest (17(b), never toward it: 17(c)); while
  passing, no turn toward it;
- otherwise the fusion's choice (q-margin, then the route).
The land and vessel shields keep the last word on every step: a committed course is steered toward with
the safe action nearest to it. `RuleAwareNavigator` does not replan while a manoeuvre is held.
"""

from __future__ import annotations

import numpy as np

from rivernav.colregs.cpa import cpa_tcpa
from rivernav.colregs.encounters import GIVE_WAY, HEAD_ON, OVERTAKEN, OVERTAKING, STAND_ON
from rivernav.colregs_runs.duties import (
    GIVE_WAY_CLASSES,
    SETTLED_TRACK_STEPS,
    STAND_ON_CLASSES,
    DutyBook,
    Targets,
    current_classes,
    env_targets,
    observation_targets,
)
from rivernav.colregs_runs.passing import manoeuvre_separations, time_within
from rivernav.env import ACTION_TURNS
from rivernav.env.observation import SLICES, TENTACLE_OFFSETS, decode, ray_ranges
from rivernav.hybrid import HybridNavigator, heading_changes

#: m. A pass closer than this counts as a risk to act on: 3 safe radii (the colregs module's RISK_DCPA_RADII).
RULE_RISK_DISTANCE = 150.0
#: s. How far ahead the rule looks: the hybrid's vessel shield horizon, three times over (180 s, 36 steps),
#: so a crossing target entering the 500 m sensor range is judged over its whole approach.
RULE_HORIZON = 180.0
#: s. The longest look ahead: a slow vessel we overtake closes at a fraction of our speed, so the
#: manoeuvre looks as far as the give-way targets' TCPA (plus HORIZON_MARGIN s), up to this.
RULE_MAX_HORIZON, HORIZON_MARGIN = 360.0, 30.0
#: deg. The smallest alteration the give-way manoeuvre makes: above the compliance check's "substantial"
#: (rivernav.colregs.SUBSTANTIAL_CHANGE_DEG, 30 deg, Rule 8(b)), so that the course over ground, which a
#: current turns less than the heading, still alters by that much (validation episodes on Achao).
MIN_ALTERATION_DEG = 45.0
#: deg. The largest: a turn of half a circle to starboard (a round turn's first half), or 90 deg to port.
MAX_STARBOARD_DEG, MAX_PORT_DEG = 180.0, 90.0
#: Steps a committed manoeuvre is held at least (30 s at the env's 5 s): long enough to be apparent.
MIN_HOLD_STEPS = 6
#: m. Land this near along a held manoeuvre's course ends it (the rays' range, 500 m, is the most it can be).
LAND_CLEARANCE = 150.0
#: m. Land this near along a candidate course rules it out: the sea room a manoeuvre needs, since it may be
#: held for MAX_HOLD_STEPS and a current sets the vessel off its heading. Our choice: twice LAND_CLEARANCE,
#: so that in a narrow reach (Rule 9) no large alteration is tried and the fusion's shields keep clear.
SEA_ROOM = 300.0
#: Steps a committed manoeuvre is held at most (180 s, the look-ahead RULE_HORIZON): a target not past and
#: clear by then has changed the situation, and the route's fusion and shields take it from there.
MAX_HOLD_STEPS = 36
#: m. Rule 17(a)(i): the stand-on vessel keeps course and speed while the give-way vessel is farther than
#: this; nearer, it may and then must act (17(a)(ii), (b)). Our choice: 2 x the risk distance, 20 s of a
#: head-on closing at 2 x 3 m/s before the give-way vessel's own risk distance.
STAND_ON_RANGE = 300.0
#: s. A stand-on vessel keeps course and speed while the other closes to its CPA within this. Our choice:
#: the longest look-ahead plus a margin, about a faster vessel's 1.5 m/s overtaking from the 500 m sensor range.
STAND_ON_HORIZON = 400.0
#: m. Rule 17(b): a stand-on vessel inside STAND_ON_RANGE still holds on while holding passes the give-way
#: vessel at this distance or more; nearer, collision can no longer be avoided by the give-way vessel alone
#: and it acts. Our choice: 2 safe radii, the independent protocol's safe passing distance.
EXTREMIS_PASS = 100.0
#: s. Rule 17(b) is about time as much as distance: a stand-on vessel inside STAND_ON_RANGE still holds on
#: while holding would bring the give-way vessel within EXTREMIS_PASS only after more than this (a vessel
#: overtaking at 1-2 m/s takes minutes to close from 300 m, and the tracker's range is good to some 20 m at
#: sigma 0.1, so acting on range alone turns before the true 300 m). Our choice: the vessel shield's horizon.
EXTREMIS_TIME = 60.0
#: m. ... but not nearer than this: within it a vessel closing however slowly is close enough to act on
#: (17(b)), so that a slow crossing vessel does not hold own ship up for minutes. Our choice: 3 safe radii,
#: the env's caution radius.
EXTREMIS_RANGE = 150.0
#: m. A vessel closing to pass within this, holding course, is a risk of collision and its class is frozen
#: (Rule 7(a): "if there is any doubt such risk shall be deemed to exist"): a margin over the risk distance,
#: so that a sensor's or an observer's slightly other estimate of the CPA still finds the duty taken up.
#: Our choice: 4 safe radii.
ENTRY_DISTANCE = 200.0
#: m. A vessel no longer closing and this far off is past and clear (Rule 13(d), 8(d)): its duty ends.
#: Our choice: the risk distance.
CLEAR_DISTANCE = 150.0
#: deg. While a head-on or crossing stand-on vessel is in sight, own ship's heading stays within this of its
#: course at first risk on the port side (Rules 14(a), 17(c): no alteration to port), short of the
#: compliance protocol's 5 deg so that a current's set or a shield's single step still reads as no port turn.
PORT_LIMIT_DEG = 4.0
#: deg. Acting in extremis (Rule 17(b)), the stand-on vessel turns at most this far to starboard of its
#: course at first risk. Our choice: a right angle and a half, away from the vessel but short of a round turn.
MAX_EXTREMIS_TURN_DEG = 135.0
#: steps. A stand-on vessel leaves her course and speed only once holding on has looked wrong (too close a
#: pass, Rule 17(a)(ii)/(b), or a third vessel or land ahead) on HOLD_DOUBT_STEPS steps in a row while the
#: shields still allow holding: one noisy estimate must not turn her off her course and back (Rule 7(b),
#: Rule 8(b) "a succession of small alterations ... should be avoided"). Once she acts in extremis she keeps
#: acting until the vessel she stood on for is no longer closing. Our choice: 10 s at the env's 5 s.
HOLD_DOUBT_STEPS = 2
#: s. While a vessel's class is not read yet (its track younger than SETTLED_TRACK_STEPS), own ship holds course
#: even if the vessel shield, reading that track's first raw samples, forbids it, as long as the young track
#: is at least YOUNG_TRACK_TCPA from its closest approach and holding passes every settled vessel as the
#: shield asks (Rule 7(c): no assumptions on scanty information; the settled track comes within 10 s). Our
#: choice: twice the settling time and the shield's 60 s horizon halved, so a real threat still leaves 20 s.
YOUNG_TRACK_TCPA = 30.0
#: m, s. A stand-on vessel beyond STAND_ON_RANGE keeps course and speed unless holding on brings any other
#: vessel within the safe radius (the env's 50 m) within the vessel shield's horizon (60 s): the hybrid's
#: shield, which looks at every vessel alike, would otherwise veto holding on for the give-way vessel itself.
HOLD_PASS, HOLD_HORIZON = 50.0, 60.0
#: m. Within this of the goal no new give-way manoeuvre starts and no stand-on hold: the last few steps are
#: the goal's, and the vessel shield still keeps every pass safe. Our choice: twice the risk distance.
GOAL_APPROACH = 300.0


class RuleAwareFusion:
    """`base` (a RouteFusion) with the COLREG duties above; `speed` m/s, `heading_step` rad, `dt` s.

    `targets(obs) -> Targets` gives the sensed vessels with their identities (`rivernav.colregs_runs.duties`):
    the env's tracks for a navigator on an env, the observation's three slots by default. `speed_levels`
    are the env's (`WorldConfig.speed_levels`); with more than one, the give-way and stand-on vessel may also
    slacken speed (Rule 8(e)), and actions carry the speed index as the env encodes them.
    """

    def __init__(self, base, speed: float, heading_step: float, sensor_range: float, velocity_scale: float,
                 risk_distance: float = RULE_RISK_DISTANCE, horizon: float = RULE_HORIZON, dt: float = 5.0,
                 targets=None, speed_levels=(1.0,)):
        self.base, self.speed = base, float(speed)
        self.turns = ACTION_TURNS * float(heading_step)  # rad, CCW positive: negative = starboard
        self.max_turn = float(np.abs(self.turns).max())
        self.hold = int(np.flatnonzero(ACTION_TURNS == 0)[0])  # the action that keeps the heading
        self.own_change = heading_changes(self.speed, float(heading_step))
        self.sensor_range, self.velocity_scale = float(sensor_range), float(velocity_scale)
        self.risk_distance, self.horizon, self.dt = float(risk_distance), float(horizon), float(dt)
        self.levels = np.asarray(speed_levels, dtype=float)
        self.targets_of = targets or (lambda obs: observation_targets(obs, self.sensor_range, self.velocity_scale,
                                                                      self.speed))
        step = float(heading_step)
        self.starboard = -np.arange(np.deg2rad(MIN_ALTERATION_DEG), np.deg2rad(MAX_STARBOARD_DEG) + 1e-9, step)
        self.port = np.arange(np.deg2rad(MIN_ALTERATION_DEG), np.deg2rad(MAX_PORT_DEG) + 1e-9, step)
        self.duties = DutyBook(ENTRY_DISTANCE, CLEAR_DISTANCE)
        self.course = None  # the committed manoeuvre's course (env heading, rad), None when following the route
        self.held = 0  # steps the manoeuvre has been held
        self.level = 0  # index into speed_levels: 0 = full speed
        self.step_horizon_s = self.horizon  # s, this step's: `horizon`, or longer for a slow give-way target
        self.last_rule = "none"  # which branch acted last: for tests and figures
        self.heading_now = 0.0  # rad, own heading this step (env frame)
        self.doubt = 0  # steps in a row holding on has looked wrong to a stand-on vessel (HOLD_DOUBT_STEPS)
        self.in_extremis = False  # the stand-on vessel has acted in extremis (Rule 17(b)) this encounter

    def reset(self) -> None:
        """Forget the duties and a committed manoeuvre (a new episode)."""
        self.course, self.held, self.level = None, 0, 0
        self.doubt, self.in_extremis = 0, False
        self.duties.reset()

    def safe_actions(self, obs) -> np.ndarray:
        """The base fusion's land- and vessel-safe actions."""
        safe = self.base.land_range(obs) >= self.base.land_stop
        if not safe.any():
            safe[:] = True
        if self.base.vessel is not None:
            safe = self.base.vessel.keep(obs, safe)
        return safe

    def choose(self, obs, allowed: np.ndarray) -> int:
        """The base fusion's rule on `allowed`: Q within the margin of the best, then closest to the route
        (the angle to the next waypoint's bearing the short way round, as `RouteFusion.route_errors`)."""
        q = np.asarray(self.base.q_values(obs), float)
        near_best = allowed & (q >= q[allowed].max() - self.base.margin)
        errors = self.base.follower.turn_errors(obs)
        errors = np.where(near_best, np.minimum(errors, 2.0 * np.pi - errors), np.inf)  # the short way round
        ties = np.flatnonzero(np.isclose(errors, errors.min()))
        return int(ties[np.argmax(q[ties])])

    # ----- the give-way manoeuvre ---------------------------------------------------------------
    def separations(self, targets, duty, changes, speed_share: float = 1.0,
                    horizon: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """((C,) closest approach to any sensed vessel in m, (C,) whether the pass breaks a give-way duty's
        geometry: crossing ahead of a crossing or an overtaken vessel (Rules 15, 13(d)) or passing a head-on
        one with her on own starboard side (Rule 14)) for each course change sailed at `speed_share` of full
        speed over `horizon` s (default: this step's `step_horizon_s`)."""
        changes = np.atleast_1d(np.asarray(changes, dtype=float))
        if not len(targets):
            return np.full(len(changes), np.inf), np.zeros(len(changes), dtype=bool)
        own = targets.own_velocity
        ground = targets.velocities + own  # each vessel's own velocity, body frame
        speed = self.full_ground_speed(own) * speed_share
        separation, crossed, port = manoeuvre_separations(targets.positions, ground - [speed, 0.0], speed,
                                                          changes, self.max_turn, self.dt,
                                                          self.step_horizon_s if horizon is None else horizon)
        keep_astern = np.array([k in (GIVE_WAY, OVERTAKING) for k in duty], dtype=bool)
        head_on = np.array([k == HEAD_ON for k in duty], dtype=bool)
        return separation.min(axis=1), ((crossed & keep_astern) | (~port & head_on)).any(axis=1)

    def full_ground_speed(self, own_velocity) -> float:
        """m/s over ground at full speed: the present ground speed over the present level's share (the service
        speed when stopped), so that a vessel already slowed judges each level from full speed, not twice slowed."""
        share = float(self.levels[self.level])
        return float(np.hypot(*own_velocity)) / share if share > 0 else self.speed

    def clears(self, targets, duty, changes, speed_share: float = 1.0) -> np.ndarray:
        """(C,) bool: whether each course change, sailed at `speed_share` of full speed, passes every sensed
        vessel at `risk_distance` or more within the look-ahead, without crossing ahead of a crossing vessel
        it gives way to (Rules 15, 13) nor leaving a head-on one to starboard (Rule 14)."""
        separation, breach = self.separations(targets, duty, changes, speed_share)
        return (separation >= self.risk_distance) & ~breach

    def land_free(self, obs, changes, clearance: float = SEA_ROOM) -> np.ndarray:
        """(C,) bool: no land within `clearance` m along each course change (the two bracketing tentacles)."""
        rays = ray_ranges(obs, self.sensor_range)
        gap = np.abs(np.angle(np.exp(1j * (np.asarray(changes)[:, None] - TENTACLE_OFFSETS[None]))))
        nearest = np.argsort(gap, axis=1)[:, :2]  # the two tentacles bracketing the course
        return rays[nearest].min(axis=1) >= min(clearance, self.sensor_range)

    def plan_manoeuvre(self, obs, targets, duty) -> tuple[float | None, int]:
        """(the give-way course change in rad, CCW positive, or None; the speed level index), in this order:

        1. the smallest starboard alteration that clears, then, when every give-way duty is an overtaking and
           no stand-on vessel is involved, the smallest port one (Rules 13-15, 17(c));
        2. holding course at the fastest slower speed level that clears (Rule 8(e)), when the env has levels;
        3. with neither, the land-free alteration (starboard first) that passes farthest from every vessel:
           Rule 2(b), departing from the rules to avoid immediate danger, rather than no action at all;
        (None, 0) when no alteration is free of land: the shields then keep clear.
        """
        port_allowed = all(k in ("", OVERTAKING) for k in duty)
        candidates = np.concatenate((self.starboard, self.port if port_allowed else self.port[:0]))
        free = self.land_free(obs, candidates)
        ok = self.clears(targets, duty, candidates) & free
        if ok.any():
            return float(candidates[np.flatnonzero(ok)[0]]), 0
        for index in range(1, len(self.levels)):
            if self.clears(targets, duty, [0.0], float(self.levels[index]))[0]:
                return 0.0, index
        everything = np.concatenate((self.starboard, self.port))
        free = self.land_free(obs, everything)
        if not free.any():
            return None, 0
        separation, _ = self.separations(targets, duty, everything)
        return float(everything[np.argmax(np.where(free, separation, -np.inf))]), 0

    def steer(self, heading: float, safe: np.ndarray) -> int:
        """The safe action whose turn lands closest to the committed course."""
        want = float(np.angle(np.exp(1j * (self.course - heading))))
        miss = np.abs(self.turns - np.clip(want, -self.max_turn, self.max_turn))
        return int(np.argmin(np.where(safe, miss, np.inf)))

    def keep_or_end_manoeuvre(self, obs, targets, duty, heading: float, give_way: np.ndarray) -> None:
        """Hold the committed course, or end it: past and clear (no give-way duty left and the way back to the
        route clears, Rule 8(d)) after MIN_HOLD_STEPS, held MAX_HOLD_STEPS, or no longer clear of traffic or land."""
        self.held += 1
        if self.held >= MAX_HOLD_STEPS or (self.held >= MIN_HOLD_STEPS and not give_way.any()
                                           and self.clears(targets, duty, [self.route_bearing(obs)])[0]):
            self.course, self.held = None, 0
            return
        change = np.angle(np.exp(1j * (self.course - heading)))
        if not (self.clears(targets, duty, [change]) & self.land_free(obs, [change], LAND_CLEARANCE))[0]:
            self.course, self.held = None, 0  # no longer clear of the traffic or the land: choose again

    def __call__(self, obs) -> int:
        targets = self.targets_of(obs)
        heading = decode(obs, self.sensor_range, self.velocity_scale).heading
        self.heading_now = heading
        duty = self.duties.update(targets, heading)
        shielded = self.safe_actions(obs)
        limits = self.encounter_limits(targets, heading)
        safe = shielded & limits if (shielded & limits).any() else shielded
        give_way = np.isin(duty, GIVE_WAY_CLASSES)
        _, tcpa = cpa_tcpa(np.zeros(2), np.zeros(2), targets.positions, targets.velocities)
        # A stand-on vessel holds on while the vessel it stood on for still closes to its CPA within
        # STAND_ON_HORIZON (Rule 17(a)); one that falls in beside us, closing over many minutes, frees us.
        held_on = np.isin(duty, STAND_ON_CLASSES)
        stand_on = held_on & (tcpa > 0) & (tcpa <= STAND_ON_HORIZON)
        longest = tcpa[give_way].max() + HORIZON_MARGIN if give_way.any() else 0.0
        self.step_horizon_s = float(np.clip(longest, self.horizon, max(self.horizon, RULE_MAX_HORIZON)))
        if not (give_way.any() or stand_on.any()):
            self.level = 0
        if not stand_on.any():
            self.doubt, self.in_extremis = 0, False
        if self.course is not None:
            self.keep_or_end_manoeuvre(obs, targets, duty, heading, give_way)
        if (self.course is None and give_way.any() and self.goal_distance(obs) >= GOAL_APPROACH
                and not self.clears(targets, duty, [0.0], float(self.levels[self.level]))[0]):
            change, self.level = self.plan_manoeuvre(obs, targets, duty)
            if change is not None:
                self.course, self.held = heading + change, 0
        if self.course is not None:
            return self.act("give-way: manoeuvre", self.steer(heading, safe))
        if give_way.any():  # no manoeuvre clears: of the safe headings, those that clear, else no port turn
            for options in (safe & self.clears(targets, duty, self.turns), safe & (self.turns <= 0)):
                if options.any():
                    return self.act("give-way: keep clear", self.choose(obs, options))
        if stand_on.any() and self.goal_distance(obs) >= GOAL_APPROACH:
            return self.stand_on(obs, targets, duty, stand_on, safe)
        overtaken = self.overtaken_far(targets)
        if overtaken.any() and self.goal_distance(obs) >= GOAL_APPROACH and \
                self.hold_is_safe(obs, targets, duty, overtaken):
            return self.act("stand-on: keep course and speed, being overtaken", self.hold)
        if held_on.any():  # passing: never turn toward a vessel we stood on for (Rule 17(c)) until it is clear
            options = safe & self.away_from(targets, duty, held_on)
            if options.any():
                return self.act("stand-on: passing, no turn toward it", self.choose(obs, options))
        if self.duties.pending.any() and (safe[self.hold] or self.hold_despite_young(obs, targets, duty, tcpa)):
            return self.act("risk: hold course until the class is read", self.hold)
        if not limits.all() and (shielded & limits).any():
            return self.act("fusion within the encounter's limits", self.choose(obs, safe))
        return self.act("fusion", self.base(obs))

    def encounter_limits(self, targets, heading: float) -> np.ndarray:
        """(5,) bool: the headings the encounters in sight allow, every remembered one: no heading more than
        PORT_LIMIT_DEG to port of the course at first risk of a head-on or crossing stand-on vessel still
        closing (Rules 14(a), 17(c)), unless it turns back toward that course; no course that crosses ahead
        of a crossing vessel own ship gave way to (Rule 15)."""
        kinds, reference = self.duties.remembered(targets)
        ok = np.ones(len(self.turns), dtype=bool)
        if not len(targets):
            return ok
        limit = np.deg2rad(PORT_LIMIT_DEG)
        _, tcpa = cpa_tcpa(np.zeros(2), np.zeros(2), targets.positions, targets.velocities)
        for k in np.flatnonzero(np.isin(kinds, (HEAD_ON, STAND_ON)) & (tcpa > 0)):  # until the closest approach
            port_now = float(np.angle(np.exp(1j * (heading - reference[k]))))
            port_after = np.angle(np.exp(1j * (heading + self.turns - reference[k])))
            ok &= (port_after <= limit) | (port_after <= port_now - 1e-9)
        crossing = np.isin(kinds, (GIVE_WAY,))
        if crossing.any():
            _, breach = self.separations(targets, np.where(crossing, kinds, ""), self.turns)
            ok &= ~breach
        return ok

    def overtaken_far(self, targets) -> np.ndarray:
        """(K,) bool: vessels remembered as overtaking own ship, still abaft the beam and beyond STAND_ON_RANGE:
        Rule 17(a)(i) holds while she comes up, however slowly she gains."""
        kinds, _ = self.duties.remembered(targets)
        distance = np.hypot(*targets.positions.T) if len(targets) else np.empty(0)
        return (kinds == OVERTAKEN) & (targets.positions[:, 0] < 0) & (distance > STAND_ON_RANGE) \
            if len(targets) else np.zeros(0, dtype=bool)

    def hold_is_safe(self, obs, targets, duty, stand_on: np.ndarray) -> bool:
        """Whether holding course and speed is clear of land (the land shield) and passes every vessel other
        than the `stand_on` ones, and those that would be stand-on if their class were read now (the other is
        the give-way vessel), at HOLD_PASS or more within HOLD_HORIZON."""
        if self.base.land_range(obs)[self.hold] < self.base.land_stop:
            return False
        others = ~stand_on & ~np.isin(current_classes(targets), STAND_ON_CLASSES)  # the give-way ones' duty
        if not others.any():
            return True
        subset = Targets(targets.ids[others], targets.positions[others], targets.velocities[others],
                         targets.age[others], targets.own_velocity)
        passes, _ = self.separations(subset, duty[others], [0.0], float(self.levels[self.level]), HOLD_HORIZON)
        return bool(passes[0] >= HOLD_PASS)

    def hold_despite_young(self, obs, targets, duty, tcpa: np.ndarray) -> bool:
        """Whether holding course is safe but for young tracks at least YOUNG_TRACK_TCPA from their closest
        approach: land allows it (the land shield) and it passes every other vessel at the vessel shield's stop
        distance within its horizon."""
        shield = self.base.vessel
        if shield is None or self.base.land_range(obs)[self.hold] < self.base.land_stop:
            return False
        others = ~((targets.age < SETTLED_TRACK_STEPS) & (tcpa >= YOUNG_TRACK_TCPA))
        subset = Targets(targets.ids[others], targets.positions[others], targets.velocities[others],
                         targets.age[others], targets.own_velocity)
        passes, _ = self.separations(subset, duty[others], [0.0], float(self.levels[self.level]), shield.horizon)
        return bool(passes[0] >= shield.stop)

    def stand_on(self, obs, targets, duty, stand_on: np.ndarray, safe: np.ndarray) -> int:
        """Rule 17: keep course and speed (17(a)(i)) while every stand-on vessel is beyond STAND_ON_RANGE, or
        beyond EXTREMIS_RANGE and more than EXTREMIS_TIME from coming within EXTREMIS_PASS, or holding on still
        passes it at EXTREMIS_PASS (a doubt must last HOLD_DOUBT_STEPS steps); else act, and keep acting, to
        best avoid collision (17(b)): of the safe headings that turn toward none of them (`away_from`, 17(c)),
        at each speed level, the one that passes farthest (holding course and speed first among equals)."""
        distance = np.hypot(*targets.positions[stand_on].T).min()
        closing = time_within(targets.positions[stand_on], targets.velocities[stand_on], EXTREMIS_PASS)
        share = float(self.levels[self.level])
        holding, _ = self.separations(targets, duty, [0.0], share)
        away = safe & self.away_from(targets, duty, stand_on) & self.within_round_turn(targets, self.heading_now)
        if distance > STAND_ON_RANGE or (distance > EXTREMIS_RANGE and closing.min() > EXTREMIS_TIME):
            if self.hold_is_safe(obs, targets, duty, stand_on):
                self.doubt = 0
                return self.act("stand-on: keep course and speed", self.hold)
            if self.doubting(safe):
                return self.act("stand-on: keep course and speed", self.hold)
            if away.any():  # land or a third vessel: the safe heading nearest the course, at the same speed
                return self.act("stand-on: nearest safe course", int(np.flatnonzero(away)[np.argmin(
                    np.abs(self.turns[away]))]))
        if not self.in_extremis and safe[self.hold] and holding[0] >= EXTREMIS_PASS:
            self.doubt = 0
            return self.act("stand-on: keep course and speed", self.hold)
        if not self.in_extremis and distance <= STAND_ON_RANGE and self.doubting(safe):
            return self.act("stand-on: keep course and speed", self.hold)
        self.in_extremis = distance <= STAND_ON_RANGE
        options = np.flatnonzero(away)
        if not len(options):
            return self.act("stand-on: shields", self.base(obs) % len(self.turns))
        best, best_level, best_pass = int(options[0]), self.level, -np.inf
        for level in [self.level, *(k for k in range(len(self.levels)) if k != self.level)]:
            passes, _ = self.separations(targets, duty, self.turns[options], float(self.levels[level]))
            k = int(np.argmax(passes))
            if passes[k] > best_pass + 1e-6:
                best, best_level, best_pass = int(options[k]), level, float(passes[k])
        self.level = best_level
        return self.act("stand-on: in extremis", best)

    def doubting(self, safe: np.ndarray) -> bool:
        """Whether a stand-on vessel that finds holding on wrong this step still holds (HOLD_DOUBT_STEPS): the
        shields allow holding and the doubt is younger than HOLD_DOUBT_STEPS steps; counts the doubt."""
        self.doubt += 1
        return bool(safe[self.hold]) and self.doubt < HOLD_DOUBT_STEPS

    def within_round_turn(self, targets, heading: float) -> np.ndarray:
        """(5,) bool: the headings no more than MAX_EXTREMIS_TURN_DEG to starboard of own course at the first
        risk of every remembered vessel: acting in extremis turns away, never round in a circle (a turn past
        180 deg to starboard reads as one to port, toward the vessel on the port side)."""
        _, reference = self.duties.remembered(targets)
        ok = np.ones(len(self.turns), dtype=bool)
        for ref in reference[np.isfinite(reference)]:
            ok &= np.angle(np.exp(1j * (heading + self.turns - ref))) >= -np.deg2rad(MAX_EXTREMIS_TURN_DEG)
        return ok

    def away_from(self, targets, duty, held_on: np.ndarray) -> np.ndarray:
        """(5,) bool: the headings that turn toward none of the `held_on` vessels: no port turn for a crossing
        vessel (on our port side, Rule 17(c)), no turn to the side an overtaking vessel is on."""
        ok = np.ones(len(self.turns), dtype=bool)
        for k in np.flatnonzero(held_on):
            side = 1.0 if duty[k] == STAND_ON else np.sign(targets.positions[k, 1])  # +1: port (left) side
            ok &= np.sign(self.turns) != side
        return ok

    def act(self, rule: str, heading_action: int) -> int:
        """The env's action for `heading_action` (0-4) at the current speed level, noting the rule that chose it."""
        self.last_rule = rule
        return int(heading_action) + len(self.turns) * self.level

    def goal_distance(self, obs) -> float:
        """Metres to the goal, read from the observation (whose goal vector is scaled by the sensor range and
        capped at length 1 beyond it, so any goal out of sensor range reads as the sensor range)."""
        return float(np.hypot(*np.asarray(obs, float)[SLICES["goal"]][:2])) * self.sensor_range

    def route_bearing(self, obs) -> float:
        """Bearing (rad, CCW from the bow) of the point the route's fusion steers for: the next waypoint,
        or the goal when none is left."""
        target = np.asarray(obs, float)[SLICES["waypoints"]][:2]
        if not target.any():
            target = np.asarray(obs, float)[SLICES["goal"]][:2]
        return float(np.arctan2(target[1], target[0]))


class RuleAwareNavigator(HybridNavigator):
    """The hybrid navigator whose policy, a `RuleAwareFusion`, forgets its manoeuvre at each new episode.

    It does not replan while a give-way manoeuvre is held: leaving the route is then the point (Rule 8),
    and a replan from each point of the manoeuvre would only pull the vessel back into the encounter. Once
    the manoeuvre ends, the hybrid's own triggers (off the route, route blocked) replan as ever.
    """

    def navigate(self, *args, **kw):
        self.policy.reset()
        return super().navigate(*args, **kw)

    def _needs_replan(self, info) -> bool:
        return getattr(self.policy, "course", None) is None and super()._needs_replan(info)


def rule_aware_navigator(agent, env=None, **kw):
    """The hybrid (HybridNavigator.from_agent) with `RuleAwareFusion` as its policy, reading the env's tracks."""
    nav = RuleAwareNavigator.from_agent(agent, env=env, **kw)
    env = nav.env
    nav.policy = RuleAwareFusion(nav.policy, env.speed, env.config.world.heading_step_rad,
                                 env.config.sensing.sensor_range_m,
                                 env.velocity_scale, dt=env.config.world.step_s, targets=lambda obs: env_targets(env),
                                 speed_levels=getattr(env.config, "speed_levels", (1.0,)))
    return nav
