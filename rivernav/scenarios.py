"""Traffic scenarios like the paper's Table 2 (head-on, crossing, overtaking, dense traffic) and the
22 Imazu encounter cases on open water (`imazu_case`).

A scenario turns the planned route into initial traffic for `RiverEnv` (`options["traffic"]`): the
scripted encounters put one vessel where it meets ours on the route, holding its course (no re-draws);
"dense" is the training distribution, ten random obstacles near the route. Encounter geometry (our
choice, the paper prints none): the meeting point is `meet_at` metres along the route, reached by
both vessels at the same time when each holds its speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import GridMap

SCENARIOS = ("head_on", "crossing", "overtaking", "dense")


@dataclass(frozen=True)
class Encounter:
    """Where the scripted vessel meets ours; metres and m/s."""

    meet_at: float = 900.0  # m along the route: ~60 steps of sailing, well inside one episode
    lead: float = 250.0  # m ahead of us where the overtaken vessel starts


def _along(route: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent of the route at arc length s (clipped to the route)."""
    seg = np.diff(route, axis=0)
    length = np.hypot(*seg.T)
    arc = np.concatenate(([0.0], np.cumsum(length)))
    s = float(np.clip(s, 0.0, arc[-1] - 1e-6))
    i = int(np.searchsorted(arc, s, side="right") - 1)
    tangent = seg[i] / length[i]
    return route[i] + (s - arc[i]) * tangent, tangent


