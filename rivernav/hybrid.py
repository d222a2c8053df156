"""The hybrid navigator: MEO-BIT* plans the global route, the DQN follows it and dodges traffic.

"Globally informed, locally refined" (the paper's hybrid strategy), as a loop over `RiverEnv` steps:

1. MEO-BIT* plans on the static map with the energy cost (current, resistance, turning), for a fixed
   number of batches (`plan_batches`), so an episode does not depend on how busy the machine is. The
   planner's seed is drawn from the episode's seed (`plan_seed`), so the seed reaches every random choice:
   one seed gives one route, another seed another route.
2. Each step the DQN scores the five heading changes from the 36-number state (which carries the next
   five waypoints of that route), and `RouteFusion` picks one: among the actions the DQN rates within
   `q_margin` of its best, the one that steers closest to the route's next waypoint. So the route
   decides where the DQN is indifferent (open water: no zig-zag, no drift toward a bank) and the DQN
   decides where it has a clear preference (traffic, land close by). A land shield first drops the
   actions whose tentacle range to land in the new heading is under `land_stop_m`, then a vessel shield
   (`VesselShield`) those whose closest approach to an observed vessel within `vessel_horizon_s` is under
   `vessel_stop_radii` safe radii. While no observed vessel could come within `clear_cpa_radii` safe radii under any
   heading within `vessel_horizon_s` (`route_when_clear`), the route decides alone among the headings the
   land shield keeps: the DQN's job is the traffic, and with no threat in its state its Q gaps, learnt on
   one map, can point anywhere on another (they turned the vessel off its route and round).
3. MEO-BIT* replans from the vessel's pose when the vessel has strayed beyond `replan_deviation_m`
   from the route (after a long evasion, say), or when traffic within sensor range, predicted ahead at
   its current velocity, sits on the route ahead (`blocked`): then the obstacles' predicted discs count as land
   for that one plan.

The same loop with a different local policy or no planner gives the paper's baselines: planner-only
(a waypoint follower with the same replanning) and DQN-only (the goal alone, no route).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rivernav.energy import LengthCost, shared_energy_cost
from rivernav.env import ACTION_TURNS, COLLISIONS, SUCCESS, TENTACLE_NAMES, Policy, RiverEnv, WaypointFollower
from rivernav.env.actions import N_ACTIONS
from rivernav.env.observation import SLICES, observed_obstacles, ray_ranges
from rivernav.errors import RivernavError, is_count
from rivernav.flow import flow_for
from rivernav.maps import GridMap, load_map
from rivernav.planning import Budget, PlanningProblem


@dataclass(frozen=True)
class NavigatorConfig:
    """When the navigator replans and how it fuses DQN and route; every value is our choice (the paper gives none)."""

    # Planning work is counted in MEO-BIT* batches (200 samples each), not seconds, so that an episode is the
    # same on an idle and a loaded machine (a wall budget makes the plan, and so the episode, depend on load).
    # Our choice: about what a 1 s first plan and a 0.3 s replan do on Achao on 2 cores; MEO-BIT*'s route
    # has settled by 20 batches (notebook 04).
    plan_batches: int = 20  # batches for the first plan
    replan_batches: int = 10  # batches per replan: the vessel keeps sailing meanwhile
    # Wall seconds, only a safety cap on a stalled planner (a bound cap makes a plan load-dependent; a sweep row
    # says cap_bound). benchmarks/plan_caps.py, two busy processes, load 24: worst plans 18.5 s and 7.0 s of wall,
    # so 300 s and 150 s leave 16x and 21x. A custom `planner_factory` gets only these.
    plan_cap_s: float = 300.0
    replan_cap_s: float = 150.0
    replan_deviation_m: float = 150.0  # m off the route before replanning: 3 safe radii, 10 steps of evasion
    route_check_m: float = 600.0  # m of route ahead checked for traffic (the blocked check): ~ the sensor range
    block_horizon_s: float = 60.0  # s of straight-line traffic prediction for the blocked check
    block_margin_radii: float = 1.5  # obstacle disc radius = margin x safe radius when it blocks the route
    min_replan_interval: int = 6  # steps between replans, so one slow vessel cannot trigger a storm
    max_replans: int = 30  # per episode
    energy_cost: bool = True  # plan with EnergyCost (MEO-BIT*'s objective); False: length
    # Action fusion (RouteFusion). Our choice; the paper says only "globally informed, locally refined".
    # Q is in reward units: one step of progress is worth 1.5, a collision 20 steps ahead -50 * 0.9**20 = -6,
    # so a margin below ~1 lets any threat the DQN sees within ~25 steps keep its say, and ignores the small
    # Q gaps between near-equal headings. Chosen with experiments.tune_fusion on validation episodes only
    # (never the evaluation ones): success is flat over margins 0.25-2, and 0.5, mid-plateau, steers far less
    # than the greedy DQN (benchmarks/results/fusion_tuning.md).
    q_margin: float = 0.5
    # m: shield off headings with land nearer than this (4 steps; turning away takes ~2-3): a safety net
    # under the fusion against land contacts of the greedy DQN (same table).
    land_stop_m: float = 60.0
    # Vessel shield (VesselShield): drop headings whose closest point of approach (CPA) to an observed vessel,
    # holding that heading for `vessel_horizon_s` s, is under `vessel_stop_radii` safe radii. 0 switches it off.
    # Our choice, with experiments.tune_fusion on the validation episodes only (same file): 1.5 radii is the
    # smallest stop that held at every horizon tried, 60 s the middle horizon.
    vessel_stop_radii: float = 1.5  # safe radii (env safe_radius, 50 m): 75 m
    vessel_horizon_s: float = 60.0  # s: 12 steps, ~230 m of head-on closing at 3.9 m/s
    # While no observed vessel threatens, the route decides among the land-safe headings and the DQN's Q-values
    # are not consulted (RouteFusion). A threat: a vessel whose CPA within vessel_horizon_s, under any of our five
    # headings, is under clear_cpa_radii safe radii (3: the env's caution radius, 150 m). False: the DQN's near-best
    # set always binds. Why: on waterways the agent never saw, its Q gaps with no threat in the state exceed
    # q_margin for no reason in its traffic or land, turn the vessel off its route and circle it, each time a
    # harmless vessel comes into sensor range (benchmarks/results/unseen_waterways.md).
    route_when_clear: bool = True
    clear_cpa_radii: float = 3.0  # safe radii: 150 m

    def __post_init__(self):
        for name in ("plan_batches", "replan_batches", "min_replan_interval", "max_replans"):
            value, least = getattr(self, name), 1 if name.endswith("batches") else 0
            if not is_count(value, least):
                raise RivernavError(f"NavigatorConfig.{name} must be a whole number >= {least}, got {value!r}")
        for name in ("plan_cap_s", "replan_cap_s", "route_check_m", "block_margin_radii"):
            _check_number(f"NavigatorConfig.{name}", getattr(self, name), positive=True)
        for name in ("replan_deviation_m", "block_horizon_s", "q_margin", "land_stop_m", "vessel_stop_radii",
                     "vessel_horizon_s", "clear_cpa_radii"):
            _check_number(f"NavigatorConfig.{name}", getattr(self, name), positive=False)
        for name in ("energy_cost", "route_when_clear"):
            if not isinstance(getattr(self, name), bool):
                raise RivernavError(f"NavigatorConfig.{name} must be True or False, got {getattr(self, name)!r}")


def _check_number(name: str, value, positive: bool) -> None:
    """A RivernavError unless `value` is a finite real number > 0 (`positive`) or >= 0."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (ok and np.isfinite(value) and (value > 0 if positive else value >= 0)):
        raise RivernavError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}, got {value!r}")


