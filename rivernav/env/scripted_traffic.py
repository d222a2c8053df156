"""Scripted traffic: placed target ships, each with a behaviour (the generated encounter sets' targets).

Chosen by `RiverEnv.reset(options={"traffic": {"positions", "velocities", "behaviours": [...]}})`: one
behaviour per target, a `Behaviour` or its dict form (`Behaviour.to_dict`). Without "behaviours" the env
keeps its own traffic model, unchanged. The kinds:

- "hold": holds course and speed (a stand-on vessel, Rule 17(a)(i), or any ship that simply sails on);
- "no-give-way": holds course and speed although it is the give-way vessel to own ship (the hard case:
  own ship, stand-on, must act itself, Rule 17(a)(ii) and (b)); moves exactly as "hold";
- "manoeuvre": at `at_s` seconds alters its course by `course_change_deg` (positive to starboard) and
  its speed by `speed_factor`, whatever own ship does, then holds the new course and speed;
- "give-way": a simple COLREG-style reaction. Each step, while it is not already giving way, the target
  classifies own ship from its own bridge (`rivernav.colregs.classify_pair`); when it is the give-way
  vessel (head-on, crossing with own ship on its starboard side, or overtaking), own ship is within
  `act_range_m`, and holding both velocities would bring them closer than `risk_distance_m` within
  `risk_horizon_s`, it alters `alteration_deg` to starboard and holds that heading until past: the range
  is opening and its original course, resumed from there, would no longer bring a risk. Then it resumes
  its original course (not its original track).

Every target turns at most TURN_RATE_DEG_S toward the heading it wants, changes speed at once, and moves
exactly (no position noise, no random draws: the env's random stream is untouched). A move whose track
would touch land is refused, as in `Traffic`: the target stays put for that step, and a give-way target
abandons its alteration (the bank leaves it no room) and steers its original course again, not giving way
again until that encounter is past.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from rivernav.env.collision import tracks_clear
from rivernav.env.traffic import checked_placement
from rivernav.errors import RivernavError
from rivernav.maps import GridMap

HOLD, NO_GIVE_WAY, MANOEUVRE, GIVE_WAY = "hold", "no-give-way", "manoeuvre", "give-way"
BEHAVIOURS = (HOLD, NO_GIVE_WAY, MANOEUVRE, GIVE_WAY)
#: deg/s. Our choice: own ship's one-notch turn in the env (15 deg per 5 s step), so targets turn as it does.
TURN_RATE_DEG_S = 3.0
#: deg. A give-way target's alteration: "substantial" is taken as at least 30 deg by the independent
#: checker of issue 22 and in Woerner et al. 2019; 35 deg is the middle of the 30-40 deg range asked for.
ALTERATION_DEG = 35.0
#: m. Our choice: the target looks as far as own ship's sensor (SensingConfig.sensor_range_m, 500 m).
ACT_RANGE_M = 500.0
#: m. A risk of collision: closest approach under 3 safe radii of 50 m (rivernav.colregs RISK_DCPA_RADII).
RISK_DISTANCE_M = 150.0
#: s. Our choice: the Imazu time to CPA at the kit's scale (scenarios.ImazuGeometry), so a target in range
#: sees every designed encounter at once, even a slow overtaking one.
RISK_HORIZON_S = 300.0


@dataclass(frozen=True)
class Behaviour:
    """What one target ship does; see the module's docstring for each kind. Angles deg, times s, metres."""

    kind: str = HOLD
    at_s: float = 0.0  # manoeuvre: when it begins
    course_change_deg: float = 0.0  # manoeuvre: positive to starboard (clockwise)
    speed_factor: float = 1.0  # manoeuvre: new speed = speed_factor x speed
    alteration_deg: float = ALTERATION_DEG  # give-way: to starboard
    act_range_m: float = ACT_RANGE_M  # give-way
    risk_distance_m: float = RISK_DISTANCE_M  # give-way
    risk_horizon_s: float = RISK_HORIZON_S  # give-way

    def __post_init__(self):
        if self.kind not in BEHAVIOURS:
            raise RivernavError(f"a target's behaviour must be one of {', '.join(BEHAVIOURS)}, got {self.kind!r}")
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "kind"}
        if not all(isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in values.values()):
            raise RivernavError(f"a {self.kind!r} behaviour needs finite numbers, got {values}")
        if self.at_s < 0 or self.speed_factor < 0 or abs(self.course_change_deg) > 180:
            raise RivernavError("a manoeuvre needs at_s >= 0 s, speed_factor >= 0 and |course_change_deg| <= 180, "
                                f"got {self.at_s}, {self.speed_factor}, {self.course_change_deg}")
        if not (0 < self.alteration_deg <= 90 and self.act_range_m > 0 and self.risk_distance_m > 0
                and self.risk_horizon_s > 0):
            raise RivernavError("a give-way behaviour needs 0 < alteration_deg <= 90 and positive act_range_m, "
                                "risk_distance_m and risk_horizon_s")

    def to_dict(self) -> dict:
        """JSON form: the kind and only the settings that kind reads."""
        keep = {MANOEUVRE: ("at_s", "course_change_deg", "speed_factor"),
                GIVE_WAY: ("alteration_deg", "act_range_m", "risk_distance_m", "risk_horizon_s")}.get(self.kind, ())
        return {"kind": self.kind, **{k: v for k, v in asdict(self).items() if k in keep}}

    @classmethod
    def from_dict(cls, value) -> Behaviour:
        if isinstance(value, Behaviour):
            return value
        if not isinstance(value, dict) or "kind" not in value:
            raise RivernavError(f"a behaviour is a Behaviour or a dict with a 'kind' ({', '.join(BEHAVIOURS)}), "
                                f"got {value!r}")
        unknown = sorted(set(value) - {f.name for f in fields(cls)})
        if unknown:
            raise RivernavError(f"unknown behaviour setting(s) {unknown}; the settings are "
                                f"{', '.join(f.name for f in fields(cls))}")
        return cls(**value)


