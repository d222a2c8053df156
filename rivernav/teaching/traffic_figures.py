"""Notebook 06's pictures of the traffic models: each one sailed by the package, then drawn.

- `sail_traffic` + `draw_traffic`: the traffic of an `EnvConfig` on its own for a while (the paper's
  random obstacles, fairway vessels upbound and downbound, ferries), tracks coloured by what each vessel is;
- `draw_time_distance`: fairway vessels' arc length along the fairway against time, the traffic
  engineer's picture of who overtakes whom (and who would overtake us);
- `give_way_encounter` + `draw_give_way`: one scripted encounter sailed twice, by a vessel that gives
  way and by one that does not;
- `sensing_snapshots` + `draw_sensing`: the same moment of an episode sensed at several noise levels,
  true against sensed positions and velocities;
- `noise_runs` + `noise_summary` + `noise_verdicts`: what the noise does to a navigator, the same seeded
  episodes at every noise level;
- `narrows_encounter` + `draw_narrows`: the inland narrows rule (an upbound vessel waits for a downbound
  one) on a pinched channel, on and off.

The `sail_*`/`*_encounter`/`*_snapshots` functions return plain arrays (tested headless); the `draw_*`
functions only draw them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from matplotlib.patches import Circle

from rivernav.env import EnvConfig, RiverEnv, SensingConfig, TrafficConfig, WaypointFollower, WorldConfig
from rivernav.env.render import map_image
from rivernav.env.sensing import STUDY_SIGMAS
from rivernav.env.traffic import TrafficModel
from rivernav.env.vessel_traffic import DOWNBOUND, UPBOUND, FairwayTraffic, VesselTraffic
from rivernav.errors import RivernavError, is_count
from rivernav.maps import GridMap, load_map

ROLE_COLOURS = {"obstacle": "tab:orange", "downbound": "tab:blue", "upbound": "tab:red", "ferry": "tab:purple"}
OPEN_BAY = np.array([16000.0, 11000.0])  # m: Achao's open bay, about 1 km of water every way


@dataclass
class TrafficRun:
    """Traffic sailed on its own for `steps` steps of `dt` s from a seeded reset of `env`."""

    env: RiverEnv
    times: np.ndarray  # (T + 1,) s
    positions: np.ndarray  # (T + 1, K, 2) m
    velocities: np.ndarray  # (T + 1, K, 2) m/s
    roles: list[str]  # per vessel: "obstacle", "downbound", "upbound" (at the start) or "ferry"
    speed_ratio: np.ndarray  # (K,) speed through the water / our speed (obstacles: the paper's fixed ratio)
    arcs: np.ndarray | None  # (T + 1, K) m along the fairway's centre line (fairway traffic only)
    directions: np.ndarray | None  # (T + 1, K) +1 downbound, -1 upbound (fairway traffic only)


def _role_at(run: TrafficRun, k: int) -> list[str]:
    """Vessel `k`'s role at every step: a fairway vessel turns from downbound to upbound at the fairway's end."""
    if run.directions is None or run.roles[k] == "ferry":
        return [run.roles[k]] * len(run.times)
    return ["downbound" if d == DOWNBOUND else "upbound" for d in run.directions[:, k]]


def _coloured_segments(ax, x, y, roles, **style) -> None:
    """Plot x-y in pieces of one role each, in that role's colour (pieces share their end points)."""
    cuts = [0] + [i for i in range(1, len(roles)) if roles[i] != roles[i - 1]] + [len(roles)]
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        ax.plot(x[a : b + 1], y[a : b + 1], color=ROLE_COLOURS[roles[a]], **style)


def sail_traffic(config: EnvConfig, seed: int, steps: int = 120) -> TrafficRun:
    """Reset a `RiverEnv(config)` with `seed` and sail its traffic alone (our vessel kept out of it) for
    `steps` steps, drawing from the env's own random stream as its step does."""
    if not is_count(seed) or not is_count(steps, 1):
        raise RivernavError(f"sail_traffic needs a seed >= 0 and steps >= 1 (whole numbers), got {seed!r}, {steps!r}")
    env = RiverEnv(config)
    env.reset(seed=seed)
    return _sail(env, steps)[0]


