"""The 22 Imazu cases as encounter specs, and their variants: mirrored, rotated, speed-scaled, own start
shifted, and combinations of these.

Every variant starts from `rivernav.scenarios.imazu_case` (the kit's scale: all ships at the common point,
the map's centre, after 300 s) and applies, in this order:

- speed: every target's velocity x `speed_factor`; each still reaches the common point at the same time
  (it starts `speed_factor` x as far from it), so the encounter stays one;
- shift: own start and goal moved `shift_m` along its track (positive: toward the goal, so own ship comes
  early; the episode keeps its length); a variant is kept only if some target still passes within
  REAL_DCPA_M and none starts within MIN_OWN_START_DISTANCE_M of own ship (else the shift is drawn again);
- mirror: the scene flipped east-west about the common point (a target crossing from starboard now
  crosses from port; courses c -> 360 - c);
- rotation: the whole scene turned `rotation_deg` clockwise about the common point, so own ship heads
  `rotation_deg` instead of north (the relative geometry, and so every class, is unchanged).

As in Imazu's set every target sails straight: a target that is the give-way vessel to own ship (read
from its own bridge when the two first come within sensor range) is labelled "no-give-way", the others
"hold"; the motion is the same.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rivernav.colregs import ROLE
from rivernav.encounters.maps import MapSpec
from rivernav.encounters.spec import REAL_DCPA_M, EncounterSpec, TargetSpec
from rivernav.env.scripted_traffic import HOLD, NO_GIVE_WAY, Behaviour
from rivernav.errors import RivernavError
from rivernav.scenarios import IMAZU, imazu_case

#: Speed factors of the speed family (issue 22: targets x0.6 and x1.5).
SPEED_FACTORS = (0.6, 1.5)
#: m, the size of an own-start shift along track (issue 22: 150-300 m), drawn either way.
SHIFT_RANGE_M = (150.0, 300.0)
#: deg. Rotations are drawn inside 25 deg sectors every 30 deg from 15 deg (so at least 15 deg from north,
#: a real turn): the tuning set's from the even sectors, the evaluation set's from the odd ones, so a tuning
#: rotation is never within 5 deg of an evaluation one.
ROTATION_FIRST_DEG, ROTATION_SECTOR_DEG, ROTATION_WIDTH_DEG = 15.0, 30.0, 25.0
ROTATION_SECTORS = 11  # 15-40, 45-70, ..., 315-340 deg
#: m. A shifted variant keeps every target at least this far from own ship's start (else the shift is drawn
#: again). Our choice: 3 safe radii (WorldConfig.safe_radius_m 50 m), just under the canonical set's own closest
#: start (157 m, cases 6, 12-14 and 17, where a target converges at 10 deg at own speed).
MIN_OWN_START_DISTANCE_M = 150.0
#: Redraws of a shift before giving up (a shift that leaves no target on a risk of collision is redrawn).
SHIFT_ATTEMPTS = 200
POSITION_DECIMALS, VELOCITY_DECIMALS, ANGLE_DECIMALS = 3, 6, 6  # stored precision: mm, um/s, micro-degrees


def _round(a, decimals: int):
    return tuple(float(x) for x in np.round(np.asarray(a, dtype=float), decimals))


def _rotate(points: np.ndarray, centre: np.ndarray, clockwise_deg: float) -> np.ndarray:
    angle = -np.deg2rad(clockwise_deg)
    c, s = np.cos(angle), np.sin(angle)
    d = np.asarray(points, dtype=float) - centre
    return centre + d @ np.array([[c, s], [-s, c]])


def _rotate_vectors(vectors: np.ndarray, clockwise_deg: float) -> np.ndarray:
    return _rotate(vectors, np.zeros(2), clockwise_deg)


def labelled(spec: EncounterSpec) -> EncounterSpec:
    """`spec` with each target's class (`EncounterSpec.sighted_classes`) and label: "no-give-way" if the
    target is the give-way vessel to own ship (from its bridge) and holds course, else "hold"."""
    mine, theirs, _ = spec.sighted_classes()
    targets = tuple(replace(t, behaviour=Behaviour(NO_GIVE_WAY if ROLE[their] == "give-way" else HOLD), encounter=own)
                    for t, own, their in zip(spec.targets, mine, theirs))
    return replace(spec, targets=targets)


def imazu_spec(n: int, set_name: str, family: str, index: int, speed_factor: float = 1.0, shift_m: float = 0.0,
               mirrored: bool = False, rotation_deg: float = 0.0, own_speed: float = 3.0,
               extra_params: tuple = ()) -> EncounterSpec:
    """Imazu case `n` transformed as the module says; `index` numbers it inside its family and set."""
    case = imazu_case(n, own_speed)
    cpa, t = case.cpa, IMAZU.time_to_cpa
    velocities = case.velocities * speed_factor
    positions = cpa - velocities * t
    direction = (case.goal - case.start) / np.hypot(*(case.goal - case.start))
    start, goal = case.start + shift_m * direction, case.goal + shift_m * direction
    course = 0.0
    if mirrored:
        positions, velocities = np.column_stack((2 * cpa[0] - positions[:, 0], positions[:, 1])), \
            velocities * [-1.0, 1.0]
        start, goal = np.array([2 * cpa[0] - start[0], start[1]]), np.array([2 * cpa[0] - goal[0], goal[1]])
    if rotation_deg:
        positions, velocities = _rotate(positions, cpa, rotation_deg), _rotate_vectors(velocities, rotation_deg)
        start, goal = _rotate(start[None], cpa, rotation_deg)[0], _rotate(goal[None], cpa, rotation_deg)[0]
        course = rotation_deg
    start, goal = _round(start, POSITION_DECIMALS), _round(goal, POSITION_DECIMALS)
    targets = tuple(TargetSpec(_round(p, POSITION_DECIMALS), _round(v, VELOCITY_DECIMALS))
                    for p, v in zip(positions, velocities))
    params = (("case", int(n)), ("speed_factor", float(speed_factor)), ("shift_m", float(shift_m)),
              ("mirrored", bool(mirrored)), ("rotation_deg", float(rotation_deg)), *extra_params)
    tag = "E" if set_name == "evaluation" else "T"
    return labelled(EncounterSpec(id=f"{tag}-{family}-{index:03d}", set=set_name, family=family, map=MapSpec(),
                                  start=start, goal=goal, course_deg=round(float(course), ANGLE_DECIMALS),
                                  speed_mps=float(own_speed), targets=targets, params=params))


def shift_sign(n: int, set_name: str) -> float:
    """The direction of case `n`'s shifts in `set_name`: the two sets shift each case opposite ways
    (tuning: own ship early in even cases, late in odd ones), so they never share a shifted case."""
    return 1.0 if (n % 2 == 0) == (set_name == "tuning") else -1.0


def drawn_shift(n: int, rng: np.random.Generator, **kw) -> tuple[float, EncounterSpec]:
    """A shift of SHIFT_RANGE_M in the set's direction (`shift_sign`), drawn again until some target still
    meets own ship; and its spec (`kw`: imazu_spec's settings, set_name among them)."""
    for _ in range(SHIFT_ATTEMPTS):
        shift = round(float(shift_sign(n, kw["set_name"]) * rng.uniform(*SHIFT_RANGE_M)), 1)
        spec = imazu_spec(n, shift_m=shift, **kw)
        if spec.is_real() and start_distance(spec) >= MIN_OWN_START_DISTANCE_M:
            return shift, spec
    raise RivernavError(f"no own-start shift in +-{SHIFT_RANGE_M} m keeps Imazu case {n} an encounter "
                        f"(DCPA < {REAL_DCPA_M:g} m, no target within {MIN_OWN_START_DISTANCE_M:g} m of own "
                        "start); narrow SHIFT_RANGE_M")


def start_distance(spec: EncounterSpec) -> float:
    """m, from own ship's start to the nearest target's."""
    return float(min(np.hypot(*(np.asarray(t.position) - spec.start)) for t in spec.targets))


def drawn_rotation(rng: np.random.Generator, set_name: str) -> float:
    """A rotation (deg) from one of `set_name`'s sectors (see ROTATION_SECTORS)."""
    sectors = np.arange(0 if set_name == "tuning" else 1, ROTATION_SECTORS, 2)
    low = ROTATION_FIRST_DEG + ROTATION_SECTOR_DEG * int(rng.choice(sectors))
    return round(float(rng.uniform(low, low + ROTATION_WIDTH_DEG)), 1)
