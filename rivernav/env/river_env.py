"""`RiverEnv`: a vessel following a global path down a river through moving traffic (Gymnasium API).

One step: the agent picks one of five heading changes (the paper's Eq. 5 read as -2d, -d, 0, +d, +2d with
d = `WorldConfig.heading_step_rad`), and, where `WorldConfig.speed_levels` offers more than full speed, a speed
level (`rivernav.env.actions`: action = heading index + 5 x speed index, so actions 0-4 are the paper's at full
speed); the vessel turns, sails `WorldConfig.step_s` (dt) at its speed through water and drifts with the river
current; the traffic moves; then the env checks, over the whole step's track, for land (a land cell touched:
terminal), traffic (closer than the safe radius: terminal) and the goal (within the goal radius: terminal
success). Energy per step is the `VesselModel`'s power at the speed through water times dt: at constant speed
through water, sailing against the current costs more energy per metre made good.

Rewards (`RewardConfig`): terminal land/vessel penalties and goal reward; progress along the global
path per metre; a step cost; a small cross-track penalty; and the paper's safe-navigation term
`safe_bonus * gamma**n`, read as follows: once the vessel has got clear of traffic (no obstacle
within `caution_radius`) after an encounter, it earns the bonus, discounted by the n steps since it
got clear. So getting clear quickly pays, and the sum per encounter is bounded (bonus / (1 - gamma))
and small beside progress, so the agent cannot farm it by circling traffic.

Choices where the paper is silent (see `EnvConfig` for each value):
- Traffic speed: the paper's 1.5 px/s is "about 0.3 times the actual speed", read as 0.3 x the
  vessel's speed through water (0.9 m/s for a 3 m/s vessel).
- Traffic re-draws its directions every 30 s, not the paper's 5 s: that 5 s runs on the paper's pixel
  clock; at our 5 s step a 5 s re-draw would turn every obstacle at every step, so its velocity
  (which the state reports so the agent can "predict the obstacle motion trend") would mean nothing.
- Traffic spawns on water within `TrafficConfig.spawn_corridor_m` of the global path (uniformly over it), not over
  the whole map: on a 20 km map, ten obstacles spread everywhere would almost never meet the vessel.
- Episodes without options: start and goal on the same water body at `clearance_m`, a straight-line
  distance in `route_distance_m` apart (shrunk on maps too small for it), path planned by A*.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

# ACTION_TURNS and N_ACTIONS are read from here too (rivernav.env, policies, dqn_figures, commands).
from rivernav.env.actions import ACTION_TURNS, N_ACTIONS, action_index, decode_action  # noqa: F401
from rivernav.env.collision import closest_approach
from rivernav.env.config import EnvConfig
from rivernav.env.dynamics import make_dynamics
from rivernav.env.episode import LAND, RUNNING, SUCCESS, TIMEOUT, VESSEL
from rivernav.env.guidance import PathGuide
from rivernav.env.observation import (
    N_WAYPOINTS,
    OBS_DIM,
    ObservationView,
    decode,
    nearest_obstacles,
    observe,
    wrap_angle,
)
from rivernav.env.physics import PointCurrent, default_vessel, route_planner
from rivernav.env.scripted_traffic import scripted_traffic
from rivernav.env.sensing import Sensing
from rivernav.env.tracking import env_sensor
from rivernav.errors import RivernavError, is_count
from rivernav.flow import flow_for
from rivernav.maps import as_points, load_map
from rivernav.planning import PlanningProblem

ROUTE_ATTEMPTS = 50  # start-goal draws before giving up (each is a vectorised batch of candidates)
ROUTE_CANDIDATES = 256  # candidate goals per draw
PLAN_BUDGET = 10.0  # CPU seconds for one A* route; Dijkstra on an 800 x 800 map takes well under one


RESET_OPTIONS = ("map", "start", "goal", "path", "traffic", "heading")


def _checked_options(options) -> dict:
    """A copy of `reset`'s options, or a RivernavError naming the option that cannot be used (before any change)."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise RivernavError(f"reset options must be a dict (keys {', '.join(RESET_OPTIONS)}), "
                            f"got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise RivernavError(f"unknown reset option(s) {unknown}; the options are {', '.join(RESET_OPTIONS)}")
    options = dict(options)
    if "heading" in options:
        try:
            heading = math.nan if isinstance(options["heading"], bool) else float(options["heading"])
        except (TypeError, ValueError):
            heading = math.nan
        if not math.isfinite(heading):
            raise RivernavError(f"options['heading'] must be a finite angle in radians (CCW from east), "
                                f"got {options['heading']!r}")
        options["heading"] = heading
    traffic = options.get("traffic")
    if traffic is not None:
        if not isinstance(traffic, dict) or "positions" not in traffic or "velocities" not in traffic:
            given = sorted(traffic) if isinstance(traffic, dict) else type(traffic).__name__
            raise RivernavError(f"options['traffic'] must be a dict with 'positions' (K, 2) m and 'velocities' "
                                f"(K, 2) m/s (and optionally 'redraw', 'behaviours'), got {given}")
        for key, unit in (("positions", "m"), ("velocities", "m/s")):
            try:
                values = np.asarray(traffic[key], dtype=float)
                finite = np.isfinite(values).all() and (values.size == 0 or (values.ndim == 2 and values.shape[1] == 2))
            except (TypeError, ValueError):
                finite = False
            if not finite:
                raise RivernavError(f"options['traffic']['{key}'] must be finite numbers ((K, 2) {unit}), "
                                    f"got {traffic[key]!r}")
    return options


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    """Distance from point p to segment a-b, in scalar arithmetic (one segment per step)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    px, py = p[0] - a[0], p[1] - a[1]
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0 else min(max((px * dx + py * dy) / dd, 0.0), 1.0)
    return math.hypot(px - t * dx, py - t * dy)


class RiverEnv(gym.Env):
    """Gymnasium env `rivernav/RiverNav-v0`: 36-dim float32 state in [-1, 1], `Discrete(5)` heading changes.

    With `EnvConfig.world.speed_levels` of n levels the actions are `Discrete(5 n)` (heading x speed level,
    `rivernav.env.actions`); `action_for(turn, speed_level)` names one, `speed_through_water` (m/s) and
    `speed_level` (the commanded share) say how fast the vessel sails now. The default, one level, is the
    paper's five actions. `EnvConfig.world.dynamics` picks how the vessel follows an action (`rivernav.env.dynamics`).

    `reset(seed=..., options={"map": name or GridMap, "start": (x, y), "goal": (x, y), "path": (N, 2),
    "traffic": {"positions": (K, 2), "velocities": (K, 2), "redraw": bool, "behaviours": [...]}})`
    ("behaviours", one per target: `rivernav.env.scripted_traffic`, scripted targets instead of the map's traffic);
    any option left out is drawn from the seed (start, goal) or planned (path, with A*). A "heading"
    option (radians, CCW from east) sets the initial heading; by default the bow points along the path.
    Options are checked before anything changes; an unknown or non-finite one is a RivernavError.

    `info["outcome"]` says how the episode stands, in the kit's vocabulary (`rivernav.env.episode`):
    "running", then "success", "land", "vessel" (terminated) or "timeout" (truncated). `info` also
    carries `is_success` (Gymnasium's convention), the collision kind, energy used (J), distance to
    goal, path deviation, progress (m) and the reward terms.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config: EnvConfig | None = None, render_mode=None):
        self.config = config or EnvConfig()
        self.rewards = self.config.reward
        if render_mode not in (None, "rgb_array"):
            raise RivernavError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(OBS_DIM,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(N_ACTIONS * len(self.config.world.speed_levels))
        self.vessel = default_vessel()
        self.speed = float(self.config.world.speed_m_s or self.vessel.service_speed)  # m/s, full speed (level 1.0)
        # m/s and J per step at each speed level; the vessel sails at the level its last action chose.
        self.level_speeds = [level * self.speed for level in self.config.world.speed_levels]
        self.level_energies = [float(self.vessel.power(v)) * self.config.world.step_s for v in self.level_speeds]
        self.speed_through_water, self.energy_per_step, self.speed_level = self.speed, self.level_energies[0], 1.0
        self.dynamics = make_dynamics(self.config.world.dynamics, self.speed)  # None: the kinematic vessel
        self.velocity_scale = self.config.sensing.velocity_scale_m_s or 2.0 * self.speed
        # What our vessel senses of the traffic (rivernav.env.sensing): exact unless the traffic model sets noise;
        # through a target tracker (rivernav.env.tracking) if it asks for one.
        seen = self.config.sensing
        sensing = Sensing(seen.observation_noise, seen.sensor_range_m, self.velocity_scale, tracking=seen.tracking)
        self.sensor = env_sensor(sensing, self.config.world.step_s, self.config.sensing.sensor_range_m)
        self._set_map(self.config.world.map_name)
        self.guide: PathGuide | None = None

    # ----- world -----------------------------------------------------------------------------
    def _set_map(self, name_or_grid) -> None:
        grid = load_map(name_or_grid)  # a name, a path or a GridMap
        if getattr(self, "grid", None) is grid:
            return
        self.grid = grid
        self.flow = flow_for(grid, float(self.config.world.mean_current_m_s))
        self.max_current = self.flow.max_speed  # a property computed over the whole grid: read it once
        self.current_at = PointCurrent(self.flow)
        # Land is surely out of reach of a step that starts this far from it (see collision.tracks_clear).
        self.land_margin = self.config.world.land_clearance_m + math.sqrt(2.0) * grid.resolution
        traffic, clearance = self.config.traffic, self.config.episode.clearance_m  # rivernav.env.traffic's protocol
        self.traffic = self._map_traffic = traffic.model.build(grid, traffic, self.speed, clearance)  # spawned at reset
        self._background = None  # render cache

    def _route(self, options: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(start, goal, path) from the options, drawing or planning what is missing."""
        cfg = self.config
        path = options.get("path")
        if path is not None:
            path = as_points(path, "options['path']")
            if not np.isfinite(path).all():
                raise RivernavError("options['path'] holds NaN or infinite coordinates; give finite (x, y) metres")
            start = self.grid.validate_point(options.get("start", path[0]), "start", cfg.world.land_clearance_m)
            goal = self.grid.validate_point(options.get("goal", path[-1]), "goal", cfg.world.land_clearance_m)
            # Used as given (its legs are not re-checked); a start or goal off its ends is joined straight on.
            return start, goal, np.vstack((start[None], path, goal[None]))
        if "start" in options or "goal" in options:
            if "start" not in options or "goal" not in options:
                raise RivernavError("options need both 'start' and 'goal' (or a 'path'), not just one")
            start = self.grid.validate_point(options["start"], "start", cfg.episode.clearance_m)
            goal = self.grid.validate_point(options["goal"], "goal", cfg.episode.clearance_m)
            apart = math.hypot(*(goal - start))
            if apart <= (radius := cfg.episode.goal_radius_m):
                raise RivernavError(f"start {tuple(start)} and goal {tuple(goal)} are {apart:.0f} m apart, within "
                                    f"the goal radius ({radius:g} m): the episode would end at once; "
                                    f"pick a goal further than {radius:g} m from the start")
            path = self._plan(start, goal)
            if path is None:
                raise RivernavError(f"no water route from start {tuple(start)} to goal {tuple(goal)} "
                                    f"at clearance {cfg.episode.clearance_m} m on map {self.grid.name!r}")
            return start, goal, path
        return self._draw_route()

    def _plan(self, start, goal) -> np.ndarray | None:
        problem = PlanningProblem(self.grid, tuple(start), tuple(goal), clearance=self.config.episode.clearance_m)
        result = route_planner().plan(problem, budget=PLAN_BUDGET)
        return result.path if result.solved and len(result.path) >= 2 else None

    def _route_distance_range(self) -> tuple[float, float]:
        """`route_distance`, shrunk to fit maps smaller than it (at most 0.3 and 1 x the map diagonal)."""
        lo, hi = self.config.episode.route_distance_m
        diag = math.hypot(self.grid.width, self.grid.height)
        lo = min(lo, 0.3 * diag)
        return lo, max(min(hi, diag), lo)

    def _draw_route(self):
        cfg, rng = self.config, self.np_random
        lo, hi = self._route_distance_range()
        for _ in range(ROUTE_ATTEMPTS):
            start = self.grid.sample_free(1, rng, cfg.episode.clearance_m)
            goals = self.grid.sample_free(ROUTE_CANDIDATES, rng, cfg.episode.clearance_m)
            dist = np.hypot(*(goals - start).T)
            ok = (dist >= lo) & (dist <= hi) & self.grid.connected(np.repeat(start, len(goals), 0), goals,
                                                                  cfg.episode.clearance_m)
            if not ok.any():
                continue
            goal = goals[np.flatnonzero(ok)[0]]
            path = self._plan(start[0], goal)
            length = None if path is None else PathGuide(path, cfg.sensing.waypoint_spacing_m, 1.0).length
            if length is not None and length <= cfg.episode.max_route_length_m:
                return start[0], goal, path
        raise RivernavError(
            f"could not draw a start and goal {lo:.0f}-{hi:.0f} m apart on connected water of map "
            f"{self.grid.name!r} in {ROUTE_ATTEMPTS} tries; lower EnvConfig.episode.route_distance_m or pass options"
        )

    # ----- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None and not is_count(seed):
            raise RivernavError(f"seed must be a whole number >= 0 or None, e.g. reset(seed=0), got {seed!r}")
        options = _checked_options(options)
        before = dict(self.__dict__)  # reset replaces attributes, so a shallow copy restores them all
        try:
            return self._reset(seed, options)
        except RivernavError:  # a failed reset changes nothing: the env is as it was (episode, map, rng)
            self.__dict__.clear()
            self.__dict__.update(before)
            raise

    def _reset(self, seed: int | None, options: dict):
        super().reset(seed=seed)
        self.sensor = self.sensor.started(self.np_random)  # its own stream: the traffic's draws stay as they are
        if "map" in options:
            self._set_map(options["map"])
        cfg = self.config
        self.start, self.goal, path = self._route(options)
        step_length = self.speed * cfg.world.step_s
        # Window of the path projection: the most arc length one step can gain, twice over (corners).
        self.guide = PathGuide(path, cfg.sensing.waypoint_spacing_m,
                               2.0 * (self.speed + self.max_current) * cfg.world.step_s)
        self.position = self.start.astype(float).copy()
        lead = self.guide.points[1] - self.guide.points[0]  # the guide has dropped repeated points
        self.heading = options.get("heading", math.atan2(lead[1], lead[0]))
        self.speed_through_water, self.energy_per_step, self.speed_level = self.speed, self.level_energies[0], 1.0
        if self.dynamics is not None:  # straight ahead at full speed, rudder amidships
            self.dynamics.reset(self.heading, self.speed)
        self.ground_velocity = self._ground_velocity()
        self.progress, self.deviation = self.guide.project(self.position, 0.0)
        # Targets with behaviours (options["traffic"]["behaviours"]) sail as scripted; else the map's traffic.
        self.traffic = scripted_traffic(self.grid, options.get("traffic")) or self._map_traffic
        if options.get("traffic") is not None:
            placed = options["traffic"]
            self.traffic.place(placed["positions"], placed["velocities"], placed.get("redraw", True))
        else:
            self.traffic.spawn(self.np_random, self.guide.distance_to, cfg.traffic.spawn_corridor_m, self.position,
                               cfg.traffic.spawn_min_distance_m)
        self.steps, self.energy_used = 0, 0.0
        self.steps_since_clear: int | None = None  # None until the first traffic encounter ends
        self.in_encounter = False
        sailing_steps = self.guide.length / step_length
        episode = cfg.episode
        self.step_limit = min(episode.max_episode_steps, math.ceil(episode.time_limit_factor * sailing_steps) + 20)
        self.outcome = RUNNING
        obs, self.last_parts = self._observe()
        return obs, self._info(None, {})

    def step(self, action):
        if getattr(self, "outcome", RUNNING) != RUNNING:  # a finished episode stays finished: no sailing on land
            raise RivernavError(f"the episode has ended ({self.outcome}); call reset() to start another")
        action = action.item() if isinstance(action, np.ndarray) and action.ndim == 0 else action
        if not is_count(action):  # a bool, a float (2.0, inf, nan) or text is not an action, never rounded
            raise RivernavError(f"action must be an int in 0..{self.action_space.n - 1} (one of the "
                                f"{self.action_space.n} actions), got {action!r} ({type(action).__name__})")
        if self.guide is None:
            raise RivernavError("call reset() before step()")
        turn, level = decode_action(action, len(self.level_speeds))
        self.speed_level, self.energy_per_step = self.config.world.speed_levels[level], self.level_energies[level]
        if self.dynamics is None:
            self.speed_through_water = self.level_speeds[level]
        cfg, rw = self.config, self.rewards
        breach = False  # the COLREG term, judged on the state the agent saw (before this step's turn)
        if cfg.reward.colregs_breach:
            from rivernav.colregs.reward import breaches_duty

            breach = breaches_duty(self.colregs_duty(), turn)
        if self.dynamics is None:
            self.heading = wrap_angle(self.heading + turn * cfg.world.heading_step_rad)
            self.ground_velocity = self._ground_velocity()
            motion = self.ground_velocity * cfg.world.step_s
        else:
            motion = self._sail(self.heading + turn * cfg.world.heading_step_rad, self.level_speeds[level])
        old_pos, old_traffic = self.position, self.traffic.positions
        self.position = old_pos + motion
        self.traffic.step(cfg.world.step_s, self.np_random, own=(self.position, self.ground_velocity))
        self.steps += 1
        self.energy_used += self.energy_per_step

        hit_land = self._hits_land(old_pos, self.position)
        gaps = closest_approach(old_traffic - old_pos, self.traffic.positions - self.position)
        nearest_gap = float(gaps.min()) if len(gaps) else math.inf
        hit_vessel = nearest_gap <= cfg.world.safe_radius_m
        at_goal = _segment_point_distance(old_pos, self.position, self.goal) <= cfg.episode.goal_radius_m
        collision = LAND if hit_land else VESSEL if hit_vessel else None

        progress, self.deviation = self.guide.project(self.position, self.progress)
        terms = {
            "progress": rw.progress * (progress - self.progress),
            "step": rw.step_cost,
            "deviation": rw.deviation * self.deviation,
            "safe": self._safe_term(nearest_gap),
            "terminal": 0.0,
        }
        if cfg.reward.colregs_breach:  # the term exists only when switched on: the paper's episodes stay as they were
            terms["colregs"] = cfg.reward.colregs_breach if breach else 0.0
        self.progress = progress
        if collision == LAND:
            terms["terminal"] = rw.land_collision
        elif collision == VESSEL:
            terms["terminal"] = rw.vessel_collision
        elif at_goal:
            terms["terminal"] = rw.goal
        terminated = collision is not None or bool(at_goal)
        truncated = not terminated and self.steps >= self.step_limit
        self.outcome = collision or (SUCCESS if at_goal else TIMEOUT if truncated else RUNNING)
        obs, self.last_parts = self._observe()
        return obs, float(sum(terms.values())), terminated, truncated, self._info(collision, terms)

    def set_path(self, path) -> np.ndarray:
        """Replace the global route mid-episode (a replan from the current pose); returns the new observation.

        Progress restarts on the new route, so the progress reward keeps paying per metre gained.
        """
        if self.guide is None:
            raise RivernavError("call reset() before set_path()")
        path = np.vstack((self.position[None], as_points(path, "path")))
        self.guide = PathGuide(path, self.config.sensing.waypoint_spacing_m, self.guide.window)
        self.progress, self.deviation = self.guide.project(self.position, 0.0)
        obs, self.last_parts = self._observe(fresh=False)  # the same step: the same sensed traffic
        return obs

    def _safe_term(self, nearest_gap: float) -> float:
        """The paper's safe-navigation reward, safe_bonus * gamma**n, n = steps since getting clear of traffic."""
        if nearest_gap <= self.config.reward.caution_radius_m:
            self.in_encounter, self.steps_since_clear = True, None
            return 0.0
        if self.in_encounter:
            self.in_encounter, self.steps_since_clear = False, 0
        if self.steps_since_clear is None:
            return 0.0
        bonus = self.rewards.safe_bonus * self.rewards.gamma**self.steps_since_clear
        self.steps_since_clear += 1
        return bonus

    def _sail(self, heading: float, speed: float) -> np.ndarray:
        """One step on a dynamic rung (`rivernav.env.dynamics`): the autopilot steers for `heading`, the engine
        for `speed` m/s; the current at the step's start carries the vessel, as in the kinematic step. Energy,
        as there: the VesselModel's power at the commanded speed (the engine's setting). Returns the step's
        displacement."""
        dt = self.config.world.step_s
        cu, cv = self.current_at(self.position[0], self.position[1])
        heading, through_water, velocity, _ = self.dynamics.advance(heading, speed, dt)
        self.heading = wrap_angle(heading)
        self.speed_through_water = math.hypot(velocity[0], velocity[1])
        self.ground_velocity = velocity + (cu, cv)
        return through_water + (cu * dt, cv * dt)

    def _ground_velocity(self) -> np.ndarray:
        cu, cv = self.current_at(self.position[0], self.position[1])
        v = self.speed_through_water
        return np.array([v * math.cos(self.heading) + cu, v * math.sin(self.heading) + cv])

    def _hits_land(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the track a -> b touches land (exact; the cheap scalar test settles most steps)."""
        row, col = self._cell(a)
        step = math.hypot(b[0] - a[0], b[1] - a[1])
        inside = 0.0 <= b[0] < self.grid.width and 0.0 <= b[1] < self.grid.height
        if inside and 0 <= row < self.grid.shape[0] and 0 <= col < self.grid.shape[1]:
            if self.grid.distance_field.item(row, col) - self.land_margin > step:
                return False
        return not self.grid.segments_free(a[None], b[None], self.config.world.land_clearance_m)[0]

    def _cell(self, p: np.ndarray) -> tuple[int, int]:
        res = self.grid.resolution
        return math.floor(self.grid.shape[0] - p[1] / res), math.floor(p[0] / res)

    def _observe(self, fresh: bool = True):
        if fresh:  # one sensing sample per step, shared by the observation and sensed_traffic()
            self.sensor.sample(len(self.traffic.positions))
            self.sensor.track(self.position, self.traffic.positions, self.traffic.velocities)
        waypoints = self.guide.next_waypoints(self.progress, N_WAYPOINTS)
        sensed = self.sensor.sense(self.traffic.positions, self.traffic.velocities)
        return observe(self.grid, self.position, self.heading, self.ground_velocity, self.goal, waypoints, *sensed,
                       self.config.sensing.sensor_range_m, self.velocity_scale)

    def _info(self, collision, terms) -> dict:
        return {
            "outcome": self.outcome,
            "is_success": self.outcome == SUCCESS,
            "collision": collision,
            "energy_used": self.energy_used,
            "distance_to_goal": float(math.hypot(*(self.goal - self.position))),
            "path_deviation": self.deviation,
            "progress": self.progress,
            "route_length": self.guide.length,
            "steps": self.steps,
            "reward_terms": terms,
        }

    # ----- what a navigator may read --------------------------------------------------------
    def decode(self, obs: np.ndarray) -> ObservationView:
        """`obs` by name, in metres, with this env's sensor range and velocity scale."""
        return decode(obs, self.config.sensing.sensor_range_m, self.velocity_scale)

    @property
    def traffic_positions(self) -> np.ndarray:
        """(K, 2) metres: every other vessel's true position now (a copy)."""
        return self.traffic.positions.copy()

    def sensed_traffic(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions m, velocities m/s) of the vessels sensed within sensor range: all a navigator can know of.

        As sensed this step (`rivernav.env.sensing`): with observation noise, the same noisy sample as the
        observation's, and "within range" judged on the sensed positions; without, the true values."""
        positions, velocities = self.sensor.sense(self.traffic.positions, self.traffic.velocities)
        seen = np.flatnonzero(np.hypot(*(positions - self.position).T) <= self.config.sensing.sensor_range_m)
        return positions[seen], velocities[seen]

    def tracks(self, coasting: bool = False):
        """The tracked vessels a navigator sees this step (`rivernav.env.tracking.Tracks`), as `sensed_traffic()`;
        with `coasting`, also those whose track coasts through a missed detection. Without tracking each vessel
        sensed this step is its own track (identity = its index, the raw sample, age = the episode's steps + 1)."""
        if self.sensor.sensing.tracking:
            return self.sensor.tracks(self.position, coasting)
        from rivernav.env.tracking import Tracks

        positions, velocities = self.sensor.sense(self.traffic.positions, self.traffic.velocities)
        seen = np.flatnonzero(np.hypot(*(positions - self.position).T) <= self.config.sensing.sensor_range_m)
        return Tracks(seen, seen.copy(), positions[seen], velocities[seen], np.full(len(seen), self.steps + 1))

    def colregs_duty(self) -> np.ndarray:
        """(m,) bool, for the vessels in the current observation (nearest first): whether each puts our vessel
        under a duty to turn to starboard now (`rivernav.colregs.reward.starboard_duty`: head-on or crossing
        give-way with a risk of collision, DCPA < RISK_DCPA_RADII safe radii), read from their true state.
        `EnvConfig.reward.colregs_breach` is paid on a step that does not turn to starboard under such a duty."""
        from rivernav.colregs import RISK_DCPA_RADII
        from rivernav.colregs.reward import starboard_duty

        seen = self.last_parts["seen"]
        return starboard_duty(self.position, self.heading, self.ground_velocity, self.traffic.positions[seen],
                              self.traffic.velocities[seen], RISK_DCPA_RADII * self.config.world.safe_radius_m)

    def action_for(self, turn: int, speed_level: float = 1.0) -> int:
        """The action that turns `turn` heading steps (-2..2) at `speed_level`, one of `WorldConfig.speed_levels`."""
        levels = self.config.world.speed_levels
        if speed_level not in levels:
            raise RivernavError(f"speed_level {speed_level!r} is not one of this env's EnvConfig.world.speed_levels "
                                f"{levels}; pick one of them (or add it to speed_levels)")
        return action_index(turn, levels.index(speed_level))

    def route_ahead(self, length: float, spacing: float) -> np.ndarray:
        """Points every `spacing` metres along the global route from the vessel's progress, `length` metres on."""
        return self.guide.point_at(self.progress + np.arange(0.0, length, spacing))

    # ----- inspection and drawing ------------------------------------------------------------
    def nearest_obstacles(self) -> np.ndarray:
        """Indices of the (up to three) obstacles in the current observation, nearest first (as sensed)."""
        positions, _ = self.sensor.sense(self.traffic.positions, self.traffic.velocities)
        return nearest_obstacles(self.position, positions, 3, self.config.sensing.sensor_range_m)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from rivernav.env.render import render_rgb

        return render_rgb(self)
