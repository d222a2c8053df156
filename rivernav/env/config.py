"""The configs of `RiverEnv`, one per concern, gathered in `EnvConfig`.

    EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0))

- `WorldConfig`: the waterway, its clock and own ship's physics (map, current, step, speed, dynamics, contact radii);
- `TrafficConfig`: the other vessels (how many, where they spawn, the traffic model that moves them);
- `SensingConfig`: what own ship senses of them and of its route (range, noise, tracking, waypoint spacing);
- `RewardConfig`: the reward terms (Eqs. 6-8) and the radius that ends an encounter for the safe term;
- `EpisodeConfig`: how an episode is drawn and ends (route length, clearance, goal radius, time limit).

Sweeps and training profiles set the env with flat settings (`{"n_obstacles": 40, "mean_current": 1.0}`, the
columns of the shipped sweep tables): `FLAT_SETTINGS` maps each flat key to its concern's field, here and only
here; `EnvConfig.from_settings(settings)` builds a config from them.

The paper fixes the state (36 numbers: `rivernav.env.observation`'s five waypoints and three obstacles), the
action count (5), the traffic model (10 obstacles, constant velocity plus Gaussian noise, fixed speed) and the
discount (0.9), but prints neither its time step, its sensor range nor its reward constants (Eqs. 5-8). Each
value below says which it is: "paper" for what the paper states, "our choice, because ..." for the rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from rivernav.env.actions import check_speed_levels
from rivernav.env.dynamics import check_dynamics
from rivernav.env.sensing import checked_sigma
from rivernav.env.traffic import PaperTraffic, TrafficModel, traffic_model_from
from rivernav.errors import RivernavError, is_count
from rivernav.flow import MEAN_CURRENT


@dataclass(frozen=True)
class WorldConfig:
    """The waterway, its clock and own ship's physics; metres, seconds, radians."""

    map_name: str = "achao"  # paper: the Achao waterway (data/maps/achao.npz); any load_map name or path
    mean_current_m_s: float = MEAN_CURRENT  # mean river current of FlowField.from_map (the kit's one default)
    step_s: float = 5.0  # s per step; our choice: 15 m per step at 3 m/s, so a 2-4 km route is ~150-400 steps
    speed_m_s: float | None = None  # through water; None = the VesselModel's service speed (~3 m/s)
    heading_step_rad: float = np.deg2rad(15.0)  # d of Eq. 5 (actions -2d..+2d); our choice: 3 deg/s turn rate
    # Shares of the service speed a navigator may command (rivernav.env.actions): the action space is
    # Discrete(5 x len(speed_levels)), actions 0-4 the paper's heading changes at full speed. Not in the
    # paper: (1.0,) = the paper's five actions at one speed; e.g. (1.0, 0.5, 0.0) lets a navigator slow
    # down or stop (Rule 8(e)).
    speed_levels: tuple[float, ...] = (1.0,)
    # How the vessel moves (rivernav.env.dynamics): "kinematic" (the paper's: the heading steps at once),
    # "nomoto" (first-order yaw and surge lags) or "mmg" (the 3-DOF MMG KVLCC2, Froude-scaled); on the
    # last two an action commands a heading and a speed that an autopilot and the engine follow.
    dynamics: str = "kinematic"
    safe_radius_m: float = 50.0  # vessel contact distance (paper names it, no value); our choice: ~2 ship lengths
    land_clearance_m: float = 0.0  # the vessel hits land when its track enters a land cell (beam < 1 cell)

    def __post_init__(self):
        _check_types(self)
        # A list (as a sweep's JSON settings give it) is the same levels: kept as a tuple, so the config hashes.
        object.__setattr__(self, "speed_levels", check_speed_levels(self.speed_levels))
        check_dynamics(self.dynamics)
        _check_positive(self, ("step_s", "heading_step_rad", "safe_radius_m"))
        if self.land_clearance_m < 0:
            raise RivernavError(f"WorldConfig.land_clearance_m must be >= 0, got {self.land_clearance_m}")
        if self.speed_m_s is not None and self.speed_m_s <= 0:
            raise RivernavError(f"WorldConfig.speed_m_s must be > 0 (or None for the service speed), "
                                f"got {self.speed_m_s}")
        from rivernav.flow import check_mean_current  # beside the FlowField that takes it: one range for both

        check_mean_current(self.mean_current_m_s, "WorldConfig.mean_current_m_s")


