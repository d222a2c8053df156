"""Per-encounter COLREG compliance of a recorded track (Rules 8, 13-17) and the fairway side (Rule 9).

An encounter with one target starts at the first step at which the target is within
`detection_range` (what own ship can sense) on a collision risk: DCPA under `risk_dcpa` and TCPA > 0.
It is classified there (`rivernav.colregs.encounters.classify`) and lasts while the target stays within
detection range (one encounter per stay); its CPA is the closest approach actually reached in it. Own
ship's manoeuvres count for it until it has passed: the CPA, or earlier the first step at which the
predicted CPA lies behind (TCPA = 0); the passing side is read there.
Own ship's course over ground on the step into the start is the course it "held"; each later step's
course change from it is measured in degrees, positive to starboard (clockwise). A change of at
least ACTION_MIN_DEG is an action. The checks, by own ship's class (each a named constant below, with its source):

- every class: a safe pass, minimum separation >= the safe radius (Rule 8(d));
- crossing give-way and overtaking, the give-way vessel (Rules 8, 13, 15, 16): it acted, early
  (TCPA >= EARLY_TCPA_S when it first altered) and substantially (largest alteration >=
  SUBSTANTIAL_CHANGE_DEG); crossing give-way also did not cross ahead of the target (Rule 15: own
  ship did not cross the target's course line in front of its bow);
- head-on (Rule 14): altered to starboard (at least ACTION_MIN_DEG), never to port, and passed
  port to port (the target on own ship's port side at the closest approach);
- crossing stand-on (Rule 17): held course, or acted without turning to port (Rule 17(c): the
  give-way vessel is on its port side);
- being overtaken (Rule 17): held course, or acted without turning toward the overtaking vessel.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np
import pandas as pd

from rivernav.colregs.cpa import cpa_tcpa
from rivernav.colregs.encounters import (
    GIVE_WAY,
    HEAD_ON,
    NONE,
    OVERTAKEN,
    OVERTAKING,
    STAND_ON,
    classify,
    relative_bearing,
    wrap_degrees,
)
from rivernav.errors import RivernavError

#: deg. A course change this large counts as an action. Our choice: the env turns in 15 deg steps
#: (WorldConfig.heading_step_rad), so one action shows; drift of the course over ground stays well below it.
ACTION_MIN_DEG = 10.0
#: deg. Rule 8(b): an alteration "large enough to be readily apparent to another vessel observing
#: visually or by radar"; "a succession of small alterations ... should be avoided". The rule gives no
#: number; 30 deg is the figure most used for "substantial" in COLREG-compliance evaluations (our
#: reading; published thresholds run from about 20 to 35 deg): two of the env's 15 deg actions.
SUBSTANTIAL_CHANGE_DEG = 30.0
#: s. Rules 8(a) and 16: "early". No number in the rules; at sea, guides speak of acting well before
#: the vessels are within a few miles. Our choice at the kit's scale: at least 60 s (12 env steps)
#: before the CPA, i.e. 360 m apart in a head-on at 3 m/s each, against the 500 m sensor range.
EARLY_TCPA_S = 60.0
#: Safe radii. DCPA under this many safe radii is a risk of collision (Rule 7). Our choice: 3 (150 m),
#: twice the hybrid's vessel shield (1.5 radii), so the shield's own detours are still encounters.
RISK_DCPA_RADII = 3.0
#: Rule 9(a): keep "as near to the outer limit of the channel or fairway which lies on her starboard
#: side as is safe and practicable". Our reading for a track: this share of its steps on the
#: starboard half of the fairway (relative to the direction of travel) is compliant.
FAIRWAY_STARBOARD_SHARE = 0.8


@dataclass
class EncounterAssessment:
    """One encounter of own ship with one target, and the checks that apply to its class."""

    target: int
    kind: str
    start_step: int
    cpa_step: int
    range_at_start: float  # m
    dcpa_at_start: float  # m, predicted at the start from both velocities
    tcpa_at_start: float  # s
    min_distance: float  # m, reached
    first_action_step: int | None
    tcpa_at_action: float | None  # s, predicted when own ship first altered course
    max_starboard_deg: float  # largest alteration to starboard (>= 0)
    max_port_deg: float  # largest alteration to port (>= 0)
    crossed_ahead: bool  # own ship crossed the target's course line ahead of its bow
    passing_side: str  # where the target was when it passed: "port" or "starboard"
    checks: dict = field(default_factory=dict)

    @property
    def compliant(self) -> bool:
        return all(self.checks.values())

    def row(self) -> dict:
        out = {k: v for k, v in asdict(self).items() if k != "checks"}
        out.update({f"check_{k}": v for k, v in self.checks.items()})
        out["compliant"] = self.compliant
        return out


class Pair(NamedTuple):
    """Own ship and one target over a recorded episode, per track point: what an encounter's assessment reads."""

    own: np.ndarray  # (T+1, 2) own positions
    own_course: np.ndarray  # (T+1,) own course over ground (env radians)
    target: np.ndarray  # (T+1, 2) the target's positions
    target_v: np.ndarray  # (T+1, 2) the target's velocities
    distance: np.ndarray  # (T+1,) m between them
    dcpa: np.ndarray  # (T+1,) m, predicted from both velocities
    tcpa: np.ndarray  # (T+1,) s
    held_before: float | None  # own heading before its first step, when known (`assess_track`'s initial_heading)


