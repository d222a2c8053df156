"""Who owes whom what: the rule-aware navigator's per-vessel COLREG duties, frozen when a risk first appears.

The rules attach a vessel's duty to the situation as it was when the risk of collision arose (Rule 7,
and Rule 13(d): "any subsequent alteration of the bearing ... shall not make the overtaking vessel a
crossing vessel"). So each vessel's class (`rivernav.colregs.classify`, from the relative bearing and the
vessel's own course) is read once, on the first step it is a risk of collision, and then held until it
is past and clear, however the geometry turns during own ship's manoeuvre or under a noisy sensor.

A vessel is a risk of collision when it is closing (TCPA > 0) and holding the present course would pass
it within `risk_distance` m: the same entry test as a compliance protocol's (DCPA under a few safe radii,
inside sensor range). It is past and clear when it is no longer closing and at least `clear_distance` m
off, or out of sensor range.

Targets are seen in the body frame (own ship at the origin, bow along +x, left +y, as the observation
gives them): positions (K, 2) m and velocities relative to own ship's (K, 2) m/s, with one identity per
vessel (`ids`): the tracker's vessel index when the env has one, the observation slot otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.colregs.cpa import cpa_tcpa
from rivernav.colregs.encounters import GIVE_WAY, HEAD_ON, OVERTAKEN, OVERTAKING, STAND_ON, classify, relative_bearing
from rivernav.env.observation import observed_obstacles

#: The classes in which own ship keeps out of the way (Rules 13-15), and those in which it stands on (17).
GIVE_WAY_CLASSES = (HEAD_ON, GIVE_WAY, OVERTAKING)
STAND_ON_CLASSES = (STAND_ON, OVERTAKEN)
#: Steps a track must have lasted before its class is frozen: a track's first estimate is one raw noisy
#: sample (rivernav.env.tracking), its third has been filtered twice. Our choice: 15 s at the env's 5 s.
SETTLED_TRACK_STEPS = 3
#: deg, steps. A vessel whose course over ground has swung by more than UNSTEADY_DEG within the last
#: UNSTEADY_STEPS steps (60 s at the env's 5 s) holds no COLREG class: her intentions cannot be read from her
#: course (Rule 7(b), (c): no assumptions on scanty information), so own ship keeps clear of her by the
#: shields alone, as the hybrid does, and a duty already taken up toward her ends. Our choice: a vessel giving
#: way alters 30-40 deg, a manoeuvring one up to 30 deg; traffic that re-draws its heading at random swings
#: more than 60 deg two times in three.
UNSTEADY_DEG, UNSTEADY_STEPS = 60.0, 12
#: m/s. A vessel slower than this has no course to read steadiness from (a sensor's noise swings it).
STEADY_SPEED = 0.5
#: steps. A duty ends only once its end (past and clear, or an unsteady course) has been seen on
#: RELEASE_STEPS steps in a row: one noisy estimate of a closing vessel can read as opening, or her course as
#: swinging, and own ship would then leave her course for a step and take it up again (Rule 7(b): systematic
#: observation, not a single sample). Our choice: 15 s at the env's 5 s, the tracker's settling time.
RELEASE_STEPS = 3
#: m. How far astern an overtaken vessel must be before the overtaking duty ends (Rule 13(d)). Our choice:
#: 5 safe radii, beyond the 4 a compliance protocol asks before own ship may cross her bow.
OVERTAKE_CLEAR = 250.0


@dataclass(frozen=True)
class Targets:
    """The vessels own ship senses this step, in the body frame (see the module docstring)."""

    ids: np.ndarray  # (K,) int
    positions: np.ndarray  # (K, 2) m
    velocities: np.ndarray  # (K, 2) m/s, the vessel's minus own ship's
    age: np.ndarray  # (K,) int, steps each has been tracked
    own_velocity: np.ndarray  # (2,) m/s, own ship's velocity over ground in the body frame

    def __len__(self) -> int:
        return len(self.ids)


def observation_targets(obs, sensor_range: float, velocity_scale: float, own_speed: float) -> Targets:
    """The three observed vessels of `obs`, identified by their slot (nearest first), own ship sailing
    `own_speed` m/s along its bow: for policies without an env."""
    positions, velocities = observed_obstacles(obs, sensor_range, velocity_scale)
    n = len(positions)
    own = np.array([float(own_speed), 0.0])
    return Targets(np.arange(n), positions, velocities, np.full(n, SETTLED_TRACK_STEPS), own)


def env_targets(env) -> Targets:
    """Every vessel `env` tracks this step (identity, position and velocity), in own ship's body frame: those
    sensed, and those whose track coasts through a missed detection, so that a duty toward a vessel near the
    range limit holds through the steps its noisy sample falls outside the range."""
    tracks = env.tracks(coasting=True)
    c, s = np.cos(env.heading), np.sin(env.heading)
    to_body = np.array([[c, s], [-s, c]])  # world -> (forward, left)
    positions = (tracks.positions - env.position) @ to_body.T
    velocities = (tracks.velocities - env.ground_velocity) @ to_body.T
    own = to_body @ env.ground_velocity
    return Targets(np.asarray(tracks.vessel, int), positions, velocities, np.asarray(tracks.age, int), own)


def ground_courses(targets: Targets) -> np.ndarray:
    """(K,) rad, body frame: each vessel's course over ground."""
    ground = targets.velocities + targets.own_velocity
    return np.arctan2(ground[:, 1], ground[:, 0])