@dataclass(frozen=True)
class TrafficConfig:
    """The other vessels: how many, where they spawn, and the traffic model (`rivernav.env.traffic`) that moves them."""

    n_obstacles: int = 10  # paper: ten moving obstacles
    spawn_corridor_m: float = 800.0  # obstacles spawn within this of the path; our choice, see RiverEnv docs
    spawn_min_distance_m: float = 400.0  # none spawns this close to the start; our choice: > safe + 20 steps
    # The paper's random obstacles (PaperTraffic) read these three; other models have their own settings.
    obstacle_speed_ratio: float = 0.3  # paper: "about 0.3 times the actual speed", read as 0.3 x vessel speed
    obstacle_noise_m: float = 1.0  # std of the Gaussian position noise per step (paper: sigma, no value); our choice
    redraw_s: float = 30.0  # between heading re-draws; paper 5 s in its pixel clock, see RiverEnv docs
    model: TrafficModel = field(default_factory=PaperTraffic)  # PaperTraffic(): the paper's; FairwayTraffic(): vessels

    def __post_init__(self):
        _check_types(self)
        object.__setattr__(self, "model", traffic_model_from(self.model))
        if not is_count(self.n_obstacles):
            raise RivernavError(f"TrafficConfig.n_obstacles must be a whole number >= 0, got {self.n_obstacles!r}")
        _check_positive(self, ("redraw_s",))
        for name in ("spawn_corridor_m", "spawn_min_distance_m", "obstacle_speed_ratio", "obstacle_noise_m"):
            if getattr(self, name) < 0:
                raise RivernavError(f"TrafficConfig.{name} must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class SensingConfig:
    """What own ship senses (`rivernav.env.sensing`, `rivernav.env.tracking`) of the traffic and its route."""

    sensor_range_m: float = 500.0  # tentacles and obstacle perception; our choice: ~33 steps, well past stopping
    waypoint_spacing_m: float = 100.0  # between the 5 observed waypoints; our choice: the next 500 m = sensor range
    velocity_scale_m_s: float | None = None  # divides relative velocities; None = 2 x vessel speed (head-on max)
    observation_noise: float = 0.0  # sigma, a share of the values' scale (rivernav.env.sensing); 0 = exact (paper)
    tracking: bool = False  # navigators read a target tracker's estimates (rivernav.env.tracking); False = raw

    def __post_init__(self):
        checked_sigma(self.observation_noise, "SensingConfig.observation_noise")  # its own message, as Sensing's
        _check_types(self)
        _check_positive(self, ("sensor_range_m", "waypoint_spacing_m"))
        if self.velocity_scale_m_s is not None and self.velocity_scale_m_s <= 0:
            raise RivernavError(f"SensingConfig.velocity_scale_m_s must be > 0 (or None), "
                                f"got {self.velocity_scale_m_s}")
        if not isinstance(self.tracking, bool | np.bool_):
            raise RivernavError(f"SensingConfig.tracking must be True or False, got {self.tracking!r}")


@dataclass(frozen=True)
class RewardConfig:
    """Reward constants (the paper's Eqs. 6-8 name the terms but print no numbers).

    Scale: following the path for one step earns about progress * step length = 0.1 * 15 m = 1.5,
    so with gamma = 0.9 a steady course is worth ~14; a terminal penalty of -50 outweighs any short
    detour, and is seen by the agent ~10-20 steps (150-300 m) ahead, within its 500 m tentacles.
    """

    land_collision: float = -50.0  # terminal (Eq. 6, "sails into a black square"); our value, ~3.5x a course's worth
    vessel_collision: float = -50.0  # terminal, within the safe radius of an obstacle (paper); same scale as land
    goal: float = 50.0  # terminal, within the goal radius (Eq. 8); our value, symmetric with the penalties
    progress: float = 0.1  # per metre of arc length gained along the global path (Eq. 7); our value, see above
    step_cost: float = -0.1  # every step (Eq. 7 "decreasing reward"); our value: time pressure, 1/15 of progress
    deviation: float = -0.001  # per metre off the path, per step; our choice: keeps to the planned (land-clear) line
    safe_bonus: float = 0.5  # safe-navigation term r = safe_bonus * gamma**n (paper, no value), see RiverEnv
    gamma: float = 0.9  # discount of the safe-navigation term: the paper's Table 1 gamma
    # m, traffic closer than this interrupts "safe navigation" (the safe term); our choice: 3 safe radii
    caution_radius_m: float = 150.0
    # Per step that breaches a duty to turn to starboard (rivernav.colregs.reward: head-on or crossing give-way,
    # Rules 14-15); not in the paper: 0 = off (the paper's reward). The colregs profile: -1.0, see profiles.py.
    colregs_breach: float = 0.0

    def __post_init__(self):
        _check_types(self)
        if not 0 < self.gamma <= 1:
            raise RivernavError(f"RewardConfig.gamma must be in (0, 1], got {self.gamma}")
        for name in ("land_collision", "vessel_collision", "step_cost", "deviation", "colregs_breach"):
            if getattr(self, name) > 0:
                raise RivernavError(f"RewardConfig.{name} is a penalty and must be <= 0, got {getattr(self, name)}")
        for name in ("goal", "progress", "safe_bonus"):
            if getattr(self, name) < 0:
                raise RivernavError(f"RewardConfig.{name} is a reward and must be >= 0, got {getattr(self, name)}")
        _check_positive(self, ("caution_radius_m",))


@dataclass(frozen=True)
class EpisodeConfig:
    """How an episode without options is drawn, and when it ends."""

    route_distance_m: tuple[float, float] = (2000.0, 4000.0)  # start-goal straight-line range ("a few km", issue)
    max_route_length_m: float = 6000.0  # longer planned routes are redrawn; our choice: bounds episode length
    clearance_m: float = 50.0  # from land for start, goal and the planned path; our choice: 2 cells at 25 m
    goal_radius_m: float = 60.0  # the episode succeeds within this distance of the goal; our choice: 4 steps
    time_limit_factor: float = 2.5  # the episode truncates after this x the route's sailing time; our choice
    max_episode_steps: int = 1000  # hard cap, also the registered TimeLimit; our choice: > 2.5 x 6 km / 15 m

    def __post_init__(self):
        _check_types(self)
        _check_positive(self, ("goal_radius_m", "max_route_length_m", "time_limit_factor"))
        lo, hi = self.route_distance_m
        if not 0 < lo <= hi:
            raise RivernavError(f"EpisodeConfig.route_distance_m must be (min, max) metres with 0 < min <= max, "
                                f"got {lo, hi}")
        if self.clearance_m < 0:
            raise RivernavError(f"EpisodeConfig.clearance_m must be >= 0, got {self.clearance_m}")
        if not is_count(self.max_episode_steps, 1):
            raise RivernavError(f"EpisodeConfig.max_episode_steps must be a whole number >= 1, "
                                f"got {self.max_episode_steps!r}")


CONCERNS = {"world": WorldConfig, "traffic": TrafficConfig, "sensing": SensingConfig, "reward": RewardConfig,
            "episode": EpisodeConfig}


@dataclass(frozen=True)
class EnvConfig:
    """Everything `RiverEnv` is built from, one config per concern (each defaults to the paper's setting)."""

    world: WorldConfig = field(default_factory=WorldConfig)
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)

    def __post_init__(self):
        for name, kind in CONCERNS.items():
            if not isinstance(getattr(self, name), kind):
                raise RivernavError(f"EnvConfig.{name} must be a {kind.__name__}, got {getattr(self, name)!r}; "
                                    f"for flat settings use EnvConfig.from_settings")
        if self.reward.caution_radius_m < self.world.safe_radius_m:
            raise RivernavError("RewardConfig.caution_radius_m must be >= WorldConfig.safe_radius_m")

    @classmethod
    def from_settings(cls, settings: dict | None = None, **more) -> EnvConfig:
        """An EnvConfig from flat settings (`FLAT_SETTINGS`' keys: a sweep condition's, a profile's); others default."""
        return cls().with_settings({**(settings or {}), **more})

    def with_settings(self, settings: dict | None = None, **more) -> EnvConfig:
        """This config with the flat settings (`FLAT_SETTINGS`' keys) changed; an unknown key is a RivernavError."""
        settings = {**(settings or {}), **more}
        unknown = sorted(set(settings) - set(FLAT_SETTINGS))
        if unknown:
            raise RivernavError(f"unknown env setting(s) {unknown}; the env settings are {', '.join(FLAT_SETTINGS)}")
        changes: dict[str, dict] = {name: {} for name in CONCERNS}
        for key, value in settings.items():
            if key == "traffic":
                model, sensing = _split_traffic(value)
                changes["traffic"]["model"] = model
                changes["sensing"].update(sensing)
            else:
                concern, name = FLAT_SETTINGS[key]
                changes[concern][name] = value
        return replace(self, **{c: replace(getattr(self, c), **kw) for c, kw in changes.items() if kw})


