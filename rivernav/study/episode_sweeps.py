"""Navigation sweeps: a grid of conditions (navigator x traffic x map x ...), seeded episodes per cell.

A setting is `navigator` (a name of `rivernav.navigation.NAVIGATORS`: the paper's three, the ablations
that make the comparison fair, the rule-aware hybrid), any flat env setting (`rivernav.env.config.FLAT_SETTINGS`:
`n_obstacles`, `obstacle_speed_ratio`, `mean_current`, `map_name`, `traffic` as a dict, ...) or any `NavigatorConfig`
field (`vessel_stop_radii`, `land_stop_m`, `plan_batches`, ...). Each episode is the navigator's `navigate` on
the DQN's evaluation seeds (held out from training and tuning) from one global plan that every
navigator of the cell's map and current shares, as `run_navigation_comparison` does; the plans are
seeded by the episode. MEO-BIT* plans with one thread and counted batches, so an episode is the same
on any worker under any load.

A sweep can also name `regimes`: labelled groups of settings, each crossed with the grid.
"""

from __future__ import annotations

import hashlib
import itertools
import os
from dataclasses import dataclass, field, fields
from functools import lru_cache, partial
from pathlib import Path

import numpy as np
import pandas as pd

from rivernav.env.config import FLAT_SETTINGS, EnvConfig
from rivernav.errors import RivernavError, is_count
from rivernav.hybrid import HybridNavigator, NavigatorConfig
from rivernav.navigation import (  # noqa: F401
    ABLATIONS,
    COMPARED,
    PAPER_NAVIGATORS,
    flat_q_values,
    make_navigator,
    navigator_entry,
    shielded_follower,
)
from rivernav.planning.caps import CapWatch, watch_caps  # noqa: F401 (CapWatch: benchmarks/plan_caps.py)
from rivernav.sweeps.engine import Cell, RunOptions, canonical, run_cells

NAVIGATORS = COMPARED  # the navigators claim 3's sweeps compare; a sweep may name any of rivernav.navigation's
ENV_SETTINGS = frozenset(FLAT_SETTINGS)  # the env's flat settings (rivernav.env.config maps each to its field)
NAVIGATOR_SETTINGS = frozenset(f.name for f in fields(NavigatorConfig))
SETTINGS = frozenset({"navigator"}) | ENV_SETTINGS | NAVIGATOR_SETTINGS
assert not ENV_SETTINGS & NAVIGATOR_SETTINGS, "a setting name must say which config it sets"
SKIPPED = ("decision_latency",)  # wall time: differs run to run, so it stays out of the table