def current_classes(targets: Targets) -> np.ndarray:
    """(K,) own ship's class with each vessel now, from bearing and aspect in the body frame."""
    if not len(targets):
        return np.array([], dtype=object)
    bearing = relative_bearing(np.zeros(2), 0.0, targets.positions)
    aspect = relative_bearing(targets.positions, ground_courses(targets), np.zeros((len(targets), 2)))
    return np.atleast_1d(classify(bearing, aspect)).astype(object)


class DutyBook:
    """Each vessel's frozen class while it is an encounter: `update` once per step, then read `duties`.

    Besides the duties in force (`frozen`), the book remembers every class it froze, with own ship's heading
    at that moment, for as long as the vessel stays in sensor range (`memory`): the encounter is one until
    the vessel is out of sight, so a vessel that closes again after its duty ended (own ship returning to
    its route) takes up the class it had, never a new one read from the manoeuvre's geometry, and the
    manoeuvre's geometric limits (no port turn past the course at first risk, no crossing ahead of her)
    still hold while she is in sight."""

    def __init__(self, risk_distance: float, clear_distance: float):
        self.risk_distance, self.clear_distance = float(risk_distance), float(clear_distance)
        self.frozen: dict[int, str] = {}
        self.memory: dict[int, tuple[str, float]] = {}  # vessel -> (class, own heading in rad when frozen)
        self.suspect: set[int] = set()  # vessels seen on a risk of collision while their track was young
        self.courses: dict[int, list[float]] = {}  # vessel -> its last UNSTEADY_STEPS courses over ground, rad
        self.ending: dict[int, int] = {}  # vessel -> steps in a row its frozen duty has looked ended
        self.pending = np.zeros(0, dtype=bool)
        self.at_risk = np.zeros(0, dtype=bool)  # this step's vessels still on a risk of collision

    def reset(self) -> None:
        self.frozen, self.memory, self.suspect, self.pending = {}, {}, set(), np.zeros(0, dtype=bool)
        self.courses, self.ending = {}, {}

    def unsteady(self, targets: Targets, heading: float) -> np.ndarray:
        """(K,) bool: each vessel's course over ground (world frame: body course + own `heading`) has swung by
        more than UNSTEADY_DEG over the last UNSTEADY_STEPS steps of its settled track; records this step's."""
        world = ground_courses(targets) + float(heading)
        moving = np.hypot(*(targets.velocities + targets.own_velocity).T) >= STEADY_SPEED if len(targets) else []
        seen = [int(i) for i in targets.ids]
        self.courses = {i: c for i, c in self.courses.items() if i in seen}
        swung = np.zeros(len(seen), dtype=bool)
        for k, vessel in enumerate(seen):
            history = self.courses.setdefault(vessel, [])
            if targets.age[k] < SETTLED_TRACK_STEPS:  # a young track's course is its first raw samples' noise
                continue
            history.append(float(world[k]))
            del history[:-UNSTEADY_STEPS]
            gap = np.abs(np.angle(np.exp(1j * (np.asarray(history) - world[k]))))
            swung[k] = moving[k] and gap.max() > np.deg2rad(UNSTEADY_DEG)
        return swung

    def remembered(self, targets: Targets) -> tuple[np.ndarray, np.ndarray]:
        """((K,) the class each sensed vessel was ever frozen to this encounter ("" for none), (K,) own heading
        in rad when it was, NaN for none)."""
        found = [self.memory.get(int(i), ("", np.nan)) for i in targets.ids]
        return (np.array([k for k, _ in found], dtype=object), np.array([h for _, h in found], dtype=float))

    def update(self, targets: Targets, heading: float = 0.0) -> np.ndarray:
        """(K,) the class each sensed vessel is held to this step ("" for none): frozen at its first risk of
        collision once its track has settled (or as remembered, if it was frozen before), released once it
        is past and clear (or no longer sensed). `heading`: own ship's, rad, remembered with a new class."""
        dcpa, tcpa = cpa_tcpa(np.zeros(2), np.zeros(2), targets.positions, targets.velocities)
        distance = np.hypot(*targets.positions.T) if len(targets) else np.empty(0)
        settled = targets.age >= SETTLED_TRACK_STEPS
        swung = self.unsteady(targets, heading)
        risk = (tcpa > 0) & (dcpa < self.risk_distance) & ~swung
        ids = [int(i) for i in targets.ids]
        sensed = set(ids)
        # Rule 7(a): a risk seen once is deemed to exist; a vessel on a risk while its track was young has its
        # class read as soon as the track settles, even if the settled estimate puts the pass a little wider.
        suspected = np.array([i in self.suspect for i in ids], dtype=bool)
        self.pending = (risk | (suspected & (tcpa > 0))) & ~settled  # not read yet: own ship does not act on a guess
        self.suspect = {i for i, young in zip(ids, self.pending) if young} | (self.suspect & sensed)
        suspected = np.array([i in self.suspect for i in ids], dtype=bool)
        risk = (risk | (suspected & (tcpa > 0))) & settled
        past = (tcpa <= 0) & (distance >= self.clear_distance)
        # Rule 13(d): an overtaking vessel keeps out of the way until finally past and clear: OVERTAKE_CLEAR m
        # ahead of the overtaken one along her course, so that turning back never crosses close ahead of her.
        course = ground_courses(targets)
        ahead_of_her = -(targets.positions[:, 0] * np.cos(course) + targets.positions[:, 1] * np.sin(course))
        abaft = ahead_of_her >= OVERTAKE_CLEAR
        now = current_classes(targets)
        self.frozen = {i: kind for i, kind in self.frozen.items() if i in sensed}
        self.memory = {i: kept for i, kept in self.memory.items() if i in sensed}
        self.ending = {i: n for i, n in self.ending.items() if i in self.frozen}
        self.suspect -= {i for i, s in zip(ids, swung) if s}
        for vessel in {i for i, s in zip(ids, swung) if s} - set(self.frozen):
            self.memory.pop(vessel, None)  # no duty toward her, and her intentions cannot be read
        for k, vessel in enumerate(ids):
            if vessel in self.frozen:
                ended = swung[k] or (past[k] and (self.frozen[vessel] != OVERTAKING or abaft[k]))
                self.ending[vessel] = self.ending.get(vessel, 0) + 1 if ended else 0
                if self.ending[vessel] >= RELEASE_STEPS:
                    del self.frozen[vessel], self.ending[vessel]
                    if swung[k]:  # her intentions cannot be read: the encounter is over, not merely paused
                        self.memory.pop(vessel, None)
            elif risk[k] and vessel in self.memory:
                self.frozen[vessel] = self.memory[vessel][0]
            elif risk[k] and now[k] in GIVE_WAY_CLASSES + STAND_ON_CLASSES:
                self.frozen[vessel] = now[k]
                self.memory[vessel] = (now[k], float(heading))
            if vessel in self.frozen:
                self.suspect.discard(vessel)
        self.at_risk = (tcpa > 0) & (dcpa < self.risk_distance)
        return np.array([self.frozen.get(int(i), "") for i in targets.ids], dtype=object)
