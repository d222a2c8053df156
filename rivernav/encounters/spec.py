"""One encounter as data (`EncounterSpec`): the water, own ship, the targets and what each target does.

Units: metres, m/s, seconds; courses nautical degrees (clockwise from north); positions and velocities in
the map's frame (x east, y north), as `RiverEnv` takes them. A spec is frozen and round-trips through
JSON exactly (`to_dict` / `from_dict`); `grid()` and `reset_options()` are all a runner needs:

    env.reset(seed=seed, options=spec.reset_options())   # or navigator.navigate(spec.grid(), ...)

Own ship's speed is the env's (`WorldConfig.speed_m_s`): `check_speed` refuses an env sailing at another one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.encounters.maps import MapSpec
from rivernav.env.scripted_traffic import GIVE_WAY, MANOEUVRE, NO_GIVE_WAY, Behaviour
from rivernav.errors import RivernavError

SETS = ("tuning", "evaluation")
FAMILIES = ("imazu", "imazu-mirrored", "imazu-rotated", "imazu-speed", "imazu-shifted", "imazu-combined",
            "generated-open", "generated-channel")
#: m. A real encounter: some target would pass own ship closer than this if everyone held course
#: (3 safe radii, rivernav.colregs RISK_DCPA_RADII x WorldConfig.safe_radius_m).
REAL_DCPA_M = 150.0
#: m. Own ship's sensor range (SensingConfig.sensor_range_m): a real encounter's target comes inside it before its CPA.
SENSOR_RANGE_M = 500.0
#: s. The env's step (WorldConfig.step_s), to count an encounter's length in steps.
STEP_S = 5.0
#: s. Time step of `straight_cpa`'s sampled tracks (our choice: 1 s, 3 m of own ship's track).
CPA_SAMPLE_S = 1.0


def _pair(value, what: str) -> tuple[float, float]:
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (2,) or not np.isfinite(array).all():
        raise RivernavError(f"{what} must be two finite numbers (x, y), got {value!r}")
    return float(array[0]), float(array[1])


@dataclass(frozen=True)
class TargetSpec:
    """One target ship: initial position (m), velocity (m/s), behaviour, and own ship's class with it at t = 0."""

    position: tuple[float, float]
    velocity: tuple[float, float]
    behaviour: Behaviour = Behaviour()
    encounter: str = ""  # own ship's view at t = 0 (rivernav.colregs classes), for the reader

    def __post_init__(self):
        object.__setattr__(self, "position", _pair(self.position, "a target's position"))
        object.__setattr__(self, "velocity", _pair(self.velocity, "a target's velocity"))
        if not isinstance(self.behaviour, Behaviour):
            object.__setattr__(self, "behaviour", Behaviour.from_dict(self.behaviour))

    def to_dict(self) -> dict:
        return {"position": list(self.position), "velocity": list(self.velocity),
                "behaviour": self.behaviour.to_dict(), "encounter": self.encounter}

    @classmethod
    def from_dict(cls, value: dict) -> TargetSpec:
        return cls(position=tuple(value["position"]), velocity=tuple(value["velocity"]),
                   behaviour=Behaviour.from_dict(value["behaviour"]), encounter=value.get("encounter", ""))