def route_point(route: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent of `route` at arc length `s` metres (clipped to the route)."""
    return _along(np.asarray(route, dtype=float), s)


def encounter_traffic(kind: str, route: np.ndarray, grid: GridMap, own_speed: float, other_speed: float,
                      geometry: Encounter = Encounter()) -> dict | None:
    """Initial traffic for scenario `kind` on `route`; None for "dense" (the env's random traffic)."""
    if kind not in SCENARIOS:
        raise RivernavError(f"unknown scenario {kind!r}; choose one of {', '.join(SCENARIOS)}")
    if kind == "dense":
        return None
    meet_time = geometry.meet_at / own_speed
    if kind == "overtaking":
        point, tangent = _along(route, geometry.lead)
        return _one(point, tangent * other_speed)
    if kind == "head_on":
        # Starts where it would be, sailing down our route, to meet us at `meet_at`.
        point, tangent = _along(route, geometry.meet_at + other_speed * meet_time)
        return _one(point, -tangent * other_speed)
    meet, tangent = _along(route, geometry.meet_at)
    normal = np.array([-tangent[1], tangent[0]])
    for side in (1.0, -1.0):  # cross from the left if there is water there, else from the right
        start = meet + side * normal * other_speed * meet_time
        if grid.segments_free(start[None], meet[None])[0]:
            return _one(start, -side * normal * other_speed)
    return _one(meet + normal * 2 * grid.resolution, -normal * other_speed)  # a narrow channel: cut across


def _one(position: np.ndarray, velocity: np.ndarray) -> dict:
    return {"positions": position[None].copy(), "velocities": velocity[None].copy(), "redraw": False}


# ----- the Imazu set -------------------------------------------------------------------------------
#: The 22 Imazu (1987) cases as used by Sawada et al. (J. Mar. Sci. Technol. 26, 2021) and in the public
#: MarWaltz/TUD_RL implementation: per case, each target's nautical course (deg, clockwise from north)
#: and whether it is the slow vessel own ship overtakes. Own ship heads north (0 deg). Cases 5 and 8 are
#: the same there (the original varies speeds or distances in one of them); we keep them so.
IMAZU_CASES: dict[int, tuple[tuple[float, bool], ...]] = {
    1: ((180, False),),
    2: ((270, False),),
    3: ((0, True),),
    4: ((45, False),),
    5: ((180, False), (270, False)),
    6: ((350, False), (315, False)),
    7: ((0, True), (315, False)),
    8: ((180, False), (270, False)),
    9: ((330, False), (270, False)),
    10: ((270, False), (15, False)),
    11: ((90, False), (330, False)),
    12: ((180, False), (315, False), (350, False)),
    13: ((180, False), (10, False), (45, False)),
    14: ((350, False), (315, False), (270, False)),
    15: ((0, True), (315, False), (270, False)),
    16: ((45, False), (90, False), (270, False)),
    17: ((0, True), (10, False), (315, False)),
    18: ((225, False), (345, False), (330, False)),
    19: ((15, False), (345, False), (225, False)),
    20: ((0, True), (345, False), (270, False)),
    21: ((345, False), (15, False), (270, False)),
    22: ((0, True), (315, False), (270, False)),
}


@dataclass(frozen=True)
class ImazuGeometry:
    """The kit's scale of the Imazu set. At sea every ship reaches the common point after 25 min; here
    after `time_to_cpa` s, so at 3 m/s own ship starts 900 m short of it and every target at own ship's
    speed 900 m from it: a head-on target comes into the 500 m sensor range ~80 s before the CPA, a
    crossing one at right angles ~120 s before. Distances and times scale together: the geometry
    (bearings, aspects, the order of events) is the sea-scale one."""

    time_to_cpa: float = 300.0  # s; our choice: 60 env steps, a short episode with room to act early
    slow_ratio: float = 0.4  # x own speed for the overtaken target; TUD_RL's propeller 0.7 vs 1.8 rps
    map_size: float = 8000.0  # m, the open-water square (the CPA its centre): no target reaches its edge in an episode
    resolution: float = 25.0  # m per cell, as the bundled river maps


IMAZU = ImazuGeometry()  # the kit's scale


@dataclass(frozen=True)
class ImazuCase:
    """One case at the kit's scale: own start and goal, targets' initial positions and velocities (m, m/s)."""

    number: int
    courses: tuple[float, ...]  # targets' nautical courses, deg
    slow: tuple[bool, ...]
    cpa: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    positions: np.ndarray  # (K, 2)
    velocities: np.ndarray  # (K, 2)
    variant: int | None = None  # the seed of a perturbed variant (`imazu_variant`); None: the standard case

    def traffic(self) -> dict:
        """The env's `options["traffic"]`: every target holds its course (no re-draws)."""
        return {"positions": self.positions.copy(), "velocities": self.velocities.copy(), "redraw": False}


@lru_cache(maxsize=4)
def open_water(size: float = ImazuGeometry.map_size, resolution: float = ImazuGeometry.resolution) -> GridMap:
    """A square of water with no land inside (the map's edge counts as land) and no current:
    without a default start and goal it has no upstream, so the env's current is still water."""
    cells = int(round(size / resolution))
    if cells < 4:
        raise RivernavError(f"open water needs at least 4 cells a side; size {size} m at {resolution} m is {cells}")
    return GridMap(np.zeros((cells, cells), dtype=bool), resolution, name="open_water",
                   provenance={"source": "synthetic: rivernav.scenarios.open_water", "licence": "MIT"})


def imazu_case(n: int, own_speed: float = 3.0, geometry: ImazuGeometry = IMAZU) -> ImazuCase:
    """Imazu case `n` (1-22): every ship sailing straight would reach the map's centre after `time_to_cpa` s.

    Own ship starts south of the centre heading north, its goal as far north of it; the slow target
    sails at `slow_ratio` x own speed, the others at own speed.
    """
    if n not in IMAZU_CASES:
        raise RivernavError(f"Imazu case must be 1-22, got {n!r}")
    if own_speed <= 0:
        raise RivernavError(f"own_speed must be > 0 m/s, got {own_speed}")
    courses = np.array([c for c, _ in IMAZU_CASES[n]], dtype=float)
    slow = tuple(bool(s) for _, s in IMAZU_CASES[n])
    speeds = own_speed * np.where(slow, geometry.slow_ratio, 1.0)
    heading = np.deg2rad(90.0 - courses)  # env convention: counter-clockwise from east
    velocities = speeds[:, None] * np.column_stack((np.cos(heading), np.sin(heading)))
    cpa = np.full(2, geometry.map_size / 2)
    reach = own_speed * geometry.time_to_cpa
    return ImazuCase(number=n, courses=tuple(courses), slow=slow, cpa=cpa,
                     start=cpa - [0.0, reach], goal=cpa + [0.0, reach],
                     positions=cpa - velocities * geometry.time_to_cpa, velocities=velocities)


# ----- perturbed variants of the Imazu set (a held-out encounter set) --------------------------------
@dataclass(frozen=True)
class ImazuPerturbation:
    """How far a variant moves each target from its Imazu geometry (uniform draws, each target apart).

    Our choice: wide enough that no variant repeats a standard case (the courses move by up to the
    head-on sector's width and more, the meeting is no longer common to all ships), small enough that
    each target keeps its kind of encounter in most variants (the class is read again from the variant).
    """

    course_deg: float = 12.0  # +- deg on the target's course
    speed_ratio: tuple[float, float] = (0.7, 1.3)  # x own speed, for a target at own speed
    slow_ratio: tuple[float, float] = (0.25, 0.55)  # x own speed, for the slow (overtaken) target
    time_ratio: tuple[float, float] = (0.8, 1.2)  # x time_to_cpa: when it would reach its closest point
    miss_distance: float = 60.0  # +- m: how far off the common point its track passes (sideways)
    min_start_distance: float = 200.0  # m: every ship starts at least this far from each other (else drawn again)


PERTURBATION = ImazuPerturbation()
#: Seeds of the variants: the tuning set draws from TUNING_VARIANT_SEEDS, the held-out set from
#: HELD_OUT_VARIANT_SEEDS; the two never overlap, and no navigator setting is tuned on the held-out ones.
TUNING_VARIANT_SEEDS = range(0, 1_000)
HELD_OUT_VARIANT_SEEDS = range(1_000_000, 1_001_000)


def imazu_variant(n: int, seed: int, own_speed: float = 3.0, geometry: ImazuGeometry = IMAZU,
                  perturbation: ImazuPerturbation = PERTURBATION) -> ImazuCase:
    """Imazu case `n` with every target's course, speed, timing and miss distance drawn around its
    standard values (`perturbation`) from `numpy.random.default_rng([seed, n])`: one seed, one variant.

    Own ship is the standard case's (south of the centre heading north, goal as far north). Each target
    would pass, sailing straight, `miss` m sideways of the centre after `time_ratio` x `time_to_cpa` s.
    """
    base = imazu_case(n, own_speed, geometry)
    if not (isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0):
        raise RivernavError(f"a variant's seed must be a whole number >= 0, got {seed!r}")
    rng = np.random.default_rng([int(seed), int(n)])
    for _ in range(1000):  # redraw while two ships start too close: a variant is an encounter, not a collision
        courses, positions, velocities = _perturbed_targets(base, rng, own_speed, geometry, perturbation)
        ships = np.vstack((base.start, positions))
        gaps = np.hypot(*(ships[:, None] - ships[None]).transpose(2, 0, 1))
        if gaps[np.triu_indices(len(ships), 1)].min() >= perturbation.min_start_distance:
            break
    else:
        raise RivernavError(f"no variant of Imazu case {n} keeps its ships {perturbation.min_start_distance:g} m "
                            "apart at the start; lower ImazuPerturbation.min_start_distance")
    return ImazuCase(number=n, courses=tuple(float(c) for c in np.mod(courses, 360.0)), slow=base.slow,
                     cpa=base.cpa, start=base.start, goal=base.goal, positions=positions, velocities=velocities,
                     variant=int(seed))


def _perturbed_targets(base: ImazuCase, rng, own_speed: float, geometry: ImazuGeometry,
                       perturbation: ImazuPerturbation):
    """One draw of (courses deg, positions (K, 2) m, velocities (K, 2) m/s) around `base`'s targets."""
    k = len(base.courses)
    courses = np.asarray(base.courses) + rng.uniform(-perturbation.course_deg, perturbation.course_deg, k)
    ratio = np.where(base.slow, rng.uniform(*perturbation.slow_ratio, k), rng.uniform(*perturbation.speed_ratio, k))
    time = geometry.time_to_cpa * rng.uniform(*perturbation.time_ratio, k)
    miss = rng.uniform(-perturbation.miss_distance, perturbation.miss_distance, k)
    heading = np.deg2rad(90.0 - courses)
    direction = np.column_stack((np.cos(heading), np.sin(heading)))
    velocities = own_speed * ratio[:, None] * direction
    normal = np.column_stack((-direction[:, 1], direction[:, 0]))
    return courses, base.cpa + miss[:, None] * normal - velocities * time[:, None], velocities


def imazu_variants(seeds, cases=None, **kw) -> list[ImazuCase]:
    """One variant of each case in `cases` (default all 22) per seed, seed-major."""
    cases = list(cases or IMAZU_CASES)
    return [imazu_variant(n, int(seed), **kw) for seed in seeds for n in cases]
