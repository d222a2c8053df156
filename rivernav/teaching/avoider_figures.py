"""Teaching figures of the classical avoiders (`rivernav.avoiders`) on one hand-made encounter.

- `draw_velocity_obstacles`: velocity space (east, north m/s). Each target's truncated velocity obstacle
  (the own velocities that bring it within R inside the horizon: a cone with its apex at the target's
  velocity, cut off near the apex by the horizon), the COLREG set (hatched: wrong-side passes closer than
  the risk distance), own ship's speed circle, the desired velocity from the route and the five candidate
  velocities coloured free / COLREG-forbidden / inside a VO, the chosen one ringed.
- `draw_scenario_trajectories` and `draw_scenario_costs`: SB-MPC's 13 course offsets as predicted tracks
  coloured by total cost, and each cost term per offset as a heat chart over the total as bars.

`save_figures("build")` writes both PNGs for notebook 11 and the README.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rivernav.avoiders.common import own_ship
from rivernav.avoiders.sbmpc import SBMPCAvoider, predict_own
from rivernav.avoiders.velocity_obstacle import VelocityObstacleAvoider
from rivernav.scenarios import open_water

#: Own ship's start in the hand-made encounters (m, on the 8 km open-water square), heading north.
OWN_START = np.array([4000.0, 3000.0])
#: The teaching encounter: a head-on target 450 m ahead and a crossing one from starboard, 484 m off (within the
#: 500 m sensor range), that would pass 80 m ahead after 100 s (m, m/s, relative to own ship).
TEACHING_TARGETS = {"head-on": ((0.0, 450.0), (0.0, -3.0)), "crossing": ((380.0, 300.0), (-3.0, 0.0))}
#: log10(1 + cost) where the scenario colours saturate: a cost above ~300 is a predicted collision.
SCORE_CAP = 2.5
#: s between the dots on the predicted tracks.
TICK_S = 30.0
FREE, FORBIDDEN, INSIDE = "#2ca02c", "#ff7f0e", "#d62728"


def handmade_encounter(targets: dict = TEACHING_TARGETS, heading: float = np.pi / 2):
    """(env, obs) with own ship at OWN_START heading `heading` along a straight route north, and each target
    (name -> (relative position m, velocity m/s)) holding its velocity; no position noise."""
    from rivernav.env import EnvConfig, RiverEnv, TrafficConfig

    env = RiverEnv(EnvConfig(traffic=TrafficConfig(obstacle_noise_m=0.0)))
    positions = np.array([p for p, _ in targets.values()], float).reshape(-1, 2) + OWN_START
    velocities = np.array([v for _, v in targets.values()], float).reshape(-1, 2)
    obs, _ = env.reset(seed=0, options={"map": open_water(), "path": [OWN_START, OWN_START + [0.0, 2000.0]],
                                        "traffic": {"positions": positions, "velocities": velocities,
                                                    "redraw": False}, "heading": heading})
    return env, obs


def velocity_grid(avoider: VelocityObstacleAvoider, reach: float, n: int = 301):
    """(vx, vy, penetration (n, n, K) m, forbidden (n, n) bool) of every own velocity on a grid in velocity space."""
    env = avoider.env
    own = own_ship(env)
    positions, velocities = env.sensed_traffic()
    axis = np.linspace(-reach, reach, n)
    vx, vy = np.meshgrid(axis, axis)
    cand = np.column_stack((vx.ravel(), vy.ravel()))
    penetration, forbidden = avoider.cones(own, positions, velocities, cand)
    return vx, vy, penetration.reshape(n, n, -1), forbidden.reshape(n, n)


def draw_velocity_obstacles(ax, avoider: VelocityObstacleAvoider, obs, names=tuple(TEACHING_TARGETS)) -> None:
    """The VO picture of `avoider`'s decision on `obs` (module docstring)."""
    a = avoider.assess(obs)
    env = avoider.env
    _, velocities = env.sensed_traffic()
    reach = 2.2 * env.speed
    vx, vy, pen, forbidden = velocity_grid(avoider, reach)
    colours = ("#9467bd", "#1f77b4", "#8c564b")
    for k in range(pen.shape[2]):
        name = names[k] if k < len(names) else f"target {k + 1}"
        ax.contourf(vx, vy, pen[..., k] > 0, levels=[0.5, 1.5], colors=[colours[k % 3]], alpha=0.28)
        ax.contour(vx, vy, pen[..., k] > 0, levels=[0.5], colors=[colours[k % 3]], linewidths=1.2)
        ax.plot(*velocities[k], "s", color=colours[k % 3], ms=6,
                label=f"VO of the {name} target (square: its velocity, the apex)")
    if forbidden.any():
        ax.contourf(vx, vy, forbidden, levels=[0.5, 1.5], colors="none", hatches=["///"])
        ax.plot([], [], color="0.4", lw=0, marker="s", mfc="none", label="COLREG set (hatched): wrong-side pass")
    circle = np.linspace(0, 2 * np.pi, 200)
    ax.plot(env.speed * np.cos(circle), env.speed * np.sin(circle), ":", color="0.5", lw=1,
            label=f"own speed {env.speed:.1f} m/s")
    ax.plot(*a.desired, "x", color="k", ms=10, mew=2, label="desired (route)")
    inside = (a.penetration > 0).any(axis=1)
    for i, v in enumerate(a.velocities):
        colour = INSIDE if inside[i] else FORBIDDEN if a.forbidden[i] else FREE
        ax.plot(*v, "o", color=colour, ms=9, mec="k", zorder=5)
        turn = np.rad2deg(avoider.actions.turn[i])
        out = 16.0 * v / max(np.hypot(*v), 1e-9)  # the label outside the speed circle, along the velocity
        ax.annotate(f"{turn:+.0f}°", v, textcoords="offset points", xytext=out, fontsize=8, ha="center",
                    va="center")
    ax.plot(*a.velocities[a.action], "o", ms=18, mfc="none", mec="k", mew=2, zorder=6, label="chosen")
    for colour, text in ((FREE, "free"), (FORBIDDEN, "outside the VOs, COLREG-forbidden"), (INSIDE, "inside a VO")):
        ax.plot([], [], "o", color=colour, mec="k", label=f"candidate: {text}")
    ax.axhline(0, color="0.85", lw=0.8)
    ax.axvline(0, color="0.85", lw=0.8)
    ax.set(xlim=(-reach, reach), ylim=(-reach, reach), aspect="equal", xlabel="velocity east [m/s]",
           ylabel="velocity north [m/s]",
           title=f"Velocity obstacles (horizon {avoider.horizon:.0f} s, R = {avoider.radius:.0f} m): {a.tier}")
    ax.legend(loc="lower left", fontsize=7, framealpha=0.9)


