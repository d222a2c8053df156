"""The hybrid navigator: MEO-BIT* plans the global route, the DQN follows it and dodges traffic.

"Globally informed, locally refined" (the paper's hybrid strategy), as a loop over `RiverEnv` steps:

1. MEO-BIT* plans on the static map with the energy cost (current, resistance, turning).
2. Each step the DQN maps the 36-number state (which carries the next five waypoints of that route)
   to one of five heading changes.
3. MEO-BIT* replans from the vessel's pose when the vessel has strayed beyond `replan_deviation`
   from the route (after a long evasion, say), or when traffic, predicted ahead at its current
   velocity, sits on the route ahead (`blocked`): then the obstacles' predicted discs count as land
   for that one plan.

The same loop with a different local policy or no planner gives the paper's baselines: planner-only
(a waypoint follower with the same replanning) and DQN-only (the goal alone, no route).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rivernav.energy import EnergyCost, LengthCost
from rivernav.env import RiverEnv
from rivernav.env.physics import flow_for
from rivernav.errors import RivernavError
from rivernav.maps import GridMap
from rivernav.planning import PlanningProblem

Policy = Callable[[np.ndarray], int]


@dataclass(frozen=True)
class NavigatorConfig:
    """When and how the navigator replans; every value is our choice (the paper gives none)."""

    planner_budget: float = 1.0  # CPU s for the first plan; MEO-BIT* has a good route well before
    replan_budget: float = 0.3  # CPU s per replan: the vessel keeps sailing meanwhile
    replan_deviation: float = 150.0  # m off the route before replanning: 3 safe radii, 10 steps of evasion
    lookahead: float = 600.0  # m of route ahead checked for traffic: ~ the sensor range
    horizon: float = 60.0  # s of straight-line traffic prediction for the blocked check
    block_margin: float = 1.5  # obstacle disc radius = margin x safe radius when it blocks the route
    min_replan_interval: int = 6  # steps between replans, so one slow vessel cannot trigger a storm
    max_replans: int = 30  # per episode
    energy_cost: bool = True  # plan with EnergyCost (MEO-BIT*'s objective); False: length


@dataclass
class EpisodeRecord:
    """What one navigated episode did; distances in metres, energy in joules, latency in seconds."""

    seed: int
    success: bool
    outcome: str  # "goal", "land", "vessel", "time"
    trajectory: np.ndarray
    planned_path: np.ndarray
    collisions: dict[str, int]
    path_length: float
    energy: float
    min_clearance_land: float
    min_clearance_vessel: float
    smoothness: float  # sum of |heading change|, radians
    replans: int
    steps: int
    decision_latency: float  # median observation-to-action time
    latencies: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))
    traffic: list = field(repr=False, default_factory=list)  # obstacle positions (K, 2) at every step

    def summary(self) -> dict:
        """Scalar fields, for a table row."""
        skip = {"trajectory", "planned_path", "collisions", "latencies", "traffic"}
        row = {k: v for k, v in self.__dict__.items() if k not in skip}
        row.update({f"collision_{k}": v for k, v in self.collisions.items()})
        return row


class HybridNavigator:
    """Plan with `planner_factory()`, act with `policy` (a DQN's greedy action, or any obs -> action).

    `use_path=False` hides the route from the policy (DQN-only: the route is the straight line to the
    goal); `replan=False` never replans.
    """

    def __init__(self, policy: Policy, planner_factory=None, env: RiverEnv | None = None,
                 config: NavigatorConfig | None = None, use_path: bool = True, replan: bool = True):
        self.policy = policy
        self.planner_factory = planner_factory or _default_planner
        self.env = env or RiverEnv()
        self.config = config or NavigatorConfig()
        self.use_path, self.replan = use_path, replan

    @classmethod
    def from_agent(cls, agent, **kw) -> HybridNavigator:
        """A navigator acting greedily with a trained `DQNAgent`."""
        return cls(lambda obs: agent.act(obs, greedy=True), **kw)

    # ----- planning --------------------------------------------------------------------------
    def _cost(self, grid: GridMap):
        """The planning objective on `grid`, with that map's current (the env may still hold another map)."""
        if not self.config.energy_cost:
            return LengthCost()
        return EnergyCost(flow_for(grid, self.env.config.mean_current))

    def plan(self, grid: GridMap, start, goal, budget: float, extra_land: np.ndarray | None = None):
        """A route start -> goal, or None. `extra_land` (HxW bool) marks cells to avoid for this plan."""
        clearance = self.env.config.clearance
        plan_grid = grid
        if extra_land is not None and extra_land.any():
            plan_grid = GridMap(grid.occupancy | extra_land, grid.resolution, name=f"{grid.name}+traffic")
        try:
            problem = PlanningProblem(plan_grid, tuple(start), tuple(goal), cost=self._cost(grid), clearance=clearance)
        except ValueError:
            return None  # start or goal inside a predicted obstacle or the clearance band: keep the old route
        result = self.planner_factory().plan(problem, budget=budget)
        return result.path if result.solved else None

    # ----- the episode loop ------------------------------------------------------------------
    def navigate(self, grid: GridMap, start, goal, traffic=None, seed: int = 0, route=None) -> EpisodeRecord:
        """Sail from start to goal among `traffic`, and return what happened.

        traffic: None (the env's random obstacles), a dict of initial `positions`/`velocities`, or a
        function of the planned route giving that dict (the scripted encounters of `rivernav.scenarios`).
        route: a plan made earlier for the same start and goal (experiments share one across navigators).
        """
        env, cfg = self.env, self.config
        if route is None:
            route = self.plan(grid, start, goal, cfg.planner_budget)
        if route is None:
            raise RivernavError(f"no route from {tuple(start)} to {tuple(goal)} on {grid.name!r}")
        if callable(traffic):
            traffic = traffic(route)
        shown = route if self.use_path else np.array([start, goal], dtype=float)
        options = {"map": grid, "start": start, "goal": goal, "path": shown}
        if traffic is not None:
            options["traffic"] = traffic
        obs, info = env.reset(seed=seed, options=options)
        track, headings, latencies = [env.position.copy()], [env.heading], []
        traffic_seen = [env.traffic.positions.copy()]
        gaps, replans, last_replan, done = [], 0, -cfg.min_replan_interval, False
        while not done:
            t0 = time.perf_counter()
            action = self.policy(obs)
            latencies.append(time.perf_counter() - t0)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            track.append(env.position.copy())
            headings.append(env.heading)
            traffic_seen.append(env.traffic.positions.copy())
            if len(env.traffic.positions):
                gaps.append(float(np.hypot(*(env.traffic.positions - env.position).T).min()))
            due = env.steps - last_replan >= cfg.min_replan_interval and replans < cfg.max_replans
            if not done and self.replan and self.use_path and due and self._needs_replan(info):
                new = self.plan(grid, env.position, goal, cfg.replan_budget, self._traffic_discs(grid))
                if new is not None:
                    obs = env.set_path(new)
                    route, replans, last_replan = new, replans + 1, env.steps
        return self._record(seed, info, np.array(track), np.array(headings), route, gaps, replans, latencies, grid,
                            traffic_seen)

    def _needs_replan(self, info) -> bool:
        return info["path_deviation"] > self.config.replan_deviation or self._route_blocked()

    def _predicted_traffic(self) -> np.ndarray:
        """Obstacle positions now and over the prediction horizon, straight ahead at their velocity."""
        env = self.env
        times = np.linspace(0.0, self.config.horizon, 7)[:, None, None]
        return (env.traffic.positions[None] + times * env.traffic.velocities[None]).reshape(-1, 2)

    def _route_blocked(self) -> bool:
        env = self.env
        if not len(env.traffic.positions):
            return False
        ahead = env.guide.point_at(env.progress + np.arange(0.0, self.config.lookahead, env.grid.resolution))
        pred = self._predicted_traffic()
        radius = self.config.block_margin * env.config.safe_radius
        d = np.hypot(*(pred[:, None, :] - ahead[None, :, :]).transpose(2, 0, 1))
        return bool((d < radius).any())

    def _traffic_discs(self, grid: GridMap) -> np.ndarray:
        """Cells within the block radius of any predicted obstacle position (land for one replan)."""
        radius = self.config.block_margin * self.env.config.safe_radius
        mask = np.zeros(grid.shape, dtype=bool)
        cells = grid.world_to_cell(self._predicted_traffic())
        r = int(np.ceil(radius / grid.resolution))
        dr, dc = np.mgrid[-r : r + 1, -r : r + 1]
        disc = (np.hypot(dr, dc) * grid.resolution <= radius).ravel()
        rows = (cells[:, :1] + dr.ravel()[disc]).ravel()
        cols = (cells[:, 1:] + dc.ravel()[disc]).ravel()
        ok = (rows >= 0) & (rows < grid.shape[0]) & (cols >= 0) & (cols < grid.shape[1])
        mask[rows[ok], cols[ok]] = True
        return mask

    def _record(self, seed, info, track, headings, route, gaps, replans, latencies, grid, traffic) -> EpisodeRecord:
        outcome = "goal" if info["is_success"] else info["collision"] or "time"
        turns = np.abs(np.angle(np.exp(1j * np.diff(headings))))
        return EpisodeRecord(
            seed=seed,
            success=bool(info["is_success"]),
            outcome=outcome,
            trajectory=track,
            planned_path=route,
            collisions={"land": int(outcome == "land"), "vessel": int(outcome == "vessel")},
            path_length=float(np.hypot(*np.diff(track, axis=0).T).sum()),
            energy=float(info["energy_used"]),
            min_clearance_land=float(grid.clearance(track).min()),
            min_clearance_vessel=float(min(gaps)) if gaps else float("inf"),
            smoothness=float(turns.sum()),
            replans=replans,
            steps=len(track) - 1,
            decision_latency=float(np.median(latencies)) if latencies else 0.0,
            latencies=np.array(latencies),
            traffic=traffic,
        )


def _default_planner():
    from rivernav.planning import MEOBITStar

    return MEOBITStar(seed=0)