def scripted_traffic(grid: GridMap, placed: dict | None) -> ScriptedTraffic | None:
    """The scripted traffic `options["traffic"]` asks for (its "behaviours" key), or None for the env's own."""
    if placed is None or placed.get("behaviours") is None:
        return None
    return ScriptedTraffic(grid, placed["behaviours"])


def _unit(heading: np.ndarray) -> np.ndarray:
    return np.column_stack((np.cos(heading), np.sin(heading)))


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


class ScriptedTraffic:
    """Placed targets with one `Behaviour` each; a `rivernav.env.traffic.MovingTraffic` (place, step, positions,
    velocities, roles, state). Headings are env radians (counter-clockwise from east), so starboard is clockwise."""

    fairway = None  # scripted targets keep to no lane

    def __init__(self, grid: GridMap, behaviours):
        if isinstance(behaviours, dict | str | Behaviour):
            raise RivernavError("options['traffic']['behaviours'] must be a list: one behaviour per target")
        self.grid = grid
        self.behaviours = tuple(Behaviour.from_dict(b) for b in behaviours)
        self.n = self.n_random = 0
        self.positions, self.velocities = np.zeros((0, 2)), np.zeros((0, 2))
        self.clock = 0.0

    def spawn(self, *args, **kwargs):
        raise RivernavError("scripted traffic is placed (options['traffic'] with positions and velocities), "
                            "never spawned")

    def place(self, positions, velocities, redraw: bool = False) -> None:
        """The targets' initial state; `redraw` is ignored (scripted targets never re-draw their courses)."""
        positions, velocities = checked_placement(self.grid, positions, velocities)
        if len(positions) != len(self.behaviours):
            raise RivernavError(f"{len(self.behaviours)} behaviours for {len(positions)} targets; give one per target")
        b = self.behaviours
        self.n = len(positions)
        self.positions, self.velocities = positions, velocities
        self.speed = np.hypot(*velocities.T) if self.n else np.zeros(0)
        self.heading = np.arctan2(velocities[:, 1], velocities[:, 0])
        self.course = self.heading.copy()  # the course it holds (changed only by a manoeuvre)
        self.kind = np.array([x.kind for x in b], dtype=object)
        self.pending = self.kind == MANOEUVRE  # manoeuvres not yet begun
        self.manoeuvred = np.zeros(self.n, dtype=bool)
        self.yield_heading = np.full(self.n, np.nan)  # set while giving way
        self.stood_down = np.zeros(self.n, dtype=bool)  # gave up giving way at a bank, until this encounter is past
        self.clock = 0.0

    def step(self, dt: float, rng: np.random.Generator | None = None, own=None) -> None:
        """Advance every target by `dt` s; `own` = own ship's (position, ground velocity), for "give-way".
        `rng` is not used: scripted targets draw nothing."""
        if self.n == 0:
            return
        self.clock += dt
        self._start_manoeuvres()
        wanted = self._give_way(own)
        most = np.deg2rad(TURN_RATE_DEG_S) * dt
        turn = np.clip(_wrap(wanted - self.heading), -most, most)
        self.heading = _wrap(self.heading + turn)
        velocities = self.speed[:, None] * _unit(self.heading)
        proposed = self.positions + velocities * dt
        ok = tracks_clear(self.grid, self.positions, proposed)
        self.positions = np.where(ok[:, None], proposed, self.positions)
        self.velocities = np.where(ok[:, None], velocities, 0.0)
        self.stood_down |= ~ok & ~np.isnan(self.yield_heading)
        self.yield_heading[~ok] = np.nan

    def _start_manoeuvres(self) -> None:
        due = np.flatnonzero(self.pending & (np.array([b.at_s for b in self.behaviours]) <= self.clock + 1e-9))
        for i in due:
            b = self.behaviours[i]
            self.course[i] = _wrap(self.course[i] - np.deg2rad(b.course_change_deg))  # starboard: clockwise
            self.speed[i] *= b.speed_factor
        self.pending[due], self.manoeuvred[due] = False, True

    def _give_way(self, own) -> np.ndarray:
        """The heading each target wants this step: its course, or its alteration while giving way."""
        giving = ~np.isnan(self.yield_heading)
        yields = self.kind == GIVE_WAY
        if own is None or not yields.any():
            return np.where(giving, self.yield_heading, self.course)
        from rivernav.colregs import ROLE, classify_pair, cpa_tcpa

        own_position, own_velocity = (np.asarray(a, dtype=float) for a in own)
        b = self.behaviours
        act_range, risk, horizon = (np.array([getattr(x, k) for x in b]) for k in
                                    ("act_range_m", "risk_distance_m", "risk_horizon_s"))
        distance = np.hypot(*(self.positions - own_position).T)
        _, tcpa_now = cpa_tcpa(self.positions, self.velocities, own_position, own_velocity)
        dcpa_course, tcpa_course = cpa_tcpa(self.positions, self.speed[:, None] * _unit(self.course), own_position,
                                            own_velocity)
        past = (tcpa_now <= 0) & ((dcpa_course >= risk) | (tcpa_course <= 0))
        self.yield_heading[giving & past] = np.nan
        self.stood_down &= ~past
        candidates = np.flatnonzero(yields & np.isnan(self.yield_heading) & ~self.stood_down & (distance <= act_range)
                                    & (dcpa_course < risk) & (tcpa_course > 0) & (tcpa_course <= horizon))
        if len(candidates):
            own_heading = float(np.arctan2(own_velocity[1], own_velocity[0]))
            kinds = np.atleast_1d(classify_pair(self.positions[candidates], self.heading[candidates], own_position,
                                                own_heading))
            act = candidates[[ROLE[k] == "give-way" for k in kinds]]
            alteration = np.deg2rad([b[i].alteration_deg for i in act])
            self.yield_heading[act] = _wrap(self.course[act] - alteration)
        giving = ~np.isnan(self.yield_heading)
        return np.where(giving, self.yield_heading, self.course)

    def roles(self) -> list[str]:
        """Each target's behaviour."""
        return [b.kind for b in self.behaviours]

    def state(self) -> dict:
        return {"positions": self.positions.copy(), "velocities": self.velocities.copy(), "clock": self.clock,
                "giving_way": ~np.isnan(self.yield_heading), "stood_down": self.stood_down.copy(),
                "manoeuvred": self.manoeuvred.copy(),
                "headings": self.heading.copy()}