def _sail(env: RiverEnv, steps: int) -> tuple[TrafficRun, np.ndarray]:
    """`env`'s traffic sailed alone for `steps` steps from where it is; and (T + 1, K) which vessels waited
    below a narrows at each step (all False for the paper's traffic)."""
    traffic, dt = env.traffic, env.config.world.step_s
    roles, fairway = traffic.roles(), traffic.fairway is not None  # a model with lanes: its arcs, who waits
    ratio = traffic.speed / env.speed if fairway else np.full(traffic.n, env.config.traffic.obstacle_speed_ratio)
    positions, velocities, arcs, directions, waiting = [], [], [], [], []
    for step in range(steps + 1):
        if step:
            traffic.step(dt, env.np_random, own=None)  # no own ship: nobody gives way here
        positions.append(traffic.positions.copy())
        velocities.append(traffic.velocities.copy())
        if fairway:
            arcs.append(traffic.arc.copy())
            directions.append(traffic.direction.copy())
        waiting.append(traffic.waiting.copy() if fairway else np.zeros(traffic.n, dtype=bool))
    run = TrafficRun(env, dt * np.arange(steps + 1), np.array(positions), np.array(velocities), roles, ratio,
                     np.array(arcs) if fairway else None, np.array(directions) if fairway else None)
    return run, np.array(waiting)


def overtakes(run: TrafficRun) -> int:
    """How many times one fairway vessel passed another sailing the same way (their order along the fairway
    swapped between two steps while both kept their direction)."""
    if run.arcs is None:
        return 0
    lane = np.array([role in ("downbound", "upbound") for role in run.roles])
    arcs, directions = run.arcs[:, lane], run.directions[:, lane]
    ahead = np.sign(arcs[:, :, None] - arcs[:, None, :])  # (T + 1, k, k)
    same_way = (directions[:, :, None] == directions[:, None, :])
    kept = same_way[1:] & same_way[:-1] & (directions[1:] == directions[:-1])[:, :, None]
    swapped = (ahead[1:] * ahead[:-1] < 0) & kept
    return int(np.triu(swapped, k=1).sum())


def _frame(ax, points: np.ndarray, grid, margin: float) -> None:
    """The box around `points` widened by `margin` m, inside the map."""
    (x0, y0), (x1, y1) = points.min(axis=0) - margin, points.max(axis=0) + margin
    ax.set_xlim(max(x0, 0.0), min(x1, grid.width))
    ax.set_ylim(max(y0, 0.0), min(y1, grid.height))