@dataclass(frozen=True)
class EpisodeSweep:
    """A grid of conditions and how many episodes each cell sails.

    grid: setting -> list of values; the cells are every combination, the first setting varying slowest.
    fixed: settings every cell shares. episodes: per cell, the first `episodes` evaluation seeds.
    regimes: label -> settings; each regime is crossed with the grid (none: the grid alone), and the
    table's `regime` column names it. A setting is in at most one of grid, fixed and the regimes.
    per_task: episodes per Dask task. agent: a DQN checkpoint (None: the shipped agent).
    """

    name: str
    grid: dict
    episodes: int
    fixed: dict = field(default_factory=dict)
    per_task: int = 5
    agent: str | None = None
    regimes: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.grid, dict) or not self.grid:
            raise RivernavError(f"sweep {self.name!r}: grid must be a dict of setting -> list of values")
        if not isinstance(self.regimes, dict) or not all(isinstance(r, dict) for r in self.regimes.values()):
            raise RivernavError(f"sweep {self.name!r}: regimes must be a dict of label -> dict of settings")
        for key in [*self.grid, *self.fixed, *(k for r in self.regimes.values() for k in r)]:
            if key not in SETTINGS:
                raise RivernavError(f"sweep {self.name!r}: unknown setting {key!r}; a setting is 'navigator', an "
                                    f"flat env setting (rivernav.env.config.FLAT_SETTINGS) or a NavigatorConfig field")
        for key, values in self.grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise RivernavError(f"sweep {self.name!r}: grid[{key!r}] must be a non-empty list, got {values!r}")
        if both := set(self.grid) & set(self.fixed):
            raise RivernavError(f"sweep {self.name!r}: {sorted(both)} both in grid and fixed; keep one")
        for label, settings in self.regimes.items():
            if both := set(settings) & (set(self.grid) | set(self.fixed)):
                raise RivernavError(f"sweep {self.name!r}: regime {label!r} sets {sorted(both)}, which the grid or "
                                    f"fixed settings set too; keep one")
        for name in ("episodes", "per_task"):
            value = getattr(self, name)
            if not is_count(value, least=1):
                raise RivernavError(f"sweep {self.name!r}: {name} must be a whole number >= 1, got {value!r}")
        canonical([self.grid, self.fixed, self.regimes])  # JSON values only: they are hashed and stored
        for condition in self.conditions():
            split_settings(condition)  # bad values fail here, before any cluster starts

    def conditions(self) -> list[dict]:
        """Every cell's settings: the regimes in order (slowest), then the grid's combinations."""
        return [settings for _, settings in self.labelled_conditions()]

    def labelled_conditions(self) -> list[tuple[str | None, dict]]:
        """(regime label or None, settings) of every cell, in cell order."""
        keys = list(self.grid)
        combos = [dict(zip(keys, values)) for values in itertools.product(*self.grid.values())]
        regimes = self.regimes.items() if self.regimes else [(None, {})]
        return [(label, {**self.fixed, **settings, **combo}) for label, settings in regimes for combo in combos]

    def cells(self) -> list[Cell]:
        from rivernav.dqn.evaluation import evaluation_seeds

        seeds = tuple(evaluation_seeds(self.episodes))
        return [Cell(condition, seeds) for condition in self.conditions()]

    def columns(self) -> list[str]:
        """The settings that tell the table's cells apart: `regime` (if any), each regime's settings, the grid."""
        regime_keys = list(dict.fromkeys(k for r in self.regimes.values() for k in r))
        return (["regime"] if self.regimes else []) + regime_keys + list(self.grid)

    @property
    def size(self) -> int:
        """Episodes in the whole sweep."""
        return len(self.conditions()) * self.episodes


def split_settings(condition: dict) -> tuple[str, EnvConfig, NavigatorConfig]:
    """(navigator name, EnvConfig, NavigatorConfig) of one condition; a bad value is a RivernavError."""
    settings = dict(condition)
    navigator = settings.pop("navigator", "hybrid")
    navigator_entry(navigator)  # an unknown name: a RivernavError listing the known ones
    try:
        env = EnvConfig.from_settings({k: v for k, v in settings.items() if k in ENV_SETTINGS})
        nav = NavigatorConfig(**{k: v for k, v in settings.items() if k in NAVIGATOR_SETTINGS})
    except TypeError as exc:
        raise RivernavError(f"condition {condition}: {exc}") from exc
    return navigator, env, nav


def agent_identity(agent: str | None) -> dict:
    """The checkpoint's path (relative to the kit when inside it) and content hash: part of every cell's key."""
    from rivernav.study.profiles import ROOT, shipped_agent_path

    path = Path(agent) if agent else shipped_agent_path()
    if not path.is_file():
        raise RivernavError(f"DQN checkpoint {path} not found; give an existing .pt file (default: the shipped agent)")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    resolved = path.resolve()
    shown = resolved.relative_to(ROOT) if resolved.is_relative_to(ROOT) else resolved
    return {"path": str(shown), "sha256": digest}


@lru_cache(maxsize=4)
def _load_agent(path: str):
    from rivernav.dqn.agent import DQNAgent
    from rivernav.study.profiles import ROOT

    return DQNAgent.load(ROOT / path)  # an absolute path stays absolute


def one_thread_planner(seed: int = 0):
    """MEO-BIT* on the calling thread only: a worker process has one core. The same routes as two threads
    (MEO-BIT*'s chunks write disjoint rows), seeded by the episode as ever."""
    from rivernav.planning import MEOBITStar

    return MEOBITStar(seed=seed, workers=1)


class SingleThreadNavigator(HybridNavigator):
    """A `HybridNavigator` whose MEO-BIT* works on the calling thread only (`one_thread_planner`)."""

    def planner(self, seed: int = 0):
        return one_thread_planner(seed)


def on_one_thread(navigator):
    """`navigator` (any `rivernav.navigation.Navigator`) planning with `one_thread_planner`."""
    navigator.planner = one_thread_planner
    return navigator


def _navigator(name: str, agent_path: str, env, config: NavigatorConfig):
    """The registry's navigator `name` on `env`, with `config`, planning on one thread; the DQN is loaded
    only for a navigator that steers with it."""
    agent = _load_agent(agent_path) if navigator_entry(name).uses_agent else None
    return on_one_thread(make_navigator(name, agent, env, config=config))