@dataclass(frozen=True)
class EncounterSpec:
    """One encounter. `route` is own ship's nominal track (start ... goal): the straight line on open water,
    the channel's centre line in a channel; `params` how it was made (family settings, seeds), for the reader."""

    id: str
    set: str
    family: str
    map: MapSpec
    start: tuple[float, float]
    goal: tuple[float, float]
    course_deg: float  # own ship's initial nautical course
    speed_mps: float  # own ship's speed through the water
    targets: tuple[TargetSpec, ...]
    route: tuple[tuple[float, float], ...] = ()
    params: tuple[tuple[str, object], ...] = ()

    def __post_init__(self):
        if self.set not in SETS:
            raise RivernavError(f"an encounter's set must be one of {', '.join(SETS)}, got {self.set!r}")
        if self.family not in FAMILIES:
            raise RivernavError(f"an encounter's family must be one of {', '.join(FAMILIES)}, got {self.family!r}")
        object.__setattr__(self, "start", _pair(self.start, "start"))
        object.__setattr__(self, "goal", _pair(self.goal, "goal"))
        route = tuple(_pair(p, "a route point") for p in self.route) or (self.start, self.goal)
        object.__setattr__(self, "route", route)
        object.__setattr__(self, "targets", tuple(self.targets))
        object.__setattr__(self, "params", tuple((str(k), v) for k, v in self.params))
        if not (np.isfinite(self.speed_mps) and self.speed_mps > 0 and np.isfinite(self.course_deg)):
            raise RivernavError(f"encounter {self.id}: own speed must be > 0 m/s and the course finite, got "
                                f"{self.speed_mps}, {self.course_deg}")

    # ----- what a runner needs ------------------------------------------------------------------
    def grid(self):
        """The map (`GridMap`), cached per map spec: the same object for every encounter on the same water."""
        return self.map.grid()

    @property
    def heading(self) -> float:
        """Own ship's initial heading in the env's convention (rad, counter-clockwise from east)."""
        return float(np.deg2rad(90.0 - self.course_deg))

    def traffic(self) -> dict:
        """`options["traffic"]`: the targets' positions, velocities and behaviours (scripted traffic)."""
        return {"positions": np.array([t.position for t in self.targets], dtype=float).reshape(-1, 2),
                "velocities": np.array([t.velocity for t in self.targets], dtype=float).reshape(-1, 2),
                "redraw": False, "behaviours": [t.behaviour.to_dict() for t in self.targets]}

    def reset_options(self) -> dict:
        """`RiverEnv.reset`'s options: map, start, goal, own ship's nominal route as the env's global path
        (no A* plan), initial heading and the scripted traffic. A navigator planning its own route
        (`HybridNavigator.navigate`) takes `grid()`, `start`, `goal` and `traffic()` instead."""
        return {"map": self.grid(), "start": np.array(self.start), "goal": np.array(self.goal),
                "path": np.array(self.route), "heading": self.heading, "traffic": self.traffic()}

    def check_speed(self, env_speed: float) -> None:
        """Refuse an env whose own-ship speed is not this encounter's (its geometry is timed for that speed)."""
        if not np.isclose(env_speed, self.speed_mps, rtol=0, atol=1e-6):
            raise RivernavError(f"encounter {self.id} is timed for own ship at {self.speed_mps:g} m/s, the env sails "
                                f"at {env_speed:g} m/s; use EnvConfig(world=WorldConfig(speed_m_s={self.speed_mps:g}))")

    @property
    def param(self) -> dict:
        return dict(self.params)

    # ----- geometry -------------------------------------------------------------------------
    def own_track(self, times) -> np.ndarray:
        """(T, 2) m: own ship on its nominal `route` at `times` s, sailing at `speed_mps` (stopping at the goal)."""
        route = np.asarray(self.route)
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))))
        s = np.clip(np.asarray(times, dtype=float) * self.speed_mps, 0.0, arc[-1])
        return np.column_stack((np.interp(s, arc, route[:, 0]), np.interp(s, arc, route[:, 1])))

    def duration_s(self) -> float:
        """Time (s) own ship takes along its nominal route at its speed."""
        route = np.asarray(self.route)
        return float(np.hypot(*np.diff(route, axis=0).T).sum() / self.speed_mps)

    def straight_cpa(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """If every ship held its initial course and speed (own ship along its route): per target
        (DCPA m, TCPA s, time s it first comes within SENSOR_RANGE_M, NaN if never), sampled every CPA_SAMPLE_S."""
        times = np.arange(0.0, self.duration_s() + CPA_SAMPLE_S, CPA_SAMPLE_S)
        own = self.own_track(times)
        k = len(self.targets)
        if k == 0:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        p = np.array([t.position for t in self.targets])
        v = np.array([t.velocity for t in self.targets])
        tracks = p[None] + times[:, None, None] * v[None]  # (T, K, 2)
        gap = np.hypot(*(tracks - own[:, None]).transpose(2, 0, 1))  # (T, K)
        best = gap.argmin(axis=0)
        inside = gap <= SENSOR_RANGE_M
        seen = np.where(inside.any(axis=0), times[inside.argmax(axis=0)], np.nan)
        return gap[best, np.arange(k)], times[best], seen

    def own_heading_at(self, times) -> np.ndarray:
        """(T,) env headings (rad) of own ship's nominal route at `times` s (its last leg's after the goal)."""
        route = np.asarray(self.route)
        legs = np.diff(route, axis=0)
        length = np.hypot(*legs.T)
        arc = np.cumsum(length)
        s = np.asarray(times, dtype=float) * self.speed_mps
        leg = np.minimum(np.searchsorted(arc, s, side="right"), len(legs) - 1)
        return np.arctan2(legs[leg, 1], legs[leg, 0])

    def sighted_classes(self) -> tuple[list[str], list[str], np.ndarray]:
        """If everyone held course: per target, own ship's class with it and its class with own ship
        (rivernav.colregs), each read when it first comes within SENSOR_RANGE_M (t = 0 if never), and that time."""
        from rivernav.colregs import classify_pair

        _, _, seen = self.straight_cpa()
        when = np.where(np.isnan(seen), 0.0, seen)
        own, own_heading = self.own_track(when), self.own_heading_at(when)
        mine, theirs = [], []
        for k, target in enumerate(self.targets):
            v = np.asarray(target.velocity)
            p, heading = np.asarray(target.position) + v * when[k], float(np.arctan2(v[1], v[0]))
            mine.append(str(classify_pair(own[k], float(own_heading[k]), p, heading)))
            theirs.append(str(classify_pair(p, heading, own[k], float(own_heading[k]))))
        return mine, theirs, when

    def is_real(self) -> bool:
        """Some target would pass closer than REAL_DCPA_M if everyone held course, and was sensed before its CPA."""
        dcpa, tcpa, seen = self.straight_cpa()
        return bool(((dcpa < REAL_DCPA_M) & (seen < tcpa)).any())

    # ----- JSON -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"id": self.id, "set": self.set, "family": self.family, "map": self.map.to_dict(),
                "start": list(self.start), "goal": list(self.goal), "course_deg": self.course_deg,
                "speed_mps": self.speed_mps, "route": [list(p) for p in self.route],
                "targets": [t.to_dict() for t in self.targets], "params": dict(self.params)}

    @classmethod
    def from_dict(cls, value: dict) -> EncounterSpec:
        try:
            return cls(id=value["id"], set=value["set"], family=value["family"], map=MapSpec.from_dict(value["map"]),
                       start=tuple(value["start"]), goal=tuple(value["goal"]), course_deg=value["course_deg"],
                       speed_mps=value["speed_mps"], route=tuple(tuple(p) for p in value["route"]),
                       targets=tuple(TargetSpec.from_dict(t) for t in value["targets"]),
                       params=tuple(value.get("params", {}).items()))
        except (KeyError, TypeError) as error:
            raise RivernavError(f"not an encounter spec ({error!r}); expected the keys of "
                                "EncounterSpec.to_dict") from None


def summary(specs) -> dict:
    """Counts of `specs` by family, map kind, number of targets, and targets by class: what a set holds."""
    from collections import Counter

    specs = list(specs)
    steps = [s.duration_s() / STEP_S for s in specs]
    return {"encounters": len(specs), "families": dict(Counter(s.family for s in specs)),
            "maps": dict(Counter(s.map.kind for s in specs)),
            "targets_per_encounter": dict(sorted(Counter(len(s.targets) for s in specs).items())),
            "classes": dict(Counter(t.encounter for s in specs for t in s.targets)),
            "behaviours": behaviour_shares(specs),
            "steps": {"min": round(min(steps), 1), "mean": round(float(np.mean(steps)), 1),
                      "max": round(max(steps), 1)}}


def behaviour_shares(specs) -> dict:
    """Share of targets in `specs` by behaviour kind, and the totals."""
    kinds = [t.behaviour.kind for s in specs for t in s.targets]
    n = max(len(kinds), 1)
    return {"targets": len(kinds), **{k: kinds.count(k) / n for k in (GIVE_WAY, NO_GIVE_WAY, MANOEUVRE, "hold")}}
