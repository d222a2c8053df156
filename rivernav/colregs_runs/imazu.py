"""The Imazu encounter set run by a navigator: success, minimum separation and per-encounter compliance.

The cases' geometry lives in `rivernav.scenarios` (`imazu_case`, `open_water`); this module sails a
`HybridNavigator` (any of the kit's configurations) through them in a `RiverEnv` whose traffic holds its
courses exactly (no position noise: the Imazu ships sail straight) and scores each track with
`rivernav.colregs.assess_track`. The rules apply "so as to involve risk of collision" (Rules 7, 14,
15): a target's encounter starts when it is in sensor range on a risk (DCPA under RISK_DCPA_RADII safe
radii, still closing); a target that own ship's earlier manoeuvres already keep clear is no encounter.
Its class is the designed one (`designed_encounters`, from the initial geometry), the same for every
navigator however it was sailing when the target came into range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from rivernav.colregs.compliance import EncounterAssessment, assess_track, assessment_table
from rivernav.colregs.encounters import classify_pair
from rivernav.scenarios import IMAZU, IMAZU_CASES, ImazuCase, ImazuGeometry, imazu_case, open_water


def imazu_env(config=None):
    """A `RiverEnv` for the Imazu set: `config` (default EnvConfig()) with the traffic's position noise off."""
    from rivernav.env import EnvConfig, RiverEnv

    return RiverEnv((config or EnvConfig()).with_settings(obstacle_noise=0.0))


def designed_encounters(case: ImazuCase) -> dict[int, str]:
    """Own ship's class with each target at the start of `case` (own ship heading north)."""
    headings = np.arctan2(case.velocities[:, 1], case.velocities[:, 0])
    return {k: classify_pair(case.start, np.pi / 2, p, h) for k, (p, h) in enumerate(zip(case.positions, headings))}


@dataclass
class ImazuRun:
    """One navigator on one case: the episode and its encounters."""

    case: int
    record: object  # rivernav.hybrid.EpisodeRecord
    encounters: list[EncounterAssessment]
    goal: np.ndarray

    def summary(self) -> dict:
        compliant = sum(a.compliant for a in self.encounters)
        return {"case": self.case, "success": self.record.success, "outcome": self.record.outcome,
                "min_distance": self.record.min_clearance_vessel, "encounters": len(self.encounters),
                "compliant": compliant,
                "compliance": compliant / len(self.encounters) if self.encounters else np.nan,
                "path_length": self.record.path_length, "steps": self.record.steps}


def run_imazu_case(navigator, n: int, seed: int = 0, geometry: ImazuGeometry = IMAZU) -> ImazuRun:
    """Sail `navigator` (a HybridNavigator) through Imazu case `n` and assess every encounter."""
    return run_case(navigator, imazu_case(n, navigator.env.speed, geometry), seed, geometry)


def run_case(navigator, case: ImazuCase, seed: int = 0, geometry: ImazuGeometry = IMAZU) -> ImazuRun:
    """Sail `navigator` through one case (a standard one, or a variant from `imazu_variant`) on open water.

    The first route is planned here (the one `navigate` would plan itself with this seed), so that own
    ship's heading at the start is known: the env starts it along the route's first leg (the straight
    line to the goal for a navigator without a route), and its first step may already alter from it.
    """
    env = navigator.env
    grid = open_water(geometry.map_size, geometry.resolution)
    uses_route = getattr(navigator, "use_path", False)
    route = navigator.plan(grid, case.start, case.goal, seed=seed) if uses_route else None
    record = navigator.navigate(grid, case.start, case.goal, traffic=case.traffic(), seed=seed, route=route)
    targets = np.stack(record.traffic)  # (T+1, K, 2)
    cfg = env.config
    shown = route if route is not None else [case.start, case.goal]
    encounters = assess_track(record.trajectory, targets, cfg.world.step_s, cfg.world.safe_radius_m,
                              cfg.sensing.sensor_range_m,
                              kinds=designed_encounters(case), initial_heading=first_leg_heading(shown))
    return ImazuRun(case.number, record, encounters, case.goal)


def first_leg_heading(route) -> float:
    """Env heading (rad) of a route's first leg: the first point apart from its start."""
    route = np.asarray(route, dtype=float)
    apart = np.flatnonzero(np.hypot(*(route[1:] - route[0]).T) > 1e-9)
    lead = route[1 + apart[0]] - route[0] if len(apart) else np.array([0.0, 1.0])
    return float(np.arctan2(lead[1], lead[0]))


def run_imazu(navigators: dict, cases=None, seed: int = 0, geometry: ImazuGeometry = IMAZU,
              progress: bool = False) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """Every navigator (name -> HybridNavigator) on every case (default all 22).

    Returns (one row per navigator and case, one row per encounter, {(name, case): ImazuRun}).
    """
    cases = list(cases or IMAZU_CASES)
    speed = next(iter(navigators.values())).env.speed if navigators else 3.0
    return _run_all(navigators, [imazu_case(n, speed, geometry) for n in cases], seed, geometry, progress)


def run_imazu_variants(navigators: dict, variants, seed: int = 0, geometry: ImazuGeometry = IMAZU,
                       progress: bool = False) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """Every navigator on every variant (ImazuCase from `rivernav.scenarios.imazu_variants`): the tables of
    `run_imazu` with a `variant` column (the variant's seed); runs keyed (name, case, variant)."""
    return _run_all(navigators, list(variants), seed, geometry, progress)


def _run_all(navigators, cases, seed, geometry, progress):
    from tqdm.auto import tqdm

    runs, rows, encounter_rows = {}, [], []
    jobs = [(name, case) for name in navigators for case in cases]
    for name, case in tqdm(jobs, desc="Imazu", disable=not progress):
        run = run_case(navigators[name], case, seed, geometry)
        key = (name, case.number) if case.variant is None else (name, case.number, case.variant)
        runs[key] = run
        extra = {} if case.variant is None else {"variant": case.variant}
        rows.append({"navigator": name, **run.summary(), **extra})
        table = assessment_table(run.encounters)
        if len(table):
            encounter_rows.append(table.assign(navigator=name, case=case.number, **extra))
    encounters = pd.concat(encounter_rows, ignore_index=True) if encounter_rows else pd.DataFrame()
    return pd.DataFrame(rows), encounters, runs