def courses(track: np.ndarray) -> np.ndarray:
    """Course over ground per step (env radians), from a (T+1, 2) track: step t sails track[t] -> track[t+1].

    A step without motion keeps the previous course (the first such steps take the first real course).
    """
    d = np.diff(np.asarray(track, dtype=float), axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    moving = np.hypot(d[:, 0], d[:, 1]) > 1e-9
    if not moving.any():
        return np.zeros(len(d))
    index = np.maximum.accumulate(np.where(moving, np.arange(len(d)), -1))
    index[index < 0] = np.flatnonzero(moving)[0]
    return heading[index]


def _velocities(track: np.ndarray, dt: float) -> np.ndarray:
    """Per-point velocity (T+1, ..., 2): the step that arrived at each point, the course being held there
    (the first point takes the first step's)."""
    v = np.diff(track, axis=0) / dt
    return np.concatenate((v[:1], v), axis=0)


def assess_track(own_track, target_tracks, dt: float, safe_radius: float, detection_range: float = 500.0,
                 risk_dcpa: float | None = None, kinds: dict | None = None,
                 initial_heading: float | None = None) -> list[EncounterAssessment]:
    """Every encounter in a recorded episode: own track (T+1, 2), targets (T+1, K, 2), step `dt` s.

    Velocities are the tracks' finite differences (what a radar plot gives): at each point, the step
    that arrived there. `risk_dcpa` defaults to RISK_DCPA_RADII safe radii (inf: every target in range
    that is still closing is an encounter). `kinds` (target index -> class) fixes a target's class instead
    of classifying it at the encounter's start: a designed encounter (the Imazu set) is then the same
    encounter for every navigator, however it was sailing when the target came into range.
    `initial_heading` (env radians): own ship's heading before its first step, when known (a designed
    encounter's own course). An encounter under way from the first point then holds that course, and own
    ship's first step counts as an alteration from it; without it, the first step's course is the course held.
    """
    own = np.asarray(own_track, dtype=float)
    targets = np.asarray(target_tracks, dtype=float)
    if targets.ndim == 2:
        targets = targets[:, None, :]
    if own.ndim != 2 or own.shape[1] != 2 or targets.shape[0] != own.shape[0] or targets.shape[-1] != 2:
        raise RivernavError(f"own track must be (T+1, 2) and target tracks (T+1, K, 2) over the same steps; "
                            f"got {own.shape} and {targets.shape}")
    if len(own) < 2 or dt <= 0 or safe_radius <= 0:
        raise RivernavError("need at least two track points, dt > 0 and safe_radius > 0")
    risk_dcpa = RISK_DCPA_RADII * safe_radius if risk_dcpa is None else float(risk_dcpa)
    own_course = np.concatenate((courses(own), courses(own)[-1:]))  # per point
    own_v = _velocities(own, dt)
    held_before = None
    if initial_heading is not None:
        held_before = float(initial_heading)
        own_v[0] = np.hypot(*own_v[0]) * np.array([np.cos(held_before), np.sin(held_before)])
    target_v = _velocities(targets, dt)
    out = []
    for k in range(targets.shape[1]):
        target = targets[:, k]
        dcpa, tcpa = cpa_tcpa(own, own_v, target, target_v[:, k])
        pair = Pair(own, own_course, target, target_v[:, k], np.hypot(*(target - own).T), dcpa, tcpa, held_before)
        out.extend(_encounters_with(k, pair, safe_radius, detection_range, risk_dcpa, (kinds or {}).get(k)))
    return out


def _encounters_with(k: int, pair: Pair, safe_radius: float, detection_range: float, risk_dcpa: float,
                     kind: str | None) -> list[EncounterAssessment]:
    """The encounters with target k (one per stay within detection range on a collision risk)."""
    distance, dcpa, tcpa, last = pair.distance, pair.dcpa, pair.tcpa, len(pair.own) - 1
    at_risk = (distance <= detection_range) & (dcpa < risk_dcpa) & (tcpa > 0)
    found, step = [], 0
    while step < last:
        starts = np.flatnonzero(at_risk[step:last])
        if not len(starts):
            break
        start = step + int(starts[0])
        gone = np.flatnonzero(distance[start:] > detection_range)
        end = start + (int(gone[0]) if len(gone) else len(distance) - start)  # exclusive: in range until then
        cpa = start + int(np.argmin(distance[start:end]))
        passed = np.flatnonzero(tcpa[start + 1:end] == 0)  # the predicted CPA is behind us from here on
        until = min(cpa, start + 1 + int(passed[0])) if len(passed) else cpa
        found.append(_assess(k, (start, until, cpa), pair, safe_radius, kind))
        step = end  # one encounter per stay within detection range
    return found


def _assess(k: int, steps: tuple[int, int, int], pair: Pair, safe_radius: float,
            kind: str | None) -> EncounterAssessment:
    """The encounter with target k at `steps` (its start, the step until which own ship's manoeuvres count, its CPA)."""
    (start, until, cpa), held_before = steps, pair.held_before
    own, own_course, target, target_v = pair.own, pair.own_course, pair.target, pair.target_v
    distance, dcpa, tcpa = pair.distance, pair.dcpa, pair.tcpa
    held = held_before if start == 0 and held_before is not None else own_course[max(start - 1, 0)]
    target_course = np.arctan2(target_v[:, 1], target_v[:, 0])
    bearing = relative_bearing(own[start], held, target[start])
    aspect = relative_bearing(target[start], target_course[start], own[start])
    kind = kind or classify(bearing, aspect)
    window = slice(start, max(until, start + 1))  # own ship's manoeuvres for this target: until it has passed
    # Starboard positive; rounded so that two 15 deg turns are 30 deg, not 30 - 1e-14.
    change = np.round(wrap_degrees(np.rad2deg(held - own_course[window])), 6)
    acted = np.flatnonzero(np.abs(change) >= ACTION_MIN_DEG)
    first = start + int(acted[0]) if len(acted) else None
    tcpa_action = None if first is None else float(tcpa[first])  # the course held when the action was taken
    side_bearing = relative_bearing(own[until], own_course[until], target[until])
    result = EncounterAssessment(
        target=k, kind=kind, start_step=start, cpa_step=cpa, range_at_start=float(distance[start]),
        dcpa_at_start=float(dcpa[start]), tcpa_at_start=float(tcpa[start]), min_distance=float(distance[cpa]),
        first_action_step=first, tcpa_at_action=tcpa_action,
        max_starboard_deg=float(max(change.max(), 0.0)), max_port_deg=float(max(-change.min(), 0.0)),
        crossed_ahead=_crossed_ahead(own[start:until + 1], target[start:until + 1], target_course[start:until + 1]),
        passing_side="starboard" if side_bearing > 0 else "port")
    result.checks = rule_checks(result, safe_radius, overtaker_side=np.sign(bearing))
    return result


def _crossed_ahead(own, target, target_course) -> bool:
    """Whether own ship changed sides of the target's course line while in front of the target's beam."""
    if len(own) < 2:
        return False
    u = np.column_stack((np.cos(target_course), np.sin(target_course)))
    rel = own - target
    side = np.sign(u[:, 0] * rel[:, 1] - u[:, 1] * rel[:, 0])
    ahead = np.einsum("ik,ik->i", u, rel) > 0
    flips = (side[1:] != side[:-1]) & (side[1:] != 0) & (side[:-1] != 0)
    return bool((flips & ahead[1:] & ahead[:-1]).any())


def rule_checks(a: EncounterAssessment, safe_radius: float, overtaker_side: float = 0.0) -> dict:
    """The checks of `a`'s class (module docstring), name -> passed. `overtaker_side`: +1 starboard, -1 port."""
    checks = {"safe_pass": a.min_distance >= safe_radius}
    acted = a.first_action_step is not None
    if a.kind in (GIVE_WAY, OVERTAKING):
        checks["acted"] = acted
        checks["early"] = acted and a.tcpa_at_action >= EARLY_TCPA_S
        checks["substantial"] = max(a.max_starboard_deg, a.max_port_deg) >= SUBSTANTIAL_CHANGE_DEG
    if a.kind == GIVE_WAY:
        checks["not_ahead"] = not a.crossed_ahead
    if a.kind == HEAD_ON:
        checks["starboard"] = a.max_starboard_deg >= ACTION_MIN_DEG and a.max_port_deg < ACTION_MIN_DEG
        checks["port_to_port"] = a.passing_side == "port"
    if a.kind == STAND_ON:
        checks["no_port_turn"] = a.max_port_deg < ACTION_MIN_DEG
    if a.kind == OVERTAKEN:
        toward = a.max_starboard_deg if overtaker_side > 0 else a.max_port_deg
        checks["not_toward_overtaker"] = toward < ACTION_MIN_DEG
    if a.kind == NONE:
        pass  # stern to stern: nothing beyond a safe pass
    return checks


def assessment_table(assessments) -> pd.DataFrame:
    """One row per encounter: geometry, manoeuvre, each check and `compliant`."""
    return pd.DataFrame([a.row() for a in assessments])


def fairway_offsets(track, centreline) -> np.ndarray:
    """Signed distance (m) of each track point from the fairway centreline, positive on the starboard side
    relative to the vessel's direction of travel along it (Rule 9)."""
    track = np.asarray(track, dtype=float)
    line = np.asarray(centreline, dtype=float)
    if line.ndim != 2 or len(line) < 2 or line.shape[1] != 2:
        raise RivernavError(f"centreline must be an (N >= 2, 2) polyline, got shape {line.shape}")
    a, seg = line[:-1], np.diff(line, axis=0)
    length2 = np.maximum(np.einsum("ik,ik->i", seg, seg), 1e-12)
    rel = track[:, None, :] - a[None]
    t = np.clip(np.einsum("pik,ik->pi", rel, seg) / length2, 0.0, 1.0)
    gap = rel - t[..., None] * seg[None]
    nearest = np.argmin(np.einsum("pik,pik->pi", gap, gap), axis=1)
    tangent = seg[nearest]
    g = gap[np.arange(len(track)), nearest]
    left = tangent[:, 0] * g[:, 1] - tangent[:, 1] * g[:, 0]  # > 0: left of the centreline's direction
    distance = np.hypot(g[:, 0], g[:, 1]) * np.sign(left)
    travel = np.diff(track, axis=0)
    travel = np.concatenate((travel, travel[-1:]), axis=0) if len(travel) else np.zeros_like(track)
    forward = np.sign(np.einsum("ik,ik->i", travel, tangent))
    forward[forward == 0] = 1.0
    return -distance * forward  # starboard = right of the direction of travel


def starboard_share(track, centreline) -> float:
    """Share of the track's points on the starboard side of the fairway centreline (Rule 9)."""
    return float((fairway_offsets(track, centreline) > 0).mean())
