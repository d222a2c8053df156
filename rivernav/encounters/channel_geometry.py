"""Channel encounters' geometry: a drawn channel, own ship on its centre line, targets along it or across it.

Along the channel (head-on, overtaking, being overtaken) a target sails the channel's axis on a lane offset
by the miss distance, meeting own ship at TCPA; across it (crossing) a ferry leaves one bank
FERRY_BANK_CLEARANCE_M off it, its course within FERRY_ANGLE_DEG of straight across, and its TCPA is its
time to own ship's track. A target whose straight track leaves the water (keeping TRACK_CLEARANCE_M off
the banks) before its encounter is over is drawn again: in a bent channel, encounters lie within one reach.
"""

from __future__ import annotations

import numpy as np

from rivernav.colregs import GIVE_WAY, HEAD_ON, STAND_ON
from rivernav.encounters import generator as g
from rivernav.encounters.maps import CHANNEL, MapSpec

CHANNEL_WIDTHS_M = (300.0, 350.0, 400.0, 450.0, 500.0, 550.0, 600.0)  # issue 22: 300-600 m of water
CHANNEL_BENDS_DEG = (0.0, 0.0, 20.0, 30.0, 40.0)  # our choice: 40 % straight, the rest bent either way
CHANNEL_LEGS_M = (3000.0, 3000.0)  # our choice: room for a 2 km encounter in one reach
END_MARGIN_M = 300.0  # own route keeps this far from the channel's ends
TRACK_CLEARANCE_M = 25.0  # m, one cell: a target's track stays off the banks
FERRY_SPEED_RATIO = (0.3,
                     0.7)  # x own speed (the fairway traffic's ferries sail at 0.6, FairwayTraffic.ferry_speed_ratio)
FERRY_ANGLE_DEG = 30.0  # a ferry's course off straight across, either way (our choice)
FERRY_BANK_CLEARANCE_M = 50.0  # m, a ferry starts this far off its bank (EpisodeConfig.clearance_m)
FERRY_MIN_TCPA_S = 90.0  # s, our choice: 18 steps for own ship to see and act on a ferry leaving the bank
TARGET_ATTEMPTS = 100


def draw_channel(rng) -> MapSpec:
    width = float(rng.choice(CHANNEL_WIDTHS_M))
    bend = float(rng.choice(CHANNEL_BENDS_DEG) * rng.choice([-1.0, 1.0])) + 0.0  # + 0.0: no -0.0 in the file
    return MapSpec(kind=CHANNEL, width_m=width, legs_m=CHANNEL_LEGS_M, bend_deg=bend,
                   course_deg=round(float(rng.uniform(0.0, 360.0)), 1))


def course_at(spec: MapSpec, arc: float) -> float:
    """Nautical course (deg) of the channel's centre line at arc length `arc` m."""
    _, tangent = spec.point_at(arc)
    return float(np.mod(90.0 - np.rad2deg(np.arctan2(tangent[0, 1], tangent[0, 0])), 360.0))


def route(spec: MapSpec, s0: float, s_goal: float) -> tuple:
    """Own ship's nominal track: the centre line from arc `s0` to `s_goal` (through the bend if it lies between)."""
    arcs = [s0, *([spec.legs_m[0]] if s0 < spec.legs_m[0] < s_goal else []), s_goal]
    points, _ = spec.point_at(arcs)
    return tuple(g._r(p, "position") for p in points)


def _clear(spec: MapSpec, start, end) -> bool:
    grid = spec.grid()
    return bool(grid.is_free(np.asarray(start)[None], TRACK_CLEARANCE_M)[0]
                and grid.segments_free(np.asarray(start)[None], np.asarray(end)[None], TRACK_CLEARANCE_M)[0])


def _along(rng, spec: MapSpec, cls: str, s0: float, own_speed: float):
    t = rng.uniform(*g.TCPA_RANGE_S)
    speed = rng.uniform(*g.SPEED_RATIO[cls]) * own_speed
    miss = rng.uniform(-g.MISS_MAX_M, g.MISS_MAX_M)
    meet, tangent = (a[0] for a in spec.point_at(s0 + own_speed * t))
    velocity = (-tangent if cls == HEAD_ON else tangent) * speed
    start = g._missed(meet - velocity * t, velocity, tangent * own_speed, miss)
    if not _clear(spec, start, start + velocity * (t + g.POST_CPA_S)):
        return None
    return start, velocity, t, "along"


def _ferry(rng, spec: MapSpec, cls: str, s0: float, own_speed: float):
    speed = rng.uniform(*FERRY_SPEED_RATIO) * own_speed
    phi = np.deg2rad(rng.uniform(-FERRY_ANGLE_DEG, FERRY_ANGLE_DEG))
    miss = rng.uniform(-g.MISS_MAX_M, g.MISS_MAX_M)
    d = (spec.width_m / 2 - FERRY_BANK_CLEARANCE_M) / np.cos(phi)
    t = d / speed
    if t < FERRY_MIN_TCPA_S:
        return None
    meet, tangent = (a[0] for a in spec.point_at(s0 + own_speed * t))
    port = np.array([-tangent[1], tangent[0]])  # own ship's port side (left of its course)
    across = port if cls == GIVE_WAY else -port  # from starboard to port: own ship gives way
    direction = np.cos(phi) * across + np.sin(phi) * tangent
    velocity = direction * speed
    start = g._missed(meet - direction * d, velocity, tangent * own_speed, miss)
    if not _clear(spec, start, start + direction * 2 * d):
        return None
    return start, velocity, t, "ferry"


def draw_targets(rng, spec: MapSpec, classes, own_speed: float):
    """(own start arc, [(position, velocity)], [tcpa], [context]) for `classes`, or None to draw a new channel."""
    total = sum(spec.legs_m)
    s0 = rng.uniform(END_MARGIN_M, total - END_MARGIN_M - own_speed * (g.TCPA_RANGE_S[1] + g.POST_CPA_S))
    own = spec.point_at(s0)[0][0]
    placed, tcpas, contexts = [], [], []
    for cls in classes:
        found = None
        for _ in range(TARGET_ATTEMPTS):
            found = (_ferry if cls in (GIVE_WAY, STAND_ON) else _along)(rng, spec, cls, s0, own_speed)
            if found is not None and g._far_enough(found[0], [own, *[p for p, _ in placed]]):
                break
            found = None
        if found is None:
            return None
        placed.append(found[:2])
        tcpas.append(found[2])
        contexts.append(found[3])
    return s0, placed, tcpas, contexts