# Flat setting (sweep conditions, profiles, shipped sweep tables' columns) -> (concern, field): the one map.
FLAT_SETTINGS = {
    "map_name": ("world", "map_name"),
    "mean_current": ("world", "mean_current_m_s"),
    "dt": ("world", "step_s"),
    "speed": ("world", "speed_m_s"),
    "heading_step": ("world", "heading_step_rad"),
    "speed_levels": ("world", "speed_levels"),
    "dynamics": ("world", "dynamics"),
    "safe_radius": ("world", "safe_radius_m"),
    "land_clearance": ("world", "land_clearance_m"),
    "n_obstacles": ("traffic", "n_obstacles"),
    "traffic_corridor": ("traffic", "spawn_corridor_m"),
    "traffic_min_distance": ("traffic", "spawn_min_distance_m"),
    "obstacle_speed_ratio": ("traffic", "obstacle_speed_ratio"),
    "obstacle_noise": ("traffic", "obstacle_noise_m"),
    "traffic_redraw_s": ("traffic", "redraw_s"),
    # A dict {"kind": a TRAFFIC_MODELS name, its settings..., "observation_noise", "tracking"} (the sensing
    # keys go to SensingConfig), or a TrafficModel: see _split_traffic.
    "traffic": ("traffic", "model"),
    "sensor_range": ("sensing", "sensor_range_m"),
    "waypoint_spacing": ("sensing", "waypoint_spacing_m"),
    "velocity_scale": ("sensing", "velocity_scale_m_s"),
    "observation_noise": ("sensing", "observation_noise"),
    "tracking": ("sensing", "tracking"),
    "caution_radius": ("reward", "caution_radius_m"),
    "colregs_reward": ("reward", "colregs_breach"),
    "route_distance": ("episode", "route_distance_m"),
    "max_route_length": ("episode", "max_route_length_m"),
    "clearance": ("episode", "clearance_m"),
    "goal_radius": ("episode", "goal_radius_m"),
    "time_limit_factor": ("episode", "time_limit_factor"),
    "max_episode_steps": ("episode", "max_episode_steps"),
}
SENSING_IN_TRAFFIC = ("observation_noise", "tracking")  # a flat "traffic" dict's keys that set the sensing


