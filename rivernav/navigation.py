"""Every navigator by name: the one list the CLI, the sweeps, the claims and the experiments choose from.

A navigator sails an episode: it plans a global route and steers along it among traffic (`Navigator`, the
shape of `rivernav.hybrid.HybridNavigator`). Each entry of `NAVIGATORS` has a command-line key
(`planner-shielded`), the name tables and figures show (the key, but for the rule-aware hybrid), a one-line
description, whether it steers with a DQN (the planner's halves do not, so a sweep task never loads torch's
weights for them) and a factory `(agent, env, **settings) -> Navigator`. The settings are what
`HybridNavigator.from_agent` takes: `config` (a `NavigatorConfig`), `planner_factory`.

The paper's three: the hybrid (MEO-BIT*'s route fused with the DQN), planner-only (a waypoint follower on the
same route, the same replanning) and DQN-only (the greedy DQN shown the straight line to the goal). The
ablations that make the comparison fair: "hybrid-unshielded" is the hybrid without its land and vessel
shields (`land_stop_m=0`, `vessel_stop_radii=0`); "planner-shielded" the waypoint follower behind the hybrid's
vessel shield (a `RouteFusion` with flat Q-values: every heading is near-best, so it steers to the route as
the waypoint follower does, among the headings the shield keeps); "DQN-route" the greedy DQN shown the real
planned route (and its replans) instead of the straight line to the goal, i.e. the hybrid without its
fusion. The rule-aware hybrid (`rivernav.colregs_runs.navigation`) is the hybrid with COLREG manoeuvres.

A new navigator is one factory and one `NavigatorEntry` line in `NAVIGATORS`; the CLI's `--navigator`, the
sweeps' `navigator` setting and `make_navigator` then know it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from rivernav.errors import RivernavError

if TYPE_CHECKING:
    from rivernav.env import RiverEnv
    from rivernav.hybrid import EpisodeRecord, NavigatorConfig, RouteFusion
    from rivernav.maps import GridMap


@runtime_checkable
class Navigator(Protocol):
    """What the experiments, sweeps and notebooks use of a navigator (`HybridNavigator` is one).

    `planner(seed)` makes the global planner `plan` and `navigate` use; a sweep worker replaces it with a
    one-thread MEO-BIT* (`rivernav.study.episode_sweeps.on_one_thread`).
    """

    env: RiverEnv
    config: NavigatorConfig

    def planner(self, seed: int = 0): ...

    def plan(self, grid: GridMap, start, goal, cap_s: float | None = None, extra_land: np.ndarray | None = None,
             batches: int | None = None, seed: int = 0, attempt: int = 0) -> np.ndarray | None: ...

    def navigate(self, grid: GridMap | str, start, goal, traffic=None, seed: int = 0,
                 route=None) -> EpisodeRecord: ...


NavigatorFactory = Callable[..., Navigator]  # (agent, env, **settings) -> Navigator


@dataclass(frozen=True)
class NavigatorEntry:
    key: str  # command-line name, and a sweep's `navigator` setting
    description: str  # one line: what it is
    factory: NavigatorFactory  # (agent, env, **settings) -> Navigator
    uses_agent: bool = True  # steers with the DQN: needs an agent (False: agent may be None)
    label: str = ""  # the name tables show, if not the key

    @property
    def name(self) -> str:
        return self.label or self.key

    def make(self, agent, env, **settings) -> Navigator:
        """A fresh navigator on `env`; `settings` go to the factory (config=, planner_factory=)."""
        if self.uses_agent and agent is None:
            raise RivernavError(f"navigator {self.key!r} steers with a DQN; pass agent=DQNAgent.load(...) "
                                f"(e.g. rivernav.study.profiles.shipped_agent_path())")
        return self.factory(agent, env, **settings)


# ----- the factories -----------------------------------------------------------------------------
def _config(settings: dict) -> NavigatorConfig:
    from rivernav.hybrid import NavigatorConfig

    return settings.get("config") or NavigatorConfig()


def hybrid(agent, env, **settings) -> Navigator:
    from rivernav.hybrid import HybridNavigator

    return HybridNavigator.from_agent(agent, env=env, **settings)


def planner_only(agent, env, **settings) -> Navigator:
    from rivernav.env import WaypointFollower
    from rivernav.hybrid import HybridNavigator

    return HybridNavigator(WaypointFollower(env.config.world.heading_step_rad), env=env, **settings)


def dqn_only(agent, env, **settings) -> Navigator:
    from rivernav.hybrid import HybridNavigator

    return HybridNavigator.from_agent(agent, fuse=False, env=env, use_path=False, **settings)


def hybrid_unshielded(agent, env, **settings) -> Navigator:
    unshielded = replace(_config(settings), vessel_stop_radii=0.0, land_stop_m=0.0)
    return hybrid(agent, env, **{**settings, "config": unshielded})


def planner_shielded(agent, env, **settings) -> Navigator:
    from rivernav.hybrid import HybridNavigator

    return HybridNavigator(shielded_follower(env, _config(settings)), env=env, **settings)


def dqn_route(agent, env, **settings) -> Navigator:
    from rivernav.hybrid import HybridNavigator

    return HybridNavigator.from_agent(agent, fuse=False, env=env, **settings)


def rule_aware(agent, env, **settings) -> Navigator:
    from rivernav.colregs_runs.navigation import rule_aware_navigator

    return rule_aware_navigator(agent, env, **settings)


def velocity_obstacle(agent, env, **settings) -> Navigator:
    from rivernav.avoiders.velocity_obstacle import velocity_obstacle_navigator

    return velocity_obstacle_navigator(agent, env, **settings)


def sbmpc(agent, env, **settings) -> Navigator:
    from rivernav.avoiders.sbmpc import sbmpc_navigator

    return sbmpc_navigator(agent, env, **settings)


def flat_q_values(obs: np.ndarray) -> np.ndarray:
    """Q-values that rate every action alike: under `RouteFusion` the route alone then picks the heading."""
    from rivernav.env import ACTION_TURNS

    return np.zeros(len(ACTION_TURNS))


def shielded_follower(env: RiverEnv, config: NavigatorConfig) -> RouteFusion:
    """The waypoint follower behind the hybrid's vessel shield (`config.vessel_stop_radii`, `vessel_horizon_s`), no
    land shield and no DQN: `RouteFusion` over flat Q-values, so among the headings the shield keeps it
    takes the one closest to the route's next waypoint, as `WaypointFollower` does when nothing is near."""
    from rivernav.hybrid import RouteFusion, VesselShield

    stop, horizon = config.vessel_stop_radii, config.vessel_horizon_s
    vessel = VesselShield.for_env(env, stop, horizon) if stop > 0 else None
    world, sensing = env.config.world, env.config.sensing
    return RouteFusion(flat_q_values, world.heading_step_rad, sensing.sensor_range_m, margin=0.0, land_stop=0.0,
                       vessel=vessel)