def draw_scenario_trajectories(ax, avoider: SBMPCAvoider, obs) -> None:
    """SB-MPC's predicted own tracks, one per course offset, coloured by total cost; targets' predicted tracks."""
    import matplotlib as mpl

    env = avoider.env
    costs = avoider.decide(obs)
    own = own_ship(env)
    nominal = own.heading  # the route runs straight ahead here
    n = int(np.ceil(avoider.params.horizon_s / avoider.dt))
    tracks, _, _ = predict_own(own, nominal + costs.offsets, costs.factors, avoider.max_turn, avoider.dt, n)
    score = np.log10(1.0 + costs.total)
    norm = mpl.colors.Normalize(0.0, min(score.max(), SCORE_CAP))  # above the cap: one colour, "collision"
    cmap = mpl.colormaps["viridis_r"]
    for s in np.argsort(-score):
        ax.plot(*(tracks[s] - own.position).T, color=cmap(norm(score[s])), lw=1.6, zorder=2)
        ax.annotate(f"{np.rad2deg(costs.offsets[s]):+.0f}", tracks[s, -1] - own.position, fontsize=7, ha="center")
    tick = int(round(TICK_S / avoider.dt))
    chosen = tracks[costs.best] - own.position
    ax.plot(*chosen.T, color="k", lw=3, zorder=4, label="chosen scenario")
    ax.plot(*chosen[::tick].T, "o", color="k", ms=4, zorder=4, label=f"a dot every {TICK_S:.0f} s")
    positions, velocities = env.sensed_traffic()
    t = np.arange(0.0, avoider.params.horizon_s + 1e-9, TICK_S)[:, None]
    for p, v in zip(positions - own.position, velocities):
        ax.plot(*(p + t * v).T, "--o", color="#d62728", lw=1.2, ms=3)
        ax.plot(*p, "s", color="#d62728", ms=7)
    ax.plot([], [], "--s", color="#d62728", label="targets at constant velocity")
    ax.plot(0, 0, "^", color="k", ms=9)
    ax.set(aspect="equal", xlabel="east of own ship [m]", ylabel="north of own ship [m]",
           title=f"SB-MPC scenarios over {avoider.params.horizon_s:.0f} s (thick: chosen)")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.3), ncol=2, fontsize=7)
    ax.figure.colorbar(mpl.cm.ScalarMappable(norm, cmap), ax=ax, label="log10(1 + total cost)", shrink=0.6,
                       extend="max")