def _split_traffic(value) -> tuple[TrafficModel, dict]:
    """(traffic model, sensing changes) of a flat "traffic" setting: a TrafficModel, or a dict naming one by
    "kind" (default "fairway") with its settings, and optionally "observation_noise" and "tracking"."""
    if not isinstance(value, dict):
        return traffic_model_from(value), {}
    sensing = {k: value[k] for k in SENSING_IN_TRAFFIC if k in value}
    return traffic_model_from({k: v for k, v in value.items() if k not in SENSING_IN_TRAFFIC}), sensing


def _check_positive(config, names) -> None:
    for name in names:
        value = getattr(config, name)
        if not (np.isfinite(value) and value > 0):
            raise RivernavError(f"{type(config).__name__}.{name} must be a positive finite number, got {value}")


def _check_types(config) -> None:
    """Whole numbers where a count is meant, finite real numbers where a float is: refused, never coerced.

    Fields typed `float | None` may be None; other fields (names, tuples, models) are not checked here.
    """
    for f in fields(config):
        value, kind = getattr(config, f.name), str(f.type)
        if kind == "int" and not is_count(value, -np.inf):
            raise RivernavError(f"{type(config).__name__}.{f.name} must be a whole number, got {value!r}")
        if kind.startswith("float") and not (value is None and kind.endswith("None")):
            real = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
            if not (real and np.isfinite(value)):
                raise RivernavError(f"{type(config).__name__}.{f.name} must be a finite number, got {value!r} "
                                    f"(default: {f.default!r})")