def draw_traffic(ax, run: TrafficRun, highlight: str | None = None, dots_every_s: float = 30.0,
                 label_speeds: bool = True, margin: float = 150.0) -> None:
    """The map, our vessel's start and route, and each vessel's track coloured by its role (dots every
    `dots_every_s` s, a ring where it ends); `highlight` (a role) fades the others; speed ratios at the ends."""
    env, grid = run.env, run.env.grid
    ax.imshow(map_image(grid), extent=grid.extent, origin="upper", interpolation="nearest")
    if env.traffic.fairway is not None:
        centre = env.traffic.fairway.points
        ax.plot(centre[:, 0], centre[:, 1], "--", color="0.45", lw=0.8, label="fairway centre line")
    ax.plot(env.guide.points[:, 0], env.guide.points[:, 1], "-", color="0.2", lw=0.8, alpha=0.5, label="our route")
    ax.plot(*env.start, "o", color="k", ms=6, label="our vessel (start)")
    every = max(int(round(dots_every_s / env.config.world.step_s)), 1)
    shown = set()
    for k, role in enumerate(run.roles):
        faded = highlight is not None and role != highlight
        alpha, roles, track = 0.25 if faded else 1.0, _role_at(run, k), run.positions[:, k]
        shown.update([] if faded else roles)
        _coloured_segments(ax, track[:, 0], track[:, 1], roles, lw=1.4, alpha=alpha)
        colour = ROLE_COLOURS[roles[-1]]
        ax.plot(track[::every, 0], track[::every, 1], ".", color=ROLE_COLOURS[role], ms=3, alpha=alpha)
        ax.plot(*track[-1], "o", mfc="none", mec=colour, ms=6, alpha=alpha)
        if label_speeds and not faded:
            ax.annotate(f"{run.speed_ratio[k]:.2f}x", track[-1], xytext=(4, 4), textcoords="offset points",
                        fontsize=7, color=colour)
    for role in ROLE_COLOURS:
        if role in shown:
            ax.plot([], [], "-", color=ROLE_COLOURS[role], label=role)
    _frame(ax, np.vstack((run.positions.reshape(-1, 2), env.start[None])), grid, margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")


def draw_time_distance(ax, run: TrafficRun) -> None:
    """Arc length along the fairway against time for each fairway vessel; the dashed lines sail at our speed,
    so a vessel line steeper than them would overtake us, and two crossing lines of one colour are an overtake."""
    if run.arcs is None:
        raise RivernavError("draw_time_distance needs fairway traffic: TrafficConfig(model=FairwayTraffic())")
    minutes = run.times / 60.0
    for k, role in enumerate(run.roles):
        if role == "ferry":
            continue
        roles = _role_at(run, k)
        _coloured_segments(ax, minutes, run.arcs[:, k] / 1000.0, roles, lw=1.3)
        ax.annotate(f"{run.speed_ratio[k]:.2f}x", (minutes[-1], run.arcs[-1, k] / 1000.0), xytext=(3, 0),
                    textcoords="offset points", fontsize=7, color=ROLE_COLOURS[roles[-1]], va="center")
    own = run.env.speed * run.times / 1000.0
    length = run.env.traffic.fairway.length / 1000.0
    for start in np.linspace(0.0, length, 5):
        ax.plot(minutes, start + own, ":", color="k", lw=0.8)
        ax.plot(minutes, start - own, ":", color="k", lw=0.8)
    ax.plot([], [], ":", color="k", label="at our speed, either way")
    for role in ("downbound", "upbound"):
        ax.plot([], [], color=ROLE_COLOURS[role], label=role)
    ax.set_ylim(0.0, length)
    ax.set_xlim(0.0, minutes[-1] * 1.08)
    ax.set_xlabel("time (min)")
    ax.set_ylabel("along the fairway (km, downbound = up)")
    ax.legend(fontsize=7, loc="upper left")


# ----- give way: one encounter, a yielding and a non-yielding vessel --------------------------------
ENCOUNTER_GEOMETRY = {  # (start offset from the meeting point, course) of the other vessel, our vessel heading north
    "crossing": (np.array([-1.0, 0.0]), 0.0),  # from our port side heading east: it has us to starboard, gives way
    "head-on": (np.array([0.0, 1.0]), -np.pi / 2),  # dead ahead heading south
}


def give_way_encounter(kind: str = "crossing", model: FairwayTraffic | None = None, distance: float = 900.0,
                       speed: float = 3.0, steps: int = 90, dt: float = 5.0) -> dict:
    """One encounter on Achao's open bay sailed twice: our vessel heads north at `speed` and holds its course;
    the other starts `distance` m from the meeting point, so both would reach it together, and once gives
    way (the `VesselTraffic` rule) and once does not. Returns our track and, per behaviour ("yields",
    "holds on"), its track, whether it was giving way at each step, and the closest distance to us."""
    offset, course = ENCOUNTER_GEOMETRY.get(kind, (None, None))
    if offset is None:
        raise RivernavError(f"give_way_encounter kind must be one of {', '.join(ENCOUNTER_GEOMETRY)}, got {kind!r}")
    model = model or FairwayTraffic()
    grid = load_map("achao")
    own_velocity = np.array([0.0, speed])
    own_track = OPEN_BAY + [0.0, -distance] + own_velocity * dt * np.arange(steps + 1)[:, None]
    result = {"kind": kind, "own": own_track, "dt": dt, "model": model}
    for name, yields in (("yields", True), ("holds on", False)):
        traffic = VesselTraffic(grid, 1, speed, model)
        traffic.place([OPEN_BAY + distance * offset], [speed * np.array([np.cos(course), np.sin(course)])])
        traffic.yields[:] = yields
        track, giving = [traffic.positions[0].copy()], [False]
        for t in range(1, steps + 1):
            traffic.step(dt, np.random.default_rng(0), own=(own_track[t], own_velocity))  # draws nothing
            track.append(traffic.positions[0].copy())
            giving.append(bool(~np.isnan(traffic.yield_heading[0])))
        track = np.array(track)
        result[name] = {"track": track, "giving_way": np.array(giving),
                        "closest": float(np.hypot(*(track - own_track).T).min())}
    return result


def draw_give_way(ax, encounter: dict, safe_radius: float = 50.0, ticks_every_s: float = 30.0) -> None:
    """Our track and both vessels' tracks of `give_way_encounter`, dots every `ticks_every_s` s joined to
    ours at the same moment; the yielding vessel's giving-way stretch drawn thick."""
    own, dt = encounter["own"], encounter["dt"]
    every = max(int(round(ticks_every_s / dt)), 1)
    ax.plot(own[:, 0], own[:, 1], "-", color="k", lw=1.5, label="our vessel (holds its course)", zorder=5)
    ax.plot(own[::every, 0], own[::every, 1], ".", color="k", ms=4, zorder=5)
    for name, colour in (("yields", "tab:green"), ("holds on", "tab:red")):
        run = encounter[name]
        track, giving = run["track"], run["giving_way"]
        ax.plot(track[:, 0], track[:, 1], "-", color=colour, lw=1.3,
                label=f"{'gives way' if name == 'yields' else 'does not give way'}: closest {run['closest']:.0f} m")
        if giving.any():
            ax.plot(track[giving, 0], track[giving, 1], "-", color=colour, lw=4, alpha=0.5)
        ax.plot(track[::every, 0], track[::every, 1], ".", color=colour, ms=4)
        at = int(np.argmin(np.hypot(*(track - own).T)))  # closest approach: both positions, joined
        ax.plot([track[at, 0], own[at, 0]], [track[at, 1], own[at, 1]], "-", color=colour, lw=1.0)
        ax.plot(*own[at], "o", mfc="none", mec=colour, ms=7)
        ax.add_patch(Circle(track[at], safe_radius, fill=False, ls="--", color=colour, lw=0.8))
    alteration = encounter["model"].alteration_deg
    ax.plot([], [], "-", color="0.5", lw=4, alpha=0.5, label=f"giving way ({alteration:g}° to starboard, held)")
    ax.plot([], [], "--", color="0.3", lw=0.8, label=f"safe radius ({safe_radius:g} m) at the closest approach")
    half = 1.15 * np.abs(np.vstack((own, encounter["yields"]["track"])) - OPEN_BAY).max()
    ax.set_xlim(OPEN_BAY[0] - half, OPEN_BAY[0] + half)
    ax.set_ylim(OPEN_BAY[1] - half, OPEN_BAY[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)


# ----- sensing noise: one moment, several sigmas ----------------------------------------------------
def sensing_snapshots(config: EnvConfig, seed: int, sigmas=STUDY_SIGMAS, min_in_range: int = 2,
                      max_steps: int = 200) -> list[dict]:
    """The same moment of one episode at each noise level in `sigmas`: our vessel follows its waypoints
    (WaypointFollower reads no traffic, so it sails alike at every sigma, and so does the true traffic)
    until `min_in_range` vessels are truly within sensor range. Per sigma: our position, heading and
    velocity, and the true and sensed positions and velocities of every vessel (same order)."""
    snapshots = []
    for sigma in sigmas:
        env = RiverEnv(replace(config, sensing=replace(config.sensing, observation_noise=sigma)))
        obs, _ = env.reset(seed=seed)
        follow = WaypointFollower(env.config.world.heading_step_rad)
        for _ in range(max_steps):
            in_range = np.hypot(*(env.traffic.positions - env.position).T) <= env.config.sensing.sensor_range_m
            if in_range.sum() >= min_in_range or env.outcome != "running":
                break
            obs, *_ = env.step(follow(obs))
        sensed_p, sensed_v = env.sensor.sense(env.traffic.positions, env.traffic.velocities)
        snapshots.append({"sigma": float(sigma), "step": env.steps, "position": env.position.copy(),
                          "heading": env.heading, "velocity": env.ground_velocity.copy(),
                          "true_positions": env.traffic.positions.copy(),
                          "true_velocities": env.traffic.velocities.copy(),
                          "sensed_positions": np.array(sensed_p), "sensed_velocities": np.array(sensed_v),
                          "sensor_range": env.config.sensing.sensor_range_m, "velocity_scale": env.velocity_scale,
                          "env": env})
    return snapshots


def draw_sensing(axes, snapshots: list[dict], arrow_s: float = 60.0) -> None:
    """One panel per snapshot: true vessels (black) and as sensed (coloured), each with its velocity as an
    arrow of `arrow_s` s of motion; the dashed ring is one sigma of position noise around the truth."""
    for ax, snap in zip(np.atleast_1d(axes), snapshots, strict=True):
        grid = snap["env"].grid
        ax.imshow(map_image(grid), extent=grid.extent, origin="upper", interpolation="nearest")
        x, y = snap["position"]
        ax.add_patch(Circle((x, y), snap["sensor_range"], fill=False, color="0.3", lw=0.8, ls=":"))
        ax.plot(x, y, "o", color="k", ms=6)
        ax.arrow(x, y, *(snap["velocity"] * arrow_s), color="k", width=4, length_includes_head=True)
        truth, sensed = snap["true_positions"], snap["sensed_positions"]
        near = np.hypot(*(truth - snap["position"]).T) <= 1.6 * snap["sensor_range"]
        sd = snap["sigma"] * snap["sensor_range"]
        for p, v, q, w in zip(truth[near], snap["true_velocities"][near], sensed[near], snap["sensed_velocities"][near],
                              strict=True):
            ax.plot(*p, "o", color="k", ms=5)
            ax.arrow(*p, *(v * arrow_s), color="k", width=3, length_includes_head=True)
            if sd:
                ax.add_patch(Circle(p, sd, fill=False, color="tab:red", lw=0.6, ls="--"))
                ax.plot([p[0], q[0]], [p[1], q[1]], "-", color="tab:red", lw=0.5)
            ax.plot(*q, "o", mfc="none", mec="tab:red", ms=7, mew=1.5)
            ax.arrow(*q, *(w * arrow_s), color="tab:red", width=2, length_includes_head=True, alpha=0.8)
        _frame(ax, np.vstack((snap["position"][None], truth[near])), grid, 0.3 * snap["sensor_range"])
        ax.set_aspect("equal")
        ax.set_title(f"σ = {snap['sigma']:g}: position sd {sd:.0f} m, velocity sd "
                     f"{snap['sigma'] * snap['velocity_scale']:.1f} m/s", fontsize=9)
        ax.set_xlabel("x east (m)")
    ax = np.atleast_1d(axes)[0]
    ax.set_ylabel("y north (m)")
    ax.plot([], [], "o", color="k", ms=5, label="true (arrow: 1 min of motion)")
    ax.plot([], [], "o", mfc="none", mec="tab:red", ms=7, label="as sensed this step")
    ax.plot([], [], ":", color="0.3", label="sensor range")
    ax.legend(fontsize=7, loc="lower left")


# ----- what the noise does: one navigator, the same episodes at every sigma ---------------------------
def noise_runs(agent, map_name: str, seeds, sigmas=STUDY_SIGMAS, navigator: str = "hybrid",
               traffic: TrafficModel | None = None, tracking: bool = False) -> pd.DataFrame:
    """Each seeded episode sailed by `navigator` (a name of `rivernav.navigation.NAVIGATORS`) at every noise
    level: the same start, goal, route and true traffic per seed, only the sensing differs (the noise has
    its own stream). `traffic`: the model the noise is added to (default: the paper's obstacles); `tracking`:
    navigators read a target tracker's estimates (SensingConfig.tracking). One row
    per (sigma, episode): the `EpisodeRecord` summary."""
    from rivernav.navigation import make_navigator
    from rivernav.study.navigation_runs import episode_routes

    seeds = [int(s) for s in seeds]
    if not seeds or not all(is_count(s) for s in seeds):
        raise RivernavError(f"noise_runs needs seeds, whole numbers >= 0, got {seeds!r}")
    grid, traffic = load_map(map_name), TrafficConfig(model=traffic)
    rows, routes = [], {}
    for sigma in sigmas:
        env = RiverEnv(EnvConfig(world=WorldConfig(map_name=map_name), traffic=traffic,
                                 sensing=SensingConfig(observation_noise=sigma, tracking=tracking)))
        nav = make_navigator(navigator, agent, env)
        for seed, start, goal in episode_routes(grid, seeds, env):
            if seed not in routes:  # planning reads no traffic: one plan per seed serves every sigma
                routes[seed] = nav.plan(grid, start, goal, seed=seed)
            record = nav.navigate(grid, start, goal, seed=seed, route=routes[seed])
            rows.append({"sigma": float(sigma), "navigator": navigator, **record.summary()})
    return pd.DataFrame(rows)


def noise_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """Per sigma: episodes, success with its 95 % Wilson interval, failures by kind, mean replans and the
    median of the episodes' closest true approach to another vessel (m)."""
    from rivernav.study.compare import success_rates

    table = success_rates(runs, ["sigma"])
    extra = runs.groupby("sigma", sort=False).agg(replans=("replans", "mean"),
                                                  closest_vessel_m=("min_clearance_vessel", "median"))
    return table.merge(extra.reset_index(), on="sigma")


def noise_verdicts(summary: pd.DataFrame) -> dict[float, str]:
    """For each sigma > 0, against sigma 0: "lower" or "higher" when the two 95 % success intervals do not
    overlap, else "no measurable difference" (a tie is not a lead)."""
    exact = summary.set_index("sigma").loc[0.0]
    verdicts = {}
    for _, row in summary[summary.sigma > 0].iterrows():
        if row.success_hi < exact.success_lo:
            verdicts[row.sigma] = "lower"
        elif row.success_lo > exact.success_hi:
            verdicts[row.sigma] = "higher"
        else:
            verdicts[row.sigma] = "no measurable difference"
    return verdicts


# ----- the inland narrows rule: an upbound vessel waits for a downbound one -----------------------------
def pinched_channel(length: float = 3000.0, width: float = 400.0, narrows: float = 160.0,
                    narrows_from: float = 1400.0, narrows_to: float = 1600.0, resolution: float = 10.0) -> GridMap:
    """A straight channel west to east (downstream), `width` m wide, pinched to `narrows` m between x =
    `narrows_from` and `narrows_to`: the smallest map on which the narrows rule shows."""
    rows, cols = int(round((width + 200.0) / resolution)), int(round(length / resolution))
    land = np.ones((rows, cols), dtype=bool)
    bank = int(round(100.0 / resolution))
    land[bank : rows - bank, :] = False
    pinch = int(round((width - narrows) / 2 / resolution))
    a, b = int(round(narrows_from / resolution)), int(round(narrows_to / resolution))
    land[bank : bank + pinch, a:b] = True
    land[rows - bank - pinch : rows - bank, a:b] = True
    middle = rows * resolution / 2
    return GridMap(land, resolution, name="pinched channel", default_start=(50.0, middle),
                   default_goal=(length - 50.0, middle))


def narrows_encounter(narrows_width: float = 250.0, steps: int = 80) -> dict:
    """An upbound vessel 300 m below the pinched channel's narrows at our speed (3 m/s) meets a downbound one
    entering them at half of it, sailed with the narrows rule on and off (`FairwayTraffic.narrows_width_m`).
    Per setting ("rule on", "rule off") a `TrafficRun` and whether the upbound vessel waited at each step;
    "narrows": the [top, bottom] arc interval of the narrows."""
    grid = pinched_channel()
    result = {}
    for name, width in (("rule on", narrows_width), ("rule off", 0.0)):
        env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"),
                                 traffic=TrafficConfig(model=FairwayTraffic(narrows_width_m=width))))
        env.reset(seed=0, options={"map": grid, "start": grid.default_start, "goal": grid.default_goal})
        top, bottom = VesselTraffic(grid, 0, env.speed, FairwayTraffic(narrows_width_m=narrows_width)).narrows[0]
        env.traffic.place_on_fairway([bottom + 300.0, top - 50.0], [UPBOUND, DOWNBOUND], [env.speed, env.speed / 2])
        run, waiting = _sail(env, steps)
        result[name] = {"run": run, "waiting": waiting[:, 0]}
    result["narrows"] = (float(top), float(bottom))
    return result


def draw_narrows(axes, encounter: dict) -> None:
    """Time-distance panels of `narrows_encounter`, rule on and off: the narrows shaded, the upbound vessel's
    wait drawn thick."""
    top, bottom = encounter["narrows"]
    for ax, name in zip(np.atleast_1d(axes), ("rule on", "rule off"), strict=True):
        run, waiting = encounter[name]["run"], encounter[name]["waiting"]
        draw_time_distance(ax, run)
        ax.axhspan(top / 1000.0, bottom / 1000.0, color="0.6", alpha=0.3, label="narrows")
        if waiting.any():
            ax.plot(run.times[waiting] / 60.0, run.arcs[waiting, 0] / 1000.0, "-", color=ROLE_COLOURS["upbound"],
                    lw=5, alpha=0.5, label="upbound vessel waits")
        ax.legend(fontsize=7, loc="upper left")
        ax.set_title(f"narrows rule {'on' if name == 'rule on' else 'off'}", fontsize=10)