def draw_scenario_costs(ax_heat, ax_total, costs) -> None:
    """Each cost term per course offset (heat chart, log colour, values written) above the total (bars)."""
    import matplotlib as mpl

    terms = {"collision": costs.collision, "COLREG (kappa mu)": costs.colregs, "deviation f": costs.deviation,
             "change g": costs.change, "land": costs.land}
    table = np.array(list(terms.values()))
    degrees = np.rad2deg(costs.offsets)
    ax_heat.imshow(np.log10(1.0 + table), aspect="auto", cmap="magma_r",
                   norm=mpl.colors.Normalize(0, np.log10(1.0 + min(table.max(), 1e4))))
    for (r, c), value in np.ndenumerate(table):
        text = f"{value:.1f}" if value < 100 else f"{value:.0e}"
        ax_heat.text(c, r, text, ha="center", va="center", fontsize=6.5,
                     color="w" if np.log10(1 + value) > 2 else "k")
    ax_heat.set(yticks=range(len(terms)), yticklabels=list(terms), xticks=range(len(degrees)),
                xticklabels=[f"{d:+.0f}" for d in degrees], title="SB-MPC cost terms per course offset")
    cap = 3.0 * np.sort(costs.total)[len(costs.total) // 2]  # the median's scale: huge collisions run off the top
    bars = ax_total.bar(degrees, np.minimum(costs.total, cap), width=11, color="0.6")
    bars[costs.best].set_color("#2ca02c")
    for d, value in zip(degrees, costs.total):
        if value > cap:
            ax_total.text(d, cap, f"{value:.0e}", ha="center", va="bottom", fontsize=6.5, rotation=90)
    ax_total.set(xticks=degrees, xlabel="course offset from the route [deg] (negative: starboard)",
                 ylabel="total cost", ylim=(0, cap * 1.35),
                 title=f"total (green: chosen, {degrees[costs.best]:+.0f} deg)")


def save_figures(out_dir: str | Path = "build") -> list[Path]:
    """Draw both teaching figures on the teaching encounter and save them as PNGs in `out_dir`."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env, obs = handmade_encounter()
    fig, ax = plt.subplots(figsize=(7.5, 7.5))
    draw_velocity_obstacles(ax, VelocityObstacleAvoider(env), obs)
    paths = [out / "avoider_vo_cone.png"]
    fig.savefig(paths[0], dpi=120, bbox_inches="tight")
    plt.close(fig)
    env, obs = handmade_encounter()
    avoider = SBMPCAvoider(env)
    fig = plt.figure(figsize=(14, 6.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1.5), height_ratios=(1.3, 1))
    draw_scenario_trajectories(fig.add_subplot(grid[:, 0]), avoider, obs)
    draw_scenario_costs(fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1]), avoider.last)
    fig.tight_layout()
    paths.append(out / "avoider_sbmpc_costs.png")
    fig.savefig(paths[1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    return paths
