"""Claim 1 over many routes: MEO-BIT*'s energy against BIT*'s shortest route, per start-goal pair, on the engine.

A cell is one map and one mean current; its seeds are start-goal pairs, drawn as the environment draws
an episode's start and goal (`rivernav.study.navigation_runs.episode_routes`, the DQN's evaluation seeds: a
few km apart on one water body), the same pairs at every current of a map. Per pair, MEO-BIT* minimises
`EnergyCost` and BIT* (the same algorithm) minimises length, both seeded by the pair and given the same
counted work (`batches`); both routes are scored with the same `EnergyCost`. The saving is
1 - E(MEO-BIT*) / E(BIT*), in %: paired, so the route's own length and the current cancel out. The named
energy sweeps are `rivernav.study.named_sweeps.ENERGY_SWEEPS`; `saving_summary` reads a table by the sign
test (`rivernav.stats.sign_test`) for claim 1's rule (`rivernav.study.claims.energy_verdict`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pandas as pd

from rivernav.errors import RivernavError, is_count
from rivernav.stats import sign_test
from rivernav.sweeps.engine import CAP_BOUND, Cell, RunOptions, canonical, run_cells


@dataclass(frozen=True)
class EnergySweep:
    """Start-goal pairs on `maps` at each of `currents` (m/s): `pairs` per map, `batches` per plan."""

    name: str
    maps: tuple[str, ...]
    currents: tuple[float, ...]
    pairs: int
    batches: int = 20
    clearance: float = 50.0  # m from land, as the navigation experiments plan
    per_task: int = 5

    def __post_init__(self):
        for name in ("pairs", "batches", "per_task"):
            if not is_count(getattr(self, name), least=1):
                raise RivernavError(f"energy sweep {self.name!r}: {name} must be a whole number >= 1, "
                                    f"got {getattr(self, name)!r}")
        if not self.maps or not self.currents:
            raise RivernavError(f"energy sweep {self.name!r}: give at least one map and one current")
        canonical([list(self.maps), list(self.currents)])

    def cells(self) -> list[Cell]:
        from rivernav.dqn.evaluation import evaluation_seeds

        seeds = tuple(evaluation_seeds(self.pairs))
        return [Cell({"map_name": m, "mean_current": float(c), "batches": self.batches, "clearance": self.clearance},
                     seeds) for m in self.maps for c in self.currents]


def energy_task(condition: dict, seeds: tuple[int, ...]) -> list[dict]:
    """One row per pair: both routes' energy and length, and MEO-BIT*'s saving in %."""
    from rivernav.energy import EnergyCost, LengthCost
    from rivernav.env import EnvConfig, RiverEnv, WorldConfig
    from rivernav.flow import flow_for
    from rivernav.maps import load_map
    from rivernav.planning import Budget, PlanningProblem
    from rivernav.planning.registry import PLANNERS
    from rivernav.study.navigation_runs import episode_routes

    grid = load_map(condition["map_name"])
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name=condition["map_name"])))
    energy = EnergyCost(flow_for(grid, condition["mean_current"]))
    budget = Budget(batches=condition["batches"], seconds=600.0)  # the seconds only cap a stall
    rows = []
    for seed, start, goal in episode_routes(grid, seeds, env):
        row = {"seed": seed, "start_x": float(start[0]), "start_y": float(start[1]), "goal_x": float(goal[0]),
               "goal_y": float(goal[1]), CAP_BOUND: False}
        for key, cost in (("meo-bitstar", energy), ("bitstar", LengthCost())):
            problem = PlanningProblem(grid, tuple(start), tuple(goal), cost=cost, clearance=condition["clearance"])
            result = PLANNERS[key].make(seed).plan(problem, budget)
            row[CAP_BOUND] = row[CAP_BOUND] or result.extra.get("stopped") == "seconds"  # then: load-dependent
            name = "meo" if key == "meo-bitstar" else "bit"
            row[f"{name}_energy_MJ"] = energy.path_cost(result.path) / 1e6 if result.solved else np.nan
            row[f"{name}_length_m"] = LengthCost().path_cost(result.path) if result.solved else np.nan
        row["saving_pct"] = 100 * (1 - row["meo_energy_MJ"] / row["bit_energy_MJ"])
        rows.append({k: (float(v) if isinstance(v, np.floating) else v) for k, v in row.items()})
    return rows


def run_energy_sweep(sweep: EnergySweep, folder: str | os.PathLike, *, scheduler: str | None = None,
                     n_workers: int = 2, client=None, progress: bool = True) -> pd.DataFrame:
    """One row per (map, current, pair); cells cached in `folder`, on a local cluster or `scheduler`."""
    cells = sweep.cells()
    how = RunOptions(scheduler=scheduler, n_workers=n_workers, client=client, progress=progress)
    results = run_cells(energy_task, {"kind": "energy"}, cells, folder, per_task=sweep.per_task, desc=sweep.name,
                        how=how)
    return pd.DataFrame([{"map": cell.condition["map_name"], "mean_current": cell.condition["mean_current"], **row}
                         for cell, rows in zip(cells, results) for row in rows])


def saving_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per (map, current): pairs, the saving's quartiles, and the sign test of pairs saved against pairs lost.

    sign_p: two-sided binomial test of `saved` against `lost` at 1/2 (pairs where both routes cost the same,
    or a planner found none, count for neither side).
    """
    rows = []
    for (map_name, current), group in table.groupby(["map", "mean_current"], sort=False):
        saving = group.saving_pct.dropna()
        saved, lost = int((saving > 0).sum()), int((saving < 0).sum())
        p = sign_test(saved, lost)
        rows.append({"map": map_name, "mean_current": current, "pairs": len(saving), "q1 %": saving.quantile(0.25),
                     "median %": saving.median(), "q3 %": saving.quantile(0.75), "saved": saved, "lost": lost,
                     "sign_p": p})
    return pd.DataFrame(rows)
