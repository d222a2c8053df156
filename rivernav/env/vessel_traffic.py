"""Vessel-like traffic: `FairwayTraffic` (its settings, a traffic model of `rivernav.env.traffic`) and
`VesselTraffic` (the vessels it moves).

Vessels sail the fairway both ways on their starboard lane (Rule 9), give way to own ship as the rules say
when they are the give-way vessel, except a set share that never does; some of them are ferries shuttling
across the channel. The traffic here is always the true one; what own ship senses of it is
`rivernav.env.sensing`'s (`SensingConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rivernav.env.collision import tracks_clear
from rivernav.env.fairway import Polyline, fairway_centreline, narrow_reaches
from rivernav.env.traffic import checked_placement
from rivernav.errors import RivernavError
from rivernav.maps import GridMap


@dataclass(frozen=True)
class FairwayTraffic:
    """Vessel-like traffic (`VesselTraffic`), a traffic model: TrafficConfig(model=FairwayTraffic()).

    Vessels sail the fairway both ways on their starboard lane (Rule 9), at speeds drawn from a range of own
    ship's speed (so they can overtake us), give way to own ship as the rules say when they are the give-way
    vessel (a substantial alteration to starboard, held until the encounter has passed), except a set share
    that never does; `ferries` of `TrafficConfig.n_obstacles` shuttle across the channel. Every value is our
    choice.
    """

    kind: ClassVar[str] = "fairway"  # its name in flat settings: {"traffic": {"kind": "fairway", ...}}
    keeps_to_fairway: ClassVar[bool] = True  # its vessels keep to the fairway: sweeps start own ship on it too
    speed_ratio_range: tuple[float, float] = (0.3, 1.2)  # x own speed through water: slower and faster than us
    non_yielding_share: float = 0.2  # share of vessels that never give way (the hard case)
    ferries: int = 0  # of TrafficConfig.n_obstacles, shuttling across the channel; the rest sail the fairway
    ferry_speed_ratio: float = 0.6  # x own speed
    lane_share: float = 0.4  # lane offset from the centreline, as a share of the distance to the bank
    max_lane_offset_m: float = 150.0  # wider offsets fold back on themselves inside the channel's bends
    lane_aim_m: float = 200.0  # how far along its lane a vessel aims (its steering point; the fairway's end margin)
    alteration_deg: float = 30.0  # a give-way vessel's alteration to starboard: "substantial" (colregs)
    risk_distance_m: float = 150.0  # DCPA under which a vessel sees a risk of collision with own ship
    risk_horizon_s: float = 180.0  # TCPA within which it acts
    detection_range_m: float = 500.0  # how far it looks for own ship
    # Inland rule (CEVNI; the Yangtze and Pearl River rules): in a narrow reach the upbound vessel gives way to
    # the downbound one. Where the channel is narrower than `narrows_width_m` (0 = off, the default), an upbound
    # vessel within `narrows_wait_m` below the narrows waits there while a downbound vessel is in it or within
    # `narrows_wait_m` above it.
    narrows_width_m: float = 0.0
    narrows_wait_m: float = 200.0

    def __post_init__(self):
        object.__setattr__(self, "speed_ratio_range", tuple(self.speed_ratio_range))  # a JSON list: the same range
        lo, hi = self.speed_ratio_range
        if not 0 < lo <= hi:
            raise RivernavError(f"FairwayTraffic.speed_ratio_range must be (lo, hi) with 0 < lo <= hi, "
                                f"got {self.speed_ratio_range}")
        if not 0 <= self.non_yielding_share <= 1:
            raise RivernavError(f"FairwayTraffic.non_yielding_share must be in [0, 1], got {self.non_yielding_share}")
        if self.ferries < 0 or self.ferry_speed_ratio <= 0 or not 0 <= self.lane_share < 1:
            raise RivernavError("FairwayTraffic needs ferries >= 0, ferry_speed_ratio > 0 and 0 <= lane_share < 1")
        if not (np.isfinite(self.narrows_width_m) and self.narrows_width_m >= 0 and np.isfinite(self.narrows_wait_m)
                and self.narrows_wait_m > 0):
            raise RivernavError(f"FairwayTraffic needs narrows_width_m >= 0 (0 = off) and narrows_wait_m > 0, got "
                                f"{self.narrows_width_m}, {self.narrows_wait_m}")

    def build(self, grid: GridMap, traffic, own_speed: float, clearance_m: float) -> VesselTraffic:
        """`VesselTraffic` of `traffic.n_obstacles` vessels (`traffic`: a TrafficConfig) on `grid`."""
        return VesselTraffic(grid, traffic.n_obstacles, own_speed, self, clearance_m)


FAIRWAY, FERRY, HOLD = 0, 1, 2  # how each vessel steers: along its lane, across the channel, straight on
DOWNBOUND, UPBOUND = 1.0, -1.0  # direction along the fairway: its start -> goal runs downstream (with the current)
LANE_RECOVERY = 0.05  # per step: a vessel pushed toward the centreline by land drifts back out to its lane


class VesselTraffic:
    """Vessels that sail a fairway both ways, cross it as ferries, and give way to own ship (mostly).

    Same interface as `Traffic` (spawn, place, step, positions, velocities). Each step a vessel
    steers for a point `lane_aim_m` ahead on its lane, the centreline offset toward its starboard bank
    (`lane_share` of the way to land); at the fairway's end it turns back. A ferry steers for the far
    bank of its crossing and turns back there. Placed (scripted) vessels hold their course. Any vessel
    that may give way checks own ship each step (rivernav.colregs): when it is the give-way vessel
    (head-on, crossing with us on its starboard side, or overtaking us) and its own course would pass us
    closer than `risk_distance_m` within `risk_horizon_s`, it alters `alteration_deg` to starboard and holds
    that heading until its own course would pass clear (or the CPA is behind, or we are out of range).
    With `FairwayTraffic.narrows_width_m` set, an upbound vessel waits below a narrow reach while a downbound
    vessel is in it or about to enter it (`waiting`); nobody else changes speed.
    """

    def __init__(self, grid: GridMap, n: int, own_speed: float, model: FairwayTraffic, clearance: float = 50.0):
        self.grid, self.n, self.n_random = grid, int(n), int(n)
        self.own_speed, self.model = float(own_speed), model
        self.clearance = float(clearance)
        self.fairway = Polyline(fairway_centreline(grid, self.clearance))
        # Lane offsets at the centreline's points, to each side: `lane_share` of the water out to the bank
        # (rays, so the map's edge counts as a bank too), keeping `clearance` from it.
        _, _, normal = self.fairway.frame(self.fairway.arc)
        left = np.arctan2(normal[:, 1], normal[:, 0])
        reach = grid.ray_distances(self.fairway.points, np.column_stack((left, left + np.pi)), 5000.0)
        self.bank = np.maximum(reach - self.clearance, 0.0)  # (N, 2): water to the left, to the right
        self.narrows = self._narrows(model.narrows_width_m)
        self._empty()

    def _narrows(self, narrows_width: float) -> np.ndarray:
        """`narrow_reaches` of the channel's width across the centre line, sampled every grid cell along it."""
        if not narrows_width:
            return np.empty((0, 2))
        arc = np.arange(0.0, self.fairway.length, self.grid.resolution)
        points, _, normal = self.fairway.frame(arc)
        left = np.arctan2(normal[:, 1], normal[:, 0])
        width = self.grid.ray_distances(points, np.column_stack((left, left + np.pi)), 5000.0).sum(axis=1)
        return narrow_reaches(arc, width, narrows_width)

    def _empty(self) -> None:
        self.positions, self.velocities = np.zeros((self.n, 2)), np.zeros((self.n, 2))
        self.mode = np.full(self.n, HOLD)
        self.speed = np.zeros(self.n)
        self.arc = np.zeros(self.n)  # fairway vessels: arc length along the centreline
        self.direction = np.ones(self.n)  # DOWNBOUND (+1) down the centreline (default start -> goal), UPBOUND up
        self.ferry_ends = np.zeros((self.n, 2, 2))  # ferries: the two banks' landing points
        self.ferry_leg = np.zeros(self.n, dtype=int)  # which end a ferry is heading for
        self.yields = np.ones(self.n, dtype=bool)
        self.yield_heading = np.full(self.n, np.nan)  # set while giving way
        self.hold_heading = np.zeros(self.n)  # placed vessels: the course they hold
        self.lane_factor = np.ones(self.n)  # share of the lane offset steered for: halves when land blocks a move
        self.waiting = np.zeros(self.n,
                                dtype=bool)  # upbound vessels held below a narrows (FairwayTraffic.narrows_width_m)
        self.clock = 0.0

    # ----- placing -------------------------------------------------------------------------------
    def spawn(self, rng: np.random.Generator, near, corridor: float, avoid: np.ndarray, min_distance: float):
        """Fairway vessels and ferries near the path (`near(points)` gives distances to it), none within
        `min_distance` of `avoid`; directions, speeds and who never gives way drawn from `rng`."""
        self.n = self.n_random
        self._empty()
        m = self.model
        n_ferries = min(m.ferries, self.n)
        candidates = rng.uniform(0.0, self.fairway.length, 40 * max(self.n, 1))
        centre, _, _ = self.fairway.frame(candidates)
        ok = (near(centre) <= corridor) & (np.hypot(*(centre - avoid).T) >= min_distance)
        chosen = np.concatenate((candidates[ok], candidates[~ok]))[: self.n]  # near the path first
        self.direction = rng.choice([-1.0, 1.0], self.n)
        self.arc = chosen
        self.mode[:] = FAIRWAY
        self.mode[:n_ferries] = FERRY
        lo, hi = m.speed_ratio_range
        self.speed = rng.uniform(lo, hi, self.n) * self.own_speed
        self.speed[:n_ferries] = m.ferry_speed_ratio * self.own_speed
        self.yields = rng.random(self.n) >= m.non_yielding_share
        self.positions = self._lane_points(self.arc, self.direction)
        if n_ferries:
            self._set_ferries(np.arange(n_ferries), chosen[:n_ferries], rng)
        self.velocities = self.speed[:, None] * self._unit(self._desired_headings())

    def _set_ferries(self, index: np.ndarray, arc: np.ndarray, rng: np.random.Generator) -> None:
        centre, _, normal = self.fairway.frame(arc)
        left, right = (np.interp(arc, self.fairway.arc, self.bank[:, i]) for i in (0, 1))
        ends = np.stack((centre + normal * left[:, None], centre - normal * right[:, None]), axis=1)
        self.ferry_ends[index] = ends
        start = rng.random(len(index))  # somewhere on the crossing, heading for either bank
        self.ferry_leg[index] = rng.integers(0, 2, len(index))
        self.positions[index] = ends[:, 0] + start[:, None] * (ends[:, 1] - ends[:, 0])

    def place(self, positions, velocities, redraw: bool = True) -> None:
        """Scripted vessels: each holds its course, and gives way to own ship when the rules say so."""
        positions, velocities = checked_placement(self.grid, positions, velocities)
        self.n = len(positions)
        self._empty()
        self.positions, self.velocities = positions, velocities
        self.speed = np.hypot(*velocities.T)
        self.hold_heading = np.arctan2(velocities[:, 1], velocities[:, 0])

    def place_on_fairway(self, arcs, directions, speeds) -> None:
        """Scripted fairway vessels: at arc lengths `arcs` (m along the centre line) on their lanes, sailing
        `directions` (DOWNBOUND or UPBOUND) at `speeds` (m/s); each then follows the fairway as spawned ones do."""
        arcs, directions, speeds = (np.array(a, dtype=float).reshape(-1) for a in (arcs, directions, speeds))
        if not len(arcs) == len(directions) == len(speeds) or not np.isin(directions, (DOWNBOUND, UPBOUND)).all():
            raise RivernavError("place_on_fairway needs arcs, directions (+1 downbound, -1 upbound) and speeds "
                                f"of one length, got {len(arcs)}, {len(directions)}, {len(speeds)}")
        if not ((arcs >= 0) & (arcs <= self.fairway.length)).all() or not (speeds > 0).all():
            raise RivernavError(f"place_on_fairway needs arcs within 0..{self.fairway.length:.0f} m and speeds > 0")
        self.n = len(arcs)
        self._empty()
        self.mode[:], self.arc, self.direction, self.speed = FAIRWAY, arcs, directions, speeds
        self.positions = self._lane_points(arcs, directions)
        self.velocities = speeds[:, None] * self._unit(self._desired_headings())

    # ----- steering ------------------------------------------------------------------------------
    @staticmethod
    def _unit(heading: np.ndarray) -> np.ndarray:
        return np.column_stack((np.cos(heading), np.sin(heading)))

    def _lane_points(self, arc: np.ndarray, direction: np.ndarray, factor=1.0) -> np.ndarray:
        """Points on each vessel's starboard lane at arc lengths `arc`, for its direction of travel
        (starboard = right of it: the centreline's right going down it, its left going up); `factor`
        scales the offset (0: the centreline)."""
        centre, _, normal = self.fairway.frame(arc)
        water = np.where(direction > 0, np.interp(arc, self.fairway.arc, self.bank[:, 1]),
                         np.interp(arc, self.fairway.arc, self.bank[:, 0]))
        offset = np.minimum(self.model.lane_share * water, self.model.max_lane_offset_m) * factor
        return centre - (direction * offset)[:, None] * normal

    def _desired_headings(self) -> np.ndarray:
        heading = np.arctan2(self.velocities[:, 1], self.velocities[:, 0])
        fair = self.mode == FAIRWAY
        if fair.any():
            target = self._lane_points(self.arc[fair] + self.direction[fair] * self.model.lane_aim_m,
                                       self.direction[fair], self.lane_factor[fair])
            d = target - self.positions[fair]
            heading[fair] = np.arctan2(d[:, 1], d[:, 0])
        ferry = self.mode == FERRY
        if ferry.any():
            idx = np.flatnonzero(ferry)
            d = self.ferry_ends[idx, self.ferry_leg[idx]] - self.positions[idx]
            heading[idx] = np.arctan2(d[:, 1], d[:, 0])
        hold = self.mode == HOLD
        if hold.any():
            heading[hold] = self.hold_heading[hold]
        return heading

    def _give_way(self, heading: np.ndarray, own) -> np.ndarray:
        """Headings after the give-way rule: start, hold or end each vessel's alteration to starboard."""
        from rivernav.colregs import ROLE, classify_pair, cpa_tcpa

        if own is None:
            return heading
        m = self.model
        own_position, own_velocity = (np.asarray(a, dtype=float) for a in own)
        # Closest approach if each vessel sailed its own course (lane, ferry or held course) from here.
        dcpa, tcpa = cpa_tcpa(self.positions, self.speed[:, None] * self._unit(heading), own_position, own_velocity)
        distance = np.hypot(*(self.positions - own_position).T)
        giving = ~np.isnan(self.yield_heading)
        # Back to its course once that course is clear of us again (or we are out of sight).
        done = giving & ((tcpa <= 0) | (dcpa >= m.risk_distance_m) | (distance > m.detection_range_m))
        self.yield_heading[done] = np.nan
        risk = self.yields & np.isnan(self.yield_heading) & (distance <= m.detection_range_m) & \
            (dcpa < m.risk_distance_m) & (tcpa > 0) & (tcpa <= m.risk_horizon_s)
        if risk.any():
            idx = np.flatnonzero(risk)
            own_heading = float(np.arctan2(own_velocity[1], own_velocity[0]))
            kinds = classify_pair(self.positions[idx], heading[idx], own_position, own_heading)
            give = np.array([ROLE[k] == "give-way" for k in np.atleast_1d(kinds)])
            self.yield_heading[idx[give]] = heading[idx[give]] - np.deg2rad(m.alteration_deg)  # starboard: clockwise
        giving = ~np.isnan(self.yield_heading)
        return np.where(giving, self.yield_heading, heading)

    def step(self, dt: float, rng: np.random.Generator, own=None) -> None:
        """Advance every vessel by `dt` s; `own` = own ship's (position, velocity), for the give-way rule."""
        if self.n == 0:
            return
        self.clock += dt
        heading = self._give_way(self._desired_headings(), own)
        velocities = self.speed[:, None] * self._unit(heading)
        if len(self.narrows):
            self.waiting = self._waits_for_narrows()
            velocities[self.waiting] = 0.0
        proposed = self.positions + velocities * dt
        ok = tracks_clear(self.grid, self.positions, proposed)
        self.positions = np.where(ok[:, None], proposed, self.positions)
        self.velocities = np.where(ok[:, None], velocities, 0.0)
        self.yield_heading[~ok] = np.nan  # land ahead: back to the lane, and closer to the centreline
        self.lane_factor = np.where(ok, np.minimum(self.lane_factor + LANE_RECOVERY, 1.0), self.lane_factor / 2)
        self._advance_routes(dt)

    def _waits_for_narrows(self) -> np.ndarray:
        """(n,) bool: upbound vessels within `narrows_wait_m` below a narrows (upbound arcs decrease, so below
        is the larger arc) that a downbound vessel is in, or within `narrows_wait_m` above."""
        fair, wait = self.mode == FAIRWAY, self.model.narrows_wait_m
        up, down = fair & (self.direction == UPBOUND), fair & (self.direction == DOWNBOUND)
        if not (up.any() and down.any()):
            return np.zeros(self.n, dtype=bool)
        top, bottom, s = self.narrows[:, 0], self.narrows[:, 1], self.arc[:, None]
        below = up[:, None] & (s > bottom) & (s <= bottom + wait)
        busy = (down[:, None] & (s >= top - wait) & (s <= bottom)).any(axis=0)
        return (below & busy).any(axis=1)

    def _advance_routes(self, dt: float) -> None:
        fair = self.mode == FAIRWAY
        if fair.any():
            arc = self._project(self.positions[fair], self.arc[fair], self.speed[fair] * dt)
            direction = self.direction[fair]
            margin = self.model.lane_aim_m  # within a look-ahead of the fairway's end: turn back
            turn = ((direction < 0) & (arc <= margin)) | ((direction > 0) & (arc >= self.fairway.length - margin))
            direction[turn] *= -1.0
            self.arc[fair], self.direction[fair] = arc, direction
        ferry = np.flatnonzero(self.mode == FERRY)
        if len(ferry):
            target = self.ferry_ends[ferry, self.ferry_leg[ferry]]
            arrived = np.hypot(*(target - self.positions[ferry]).T) <= self.speed[ferry] * dt
            self.ferry_leg[ferry[arrived]] ^= 1

    def _project(self, positions: np.ndarray, arc: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Arc lengths of the centreline points nearest `positions`, searched within 2 x `reach` + 100 m of
        the previous `arc` (a local search: the channel may come back near itself further on)."""
        window = (2 * reach + 100.0)[:, None] * np.linspace(-1.0, 1.0, 41)[None]
        candidates = np.clip(arc[:, None] + window, 0.0, self.fairway.length)
        points, _, _ = self.fairway.frame(candidates)
        d = np.hypot(*(points - positions[:, None]).transpose(2, 0, 1))
        return candidates[np.arange(len(arc)), np.argmin(d, axis=1)]

    def roles(self) -> list[str]:
        """"ferry", "downbound" or "upbound" per vessel."""
        return ["ferry" if mode == FERRY else "downbound" if direction == DOWNBOUND else "upbound"
                for mode, direction in zip(self.mode, self.direction, strict=True)]

    def state(self) -> dict:
        return {"positions": self.positions.copy(), "velocities": self.velocities.copy(), "clock": self.clock,
                "giving_way": ~np.isnan(self.yield_heading), "waiting": self.waiting.copy()}