# ----- the registry ------------------------------------------------------------------------------
NAVIGATORS = {e.key: e for e in (
    NavigatorEntry("hybrid", "MEO-BIT*'s route fused with the DQN (RouteFusion), land and vessel shields", hybrid),
    NavigatorEntry("planner-only", "a waypoint follower on MEO-BIT*'s route, no DQN (paper baseline)",
                   planner_only, uses_agent=False),
    NavigatorEntry("DQN-only", "the greedy DQN shown the straight line to the goal, no route (paper baseline)",
                   dqn_only),
    NavigatorEntry("hybrid-unshielded", "the hybrid without its land and vessel shields (ablation)",
                   hybrid_unshielded),
    NavigatorEntry("planner-shielded", "the waypoint follower behind the hybrid's vessel shield (ablation)",
                   planner_shielded, uses_agent=False),
    NavigatorEntry("DQN-route", "the greedy DQN shown the planned route: the hybrid without fusion (ablation)",
                   dqn_route),
    NavigatorEntry("rule-aware", "the hybrid with COLREG give-way and stand-on manoeuvres (RuleAwareFusion)",
                   rule_aware, label="rule-aware hybrid"),
    NavigatorEntry("VO", "velocity obstacles with Kuwata et al.'s COLREG set on MEO-BIT*'s route, no DQN "
                   "(rivernav.avoiders)", velocity_obstacle, uses_agent=False),
    NavigatorEntry("SB-MPC", "scenario-based MPC (Johansen et al. 2016) on MEO-BIT*'s route, no DQN "
                   "(rivernav.avoiders)", sbmpc, uses_agent=False),
)}

PAPER_NAVIGATORS = ("hybrid", "planner-only", "DQN-only")  # the paper's three ways to cross traffic
ABLATIONS = ("hybrid-unshielded", "planner-shielded", "DQN-route")  # each half with what the hybrid adds
COMPARED = PAPER_NAVIGATORS + ABLATIONS  # the navigators claim 3's sweeps compare


def names() -> list[str]:
    """Every navigator's key, in the registry's order."""
    return list(NAVIGATORS)


def navigator_entry(name: str) -> NavigatorEntry:
    """The entry for a key (`rule-aware`) or the name tables show (`rule-aware hybrid`)."""
    for entry in NAVIGATORS.values():
        if name in (entry.key, entry.name):
            return entry
    raise RivernavError(f"unknown navigator {name!r}; choose one of {', '.join(NAVIGATORS)}")


def describe() -> dict[str, str]:
    """key -> one-line description, for every navigator."""
    return {key: entry.description for key, entry in NAVIGATORS.items()}


def make_navigator(name: str, agent=None, env: RiverEnv | None = None, **settings) -> Navigator:
    """A fresh navigator by key or shown name on `env` (default: a new `RiverEnv`):
    `make_navigator("hybrid", agent, env, config=NavigatorConfig(vessel_stop_radii=2.0))`."""
    entry = navigator_entry(name)
    if env is None:
        from rivernav.env import RiverEnv

        env = RiverEnv()
    return entry.make(agent, env, **settings)


def in_registry_order(chosen) -> list[str]:
    """The names `chosen` (each checked), without repeats, in the registry's order."""
    rank = {key: i for i, key in enumerate(NAVIGATORS)}
    unique = list(dict.fromkeys(chosen))
    return sorted(unique, key=lambda name: rank[navigator_entry(name).key])