@dataclass
class EpisodeRecord:
    """What one navigated episode did; distances in metres, energy in joules, latency in seconds."""

    seed: int
    success: bool
    outcome: str  # one of rivernav.env.OUTCOMES: "success", "land", "vessel", "timeout"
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


def plan_seed(episode_seed: int, attempt: int = 0) -> int:
    """The planner seed of an episode's plan number `attempt` (0: the first plan, k: the k-th replan).

    Drawn from `numpy.random.SeedSequence(episode_seed, spawn_key=(attempt,))`: a stream apart from the env's
    own (which `reset(seed=episode_seed)` seeds), and apart for each replan, yet fixed by the episode's seed.
    """
    for name, value in (("seed", episode_seed), ("attempt", attempt)):
        if not is_count(value):
            raise RivernavError(f"{name} must be a whole number >= 0, e.g. navigate(..., seed=0), got {value!r}")
    sequence = np.random.SeedSequence(int(episode_seed), spawn_key=(int(attempt),))
    return int(sequence.generate_state(1)[0])


class HybridNavigator:
    """Plan with `planner_factory()`, act with `policy` (a DQN's greedy action, or any obs -> action).

    `use_path=False` hides the route from the policy (DQN-only: the route is the straight line to the
    goal); `replan=False` never replans.
    """

    def __init__(self, policy: Policy, planner_factory=None, env: RiverEnv | None = None,
                 config: NavigatorConfig | None = None, use_path: bool = True, replan: bool = True):
        if not callable(policy):
            raise RivernavError(f"policy must be callable, observation -> action (a DQNAgent, a WaypointFollower, "
                                f"a function), got {type(policy).__name__}")
        self.policy = policy
        self.planner_factory = planner_factory  # None: MEO-BIT* with the config's batch counts
        self.env = env or RiverEnv()
        self.config = config or NavigatorConfig()
        self.use_path, self.replan = use_path, replan

    @classmethod
    def from_agent(cls, agent, fuse: bool = True, **kw) -> HybridNavigator:
        """A navigator acting with a trained `DQNAgent`: fused with the route (`RouteFusion`), or plain greedy.

        DQN-only passes `fuse=False` (with `use_path=False` the "route" is the straight line to the goal).
        """
        env, cfg = kw.pop("env", None) or RiverEnv(), kw.pop("config", None) or NavigatorConfig()
        if hasattr(agent, "obs_dim"):  # a DQNAgent: refuse a network that cannot drive this env, before any work
            from rivernav.dqn.checkpoint import check_fits  # here: planner-only navigators need no torch

            # An agent of the paper's five heading actions also drives an env with speed levels: its actions
            # are those at full speed (rivernav.env.actions); slowing down is then the navigator's choice.
            actions = env.action_space.n if agent.n_actions != N_ACTIONS else N_ACTIONS
            check_fits(agent.obs_dim, agent.n_actions, (env.observation_space.shape[0], actions), "agent")
        if not fuse:
            return cls(agent, env=env, config=cfg, **kw)  # the agent is a Policy: its greedy action
        stop, horizon = cfg.vessel_stop_radii, cfg.vessel_horizon_s
        vessel = VesselShield.for_env(env, stop, horizon) if stop > 0 else None
        watch = VesselShield.for_env(env, cfg.clear_cpa_radii, horizon) if cfg.route_when_clear else None
        return cls(RouteFusion(agent.q_values, env.config.world.heading_step_rad, env.config.sensing.sensor_range_m,
                               cfg.q_margin, cfg.land_stop_m, vessel, clear_watch=watch), env=env, config=cfg, **kw)

    # ----- planning --------------------------------------------------------------------------
    def _cost(self, grid: GridMap):
        """The planning objective on `grid`, with that map's current (the env may still hold another map)."""
        if not self.config.energy_cost:
            return LengthCost()
        return shared_energy_cost(flow_for(grid, self.env.config.world.mean_current_m_s))

    def planner(self, seed: int = 0):
        """A fresh planner: `planner_factory()` if one was given (it picks its own seed), else MEO-BIT* with
        `seed`; `plan` gives it its budget."""
        if self.planner_factory is not None:
            return self.planner_factory()
        from rivernav.planning import MEOBITStar

        return MEOBITStar(seed=seed)

    def plan(self, grid: GridMap, start, goal, cap_s: float | None = None, extra_land: np.ndarray | None = None,
             batches: int | None = None, seed: int = 0, attempt: int = 0):
        """A route start -> goal, or None. `extra_land` (HxW bool) marks cells to avoid for this plan.

        batches (MEO-BIT* batches, the work) and cap_s (wall seconds, a safety cap) default to the first plan's.
        seed: the episode's seed, attempt: which plan of the episode (0: the first); the planner is seeded
        with `plan_seed(seed, attempt)`, so `plan(grid, start, goal, seed=s)` is the route `navigate(...,
        seed=s)` plans itself.
        """
        planner = self.planner(plan_seed(seed, attempt))
        cap_s = self.config.plan_cap_s if cap_s is None else cap_s
        batches = self.config.plan_batches if batches is None else batches
        clearance = self.env.config.episode.clearance_m
        plan_grid = grid
        if extra_land is not None and extra_land.any():
            plan_grid = grid.with_extra_land(extra_land, name=f"{grid.name}+traffic")
        try:
            problem = PlanningProblem(plan_grid, tuple(start), tuple(goal), cost=self._cost(grid), clearance=clearance)
        except ValueError:
            return None  # start or goal inside a predicted obstacle or the clearance band: keep the old route
        result = planner.plan(problem, Budget(batches=batches, seconds=cap_s))
        return result.path if result.solved else None

    # ----- the episode loop ------------------------------------------------------------------
    def navigate(self, grid: GridMap | str, start, goal, traffic=None, seed: int = 0, route=None) -> EpisodeRecord:
        """Sail from start to goal among `traffic`, and return what happened.

        grid: a `GridMap`, or a map name or path as `load_map` (and `RiverEnv`'s "map" option) takes.
        traffic: None (the env's random obstacles), a dict of initial `positions`/`velocities`, or a
        function of the planned route giving that dict (the scripted encounters of `rivernav.scenarios`).
        route: a plan made earlier for the same start and goal (experiments share one across navigators;
        `plan(grid, start, goal, seed=seed)` is the one this episode would plan itself).
        seed: the episode's seed, a whole number >= 0; it seeds the env and, through `plan_seed`, every plan.
        """
        env, cfg = self.env, self.config
        plan_seed(seed)  # a bad seed is refused before any work
        grid = load_map(grid)
        if route is None:
            clearance = env.config.episode.clearance_m  # the planner's: a clear message here rather than "no route"
            start = grid.validate_point(start, "start", clearance)
            goal = grid.validate_point(goal, "goal", clearance)
            route = self.plan(grid, start, goal, seed=seed)
        if route is None:
            raise RivernavError(f"no route from {tuple(start)} to {tuple(goal)} on {grid.name!r} at clearance "
                                f"{env.config.episode.clearance_m:g} m within the planning budget; raise "
                                f"NavigatorConfig.plan_batches or check that both points are on one water body")
        if callable(traffic):
            traffic = traffic(route)
        shown = route if self.use_path else np.array([start, goal], dtype=float)
        options = {"map": grid, "start": start, "goal": goal, "path": shown}
        if traffic is not None:
            options["traffic"] = traffic
        obs, info = env.reset(seed=seed, options=options)
        track, headings, latencies = [env.position.copy()], [env.heading], []
        traffic_seen = [env.traffic_positions]
        gaps, replans, attempts, last_replan, done = [], 0, 0, -cfg.min_replan_interval, False
        while not done:
            t0 = time.perf_counter()
            action = self.policy(obs)
            latencies.append(time.perf_counter() - t0)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            track.append(env.position.copy())
            headings.append(env.heading)
            traffic_seen.append(env.traffic_positions)
            if len(traffic_seen[-1]):
                gaps.append(float(np.hypot(*(traffic_seen[-1] - env.position).T).min()))
            due = env.steps - last_replan >= cfg.min_replan_interval and replans < cfg.max_replans
            if not done and self.replan and self.use_path and due and self._needs_replan(info):
                attempts += 1
                new = self.plan(grid, env.position, goal, cfg.replan_cap_s, self._traffic_discs(grid),
                                cfg.replan_batches, seed=seed, attempt=attempts)
                if new is not None:
                    obs = env.set_path(new)
                    route, replans, last_replan = new, replans + 1, env.steps
        return self._record(seed, info, np.array(track), np.array(headings), route, gaps, replans, latencies, grid,
                            traffic_seen)

    def _needs_replan(self, info) -> bool:
        return info["path_deviation"] > self.config.replan_deviation_m or self._route_blocked()

    def _predicted_traffic(self) -> np.ndarray:
        """Sensed vessels' positions now and over the prediction horizon, straight ahead at their velocity.

        Sensed: within sensor range, all the navigator can know of (the DQN sees the nearest three of them).
        """
        positions, velocities = self.env.sensed_traffic()
        times = np.linspace(0.0, self.config.block_horizon_s, 7)[:, None, None]
        return (positions[None] + times * velocities[None]).reshape(-1, 2)

    def _route_blocked(self) -> bool:
        env, pred = self.env, self._predicted_traffic()
        if not len(pred):
            return False
        ahead = env.route_ahead(self.config.route_check_m, env.grid.resolution)
        radius = self.config.block_margin_radii * env.config.world.safe_radius_m
        d = np.hypot(*(pred[:, None, :] - ahead[None, :, :]).transpose(2, 0, 1))
        return bool((d < radius).any())

    def _traffic_discs(self, grid: GridMap) -> np.ndarray:
        """Cells within the block radius of any predicted obstacle position (land for one replan)."""
        radius = self.config.block_margin_radii * self.env.config.world.safe_radius_m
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
        outcome = info["outcome"]
        turns = np.abs(np.angle(np.exp(1j * np.diff(headings))))
        return EpisodeRecord(
            seed=seed,
            success=outcome == SUCCESS,
            outcome=outcome,
            trajectory=track,
            planned_path=route,
            collisions={kind: int(outcome == kind) for kind in COLLISIONS},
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


class RouteFusion:
    """The hybrid's action: the DQN's near-best actions, ranked by how closely they follow the route.

    1. Shield (standard safe-RL shielding): drop actions whose new heading has land nearer than `land_stop`
       on the tentacles (see `land_range`).
       If every action is shielded, none is dropped: the DQN's own judgement is all that is left.
       Then, if a `VesselShield` is given, drop those of the rest that close on a vessel (it keeps the
       least-bad if it would drop them all): land first, because land is certain and traffic a prediction.
    2. Among the rest, keep those with Q within `margin` of the best of them; with a `clear_watch` and no
       observed vessel within its stop distance under any heading, keep them all (the route decides where
       the DQN has no threat to judge).
    3. Take the one turning closest to the next waypoint's bearing (`route_errors`: the angle left between
       the new heading and the bearing, the short way round); ties go to the higher Q.
    `margin=0` is the greedy DQN (shield aside); a huge margin is the waypoint follower.
    """

    def __init__(self, q_values: Callable[[np.ndarray], np.ndarray], heading_step: float, sensor_range: float,
                 margin: float, land_stop: float = 0.0, vessel: VesselShield | None = None,
                 clear_watch: VesselShield | None = None):
        if margin < 0 or land_stop < 0:
            raise RivernavError(f"q_margin and land_stop must be >= 0, got {margin} and {land_stop}")
        self.q_values, self.margin, self.land_stop = q_values, float(margin), float(land_stop)
        self.vessel = vessel
        self.clear_watch = clear_watch
        self.sensor_range = float(sensor_range)
        self.follower = WaypointFollower(heading_step)
        turns = np.rad2deg(ACTION_TURNS * heading_step)
        if np.abs(turns).max() > 45:
            raise RivernavError(f"the land shield reads the 0 and +-45 deg rays; turns reach {turns.max():.0f} deg")
        # Each action's new heading lies between the front tentacle and front-45 (right) or front+45 (left).
        self.front = TENTACLE_NAMES.index("front")
        self.side = np.where(turns < 0, TENTACLE_NAMES.index("front-45"), TENTACLE_NAMES.index("front+45"))
        self.weight = np.abs(turns) / 45.0  # share of the side ray, by angle

    def land_range(self, obs: np.ndarray) -> np.ndarray:
        """Metres to land along each action's new heading: the two bracketing tentacles' ranges,
        interpolated by angle as a weighted harmonic mean (the shorter ray weighs more: errs toward caution)."""
        rays = ray_ranges(obs, self.sensor_range)[[self.front, *self.side]]
        inverse = (1.0 - self.weight) / np.maximum(rays[0], 1e-9) + self.weight / np.maximum(rays[1:], 1e-9)
        return 1.0 / inverse

    @property
    def route_when_clear(self) -> bool:
        return self.clear_watch is not None

    def route_decides(self, obs: np.ndarray) -> bool:
        """Whether the route alone picks among the shielded actions: a `clear_watch` is kept and no observed
        vessel's closest approach, under any heading, comes within its stop distance."""
        if self.clear_watch is None:
            return False
        if not np.any(obs[SLICES["obstacles"]]):
            return True
        return bool(self.clear_watch.cpa(obs).min() >= self.clear_watch.stop)

    def route_errors(self, obs: np.ndarray) -> np.ndarray:
        """Per action, radians between its new heading and the next waypoint's bearing, the short way round.

        The waypoint follower's |turn - bearing| is not wrapped: with the waypoint behind (bearing near +-180
        deg) it calls holding course nearer than the full turn away from the blocked side, so a fusion whose
        other turns are shielded would sail straight away from its route."""
        errors = self.follower.turn_errors(obs)
        return np.minimum(errors, 2.0 * np.pi - errors)

    def __call__(self, obs: np.ndarray) -> int:
        q = np.asarray(self.q_values(obs), float)
        safe = self.land_range(obs) >= self.land_stop
        if not safe.any():
            safe[:] = True
        if self.vessel is not None:
            safe = self.vessel.keep(obs, safe)
        near_best = safe if self.route_decides(obs) else safe & (q >= q[safe].max() - self.margin)
        errors = np.where(near_best, self.route_errors(obs), np.inf)
        ties = np.flatnonzero(np.isclose(errors, errors.min()))
        return int(ties[np.argmax(q[ties])])


def track_loops(trajectory: np.ndarray) -> float:
    """Full turns a track's course over ground winds up, |sum of its signed course changes| / 2 pi.

    A track that follows a route, zig-zags or doubles back once stays under one; a vessel circling in place n
    times scores about n, whichever way it circles. `EpisodeRecord.smoothness` sums |heading change| instead, so
    a zig-zag counts there too: the two together tell circling from weaving.
    """
    steps = np.diff(np.asarray(trajectory, float), axis=0)
    steps = steps[np.hypot(*steps.T) > 1e-9]
    if len(steps) < 2:
        return 0.0
    course = np.arctan2(steps[:, 1], steps[:, 0])
    return float(abs(np.angle(np.exp(1j * np.diff(course))).sum()) / (2 * np.pi))


def heading_changes(speed: float, heading_step: float) -> np.ndarray:
    """(5, 2) m/s, body frame: how each action's new heading changes our velocity through the water,
    speed * (cos t - 1, sin t) for the action's turn t."""
    turns = ACTION_TURNS * heading_step
    return speed * np.column_stack((np.cos(turns) - 1.0, np.sin(turns)))


def action_approaches(position: np.ndarray, velocity: np.ndarray, own_change: np.ndarray,
                      horizon: float) -> np.ndarray:
    """(actions, obstacles) metres: the closest approach within `horizon` s to each observed obstacle
    (relative `position` (K, 2) m and `velocity` (K, 2) m/s, body frame) if we held each action's new heading
    (`own_change`, from `heading_changes`) and the obstacle held its velocity."""
    relative = velocity[None] - own_change[:, None]  # (action, obstacle, 2)
    speed2 = np.einsum("aok,aok->ao", relative, relative)
    closing = -np.einsum("ok,aok->ao", position, relative)
    t = np.clip(closing / np.maximum(speed2, 1e-12), 0.0, horizon)
    gap = position[None] + relative * t[..., None]
    return np.sqrt(np.einsum("aok,aok->ao", gap, gap))


class VesselShield:
    """Drop the actions whose new heading closes on an observed vessel: a CPA shield on the observation alone.

    For each of the three nearest obstacles in the state (relative position and velocity, body frame) and
    each action, the closest point of approach within `horizon` s if we held that action's new heading at
    `speed` through water and the obstacle held its velocity. Changing heading changes our velocity by
    speed * (cos t - 1, sin t) in the body frame; the current is in both velocities and cancels out of the
    relative one, so no true state is needed. An action is unsafe if its CPA is under `stop` metres.
    """

    def __init__(self, speed: float, heading_step: float, sensor_range: float, velocity_scale: float,
                 stop: float, horizon: float):
        if stop < 0 or horizon < 0:
            raise RivernavError(f"vessel shield stop and horizon must be >= 0, got {stop} and {horizon}")
        self.own_change = heading_changes(speed, heading_step)
        self.sensor_range, self.velocity_scale = float(sensor_range), float(velocity_scale)
        self.stop, self.horizon = float(stop), float(horizon)

    @classmethod
    def for_env(cls, env: RiverEnv, stop_radii: float, horizon: float) -> VesselShield:
        """The shield for `env`'s vessel and sensors, unsafe under `stop_radii` x its safe radius."""
        cfg = env.config
        return cls(env.speed, cfg.world.heading_step_rad, cfg.sensing.sensor_range_m, env.velocity_scale,
                   stop_radii * cfg.world.safe_radius_m, horizon)

    def cpa(self, obs: np.ndarray) -> np.ndarray:
        """Metres: per action, the closest approach to any observed vessel within the horizon (inf: none seen)."""
        position, velocity = observed_obstacles(obs, self.sensor_range, self.velocity_scale)
        if not len(position):
            return np.full(len(ACTION_TURNS), np.inf)
        return action_approaches(position, velocity, self.own_change, self.horizon).min(axis=1)

    def keep(self, obs: np.ndarray, allowed: np.ndarray) -> np.ndarray:
        """`allowed` minus the unsafe actions; if none would be left, the allowed ones with the largest CPA."""
        cpa = self.cpa(obs)
        safe = allowed & (cpa >= self.stop)
        if safe.any():
            return safe
        best = cpa[allowed].max()
        return allowed & (cpa >= best - 1e-6)  # ties (a vessel already receding under every heading) all stay