_PLANS: dict = {}  # per worker process: the episode's global plan, by everything that decides it


def _shared_plan(navigator, grid, start, goal, seed: int):
    """(route, whether a wall-clock cap bound it) of the episode's first plan (seeded by the episode), made once
    per process for every navigator and condition that shares it."""
    env, cfg = navigator.env.config, navigator.config
    key = (grid.name, env.world.mean_current_m_s, env.episode.clearance_m, cfg.energy_cost, cfg.plan_batches,
           cfg.plan_cap_s,
           tuple(start), tuple(goal), seed)
    if key not in _PLANS:
        if len(_PLANS) > 512:
            _PLANS.clear()
        before = navigator.caps_bound
        route = navigator.plan(grid, start, goal, seed=seed)
        _PLANS[key] = route, navigator.caps_bound > before
    return _PLANS[key]


def sweep_routes(grid, seeds, env) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(seed, start, goal) per episode: as the env draws them, or on the fairway's centreline among fairway
    traffic (whose vessels keep to the fairway, so a route off it would meet none of them), as notebook 10."""
    from rivernav.colregs_runs.traffic_runs import fairway_routes
    from rivernav.study.navigation_runs import episode_routes

    if env.config.traffic.model.keeps_to_fairway:
        return fairway_routes(grid, seeds, clearance=env.config.episode.clearance_m)
    return episode_routes(grid, seeds, env)


def episode_task(condition: dict, seeds: tuple[int, ...], agent: str) -> list[dict]:
    """The episodes of one task: one row per seed, the episode's summary without wall times, and `cap_bound`:
    whether a wall-clock cap stopped one of its plans (then the row depends on load; the engine does not cache
    its cell)."""
    from rivernav.env import RiverEnv
    from rivernav.maps import load_map
    from rivernav.sweeps.engine import CAP_BOUND

    name, env_config, nav_config = split_settings(condition)
    env = RiverEnv(env_config)
    grid = load_map(env_config.world.map_name)
    navigator = watch_caps(_navigator(name, agent, env, nav_config))
    rows = []
    for seed, start, goal in sweep_routes(grid, seeds, env):
        route, capped = _shared_plan(navigator, grid, start, goal, seed)
        if route is None:
            rows.append({"seed": seed, "success": False, "outcome": "no plan", CAP_BOUND: capped})
            continue
        before = navigator.caps_bound
        summary = navigator.navigate(grid, start, goal, seed=seed, route=route).summary()
        rows.append({**{k: _plain(v) for k, v in summary.items() if k not in SKIPPED},
                     CAP_BOUND: capped or navigator.caps_bound > before})
    return rows


def _shown(value):
    """A setting as a table cell: a dict (a traffic model) as its JSON text, so the table writes to CSV."""
    return canonical(value) if isinstance(value, dict) else value


def _plain(value):
    """A numpy scalar as the Python number JSON stores."""
    return value.item() if hasattr(value, "item") else value


def run_sweep(sweep: EpisodeSweep, folder: str | os.PathLike, *, scheduler: str | None = None, n_workers: int = 2,
              client=None, progress: bool = True, overwrite: bool = False) -> pd.DataFrame:
    """One row per (cell, episode): the grid's settings, then the episode's summary; cached cells are read back.

    folder: where finished cells are kept (the sweep resumes from it). scheduler: "tcp://HOST:PORT" of a
    Dask cluster (default: a `LocalCluster` of `n_workers` processes); client: an existing client. A class
    cluster's workers need the same kit (its sources are checked) and the agent at the same path inside it.
    """
    cells = sweep.cells()
    agent = agent_identity(sweep.agent)
    task = partial(episode_task, agent=agent["path"])
    how = RunOptions(scheduler=scheduler, n_workers=n_workers, client=client, progress=progress, overwrite=overwrite)
    results = run_cells(task, {"kind": "navigation", "agent": agent}, cells, folder, per_task=sweep.per_task,
                        desc=sweep.name, how=how)
    keys = sweep.columns()
    labels = [label for label, _ in sweep.labelled_conditions()]
    rows = [{**{k: _shown({**cell.condition, "regime": label}.get(k)) for k in keys}, **row}
            for label, cell, cell_rows in zip(labels, cells, results) for row in cell_rows]
    return pd.DataFrame(rows)
