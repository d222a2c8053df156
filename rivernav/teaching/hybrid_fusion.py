"""Notebook 08's figures and widget: one fusion decision, one replan, and an episode replayed per setting.

* `explain(fusion, obs)` takes `rivernav.hybrid.RouteFusion`'s decision apart: the DQN's Q-values, which
  headings the land shield and the vessel shield keep, which lie within the margin, the route's bearing,
  and the action the fusion itself returns (asked of the fusion, so the figure cannot drift from it).
* `RecordingNavigator` is a `HybridNavigator` that also keeps every observation with its action and
  every replan (old route, new route, the sensed vessels that were predicted onto it).
* `FusionReplay.show(q_margin, land_shield, vessel_shield)` is the widget's callback: the same episode
  sailed again with that fusion setting (cached per setting), drawn beside the notebook's own run.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import matplotlib.pyplot as plt
import numpy as np

from rivernav.colregs import cpa_tcpa
from rivernav.env import ACTION_TURNS
from rivernav.env.observation import SLICES, decode
from rivernav.errors import RivernavError
from rivernav.hybrid import HybridNavigator, RouteFusion
from rivernav.plotting import ROUTE_COLOURS, draw_map, draw_path, zoom_to

# Bar colours of a decision: why each heading was kept or dropped.
KEPT, OUTSIDE_MARGIN, LAND, VESSEL, CHOSEN = "#4c72b0", "#b0b0b0", "#8c6d31", "#ff7f0e", "#2ca02c"


@dataclass(frozen=True)
class FusionDecision:
    """One step of `RouteFusion`, taken apart; per-action arrays in `ACTION_TURNS` order."""

    q: np.ndarray  # the DQN's Q-values
    turns_deg: np.ndarray  # heading change of each action, degrees (positive: to port, CCW)
    land_range: np.ndarray  # m to land along each new heading
    land_kept: np.ndarray  # bool, after the land shield (all True if it would drop every action)
    vessel_cpa: np.ndarray  # m, closest approach within the shield's horizon (inf: no shield or no vessel)
    shield_kept: np.ndarray  # bool, after both shields
    allowed: np.ndarray  # bool, shield_kept and Q >= max Q over shield_kept - margin
    route_bearing_deg: float  # bearing of the next waypoint from the bow, degrees CCW
    chosen: int  # the action the fusion returns
    margin: float
    land_stop: float
    vessel_stop: float  # m (0: no vessel shield)

    @property
    def greedy(self) -> int:
        """The plain DQN's action."""
        return int(np.argmax(self.q))

    @property
    def threshold(self) -> float:
        """max Q over the shielded actions - margin: the allowed set's cut."""
        return float(self.q[self.shield_kept].max() - self.margin)

    def reason(self, action: int) -> str:
        """Why `action` was chosen, allowed or dropped, in a few words."""
        if action == self.chosen:
            return "chosen"
        if not self.land_kept[action]:
            return "land shield"
        if not self.shield_kept[action]:
            return "vessel shield"
        return "allowed" if self.allowed[action] else "outside margin"


def explain(fusion: RouteFusion, obs: np.ndarray) -> FusionDecision:
    """The pieces of `fusion(obs)`: the sets A_land, A_vessel and A = {a in A_vessel : Q(a) >= max Q - margin}."""
    if not isinstance(fusion, RouteFusion):
        raise RivernavError(f"explain needs a rivernav.hybrid.RouteFusion, got {type(fusion).__name__}; "
                            "build the navigator with HybridNavigator.from_agent(agent) (fuse=True)")
    q = np.asarray(fusion.q_values(obs), float)
    land_range = fusion.land_range(obs)
    land_kept = land_range >= fusion.land_stop
    if not land_kept.any():
        land_kept[:] = True
    shield = fusion.vessel
    shield_kept = shield.keep(obs, land_kept) if shield is not None else land_kept.copy()
    cpa = shield.cpa(obs) if shield is not None else np.full(len(q), np.inf)
    allowed = shield_kept.copy() if fusion.route_decides(obs) else shield_kept & (q >= q[shield_kept].max()
                                                                                   - fusion.margin)
    chosen = fusion(obs)
    if not allowed[chosen]:
        raise RivernavError("RouteFusion chose an action outside the allowed set explain() rebuilt; "
                            "rivernav.teaching.hybrid_fusion.explain must follow RouteFusion.__call__")
    return FusionDecision(q, np.rad2deg(fusion.follower.heading_step * ACTION_TURNS), land_range, land_kept, cpa,
                          shield_kept, allowed, float(np.rad2deg(route_bearing(obs))), chosen,
                          fusion.margin, fusion.land_stop, shield.stop if shield is not None else 0.0)


def route_bearing(obs: np.ndarray) -> float:
    """Bearing (rad, CCW from the bow) of the next waypoint, or of the goal when none is left: what
    `WaypointFollower.turn_errors` measures the turns against."""
    obs = np.asarray(obs, float)
    target = obs[SLICES["waypoints"]][:2]
    if not target.any():
        target = obs[SLICES["goal"]][:2]
    return float(np.arctan2(target[1], target[0]))


def draw_decision(ax, decision: FusionDecision, title: str = "") -> None:
    """Bar chart of the Q-values coloured by what became of each heading; the cut and the route's bearing."""
    colours = {"chosen": CHOSEN, "allowed": KEPT, "outside margin": OUTSIDE_MARGIN, "land shield": LAND,
               "vessel shield": VESSEL}
    reasons = [decision.reason(a) for a in range(len(decision.q))]
    x = np.arange(len(decision.q))
    bottom = min(decision.q.min(), decision.threshold) - 0.5
    ax.bar(x, decision.q - bottom, bottom=bottom, color=[colours[r] for r in reasons],
           hatch=None, edgecolor="k", linewidth=[2.5 if r == "chosen" else 0.5 for r in reasons])
    for xi, r, qv in zip(x, reasons, decision.q):
        ax.text(xi, qv + 0.05, f"{qv:.2f}\n{r}", ha="center", va="bottom", fontsize=8)
    ax.axhline(decision.threshold, color="k", ls="--", lw=1, label=f"max Q - margin ({decision.margin:g})")
    for name, colour in colours.items():
        ax.bar([0], [0], bottom=bottom, color=colour, label=name)  # legend entries only (zero height)
    labels = [f"{t:+.0f}°" for t in decision.turns_deg]
    ax.set_xticks(x, labels)
    route = round(decision.route_bearing_deg) + 0.0  # + 0.0: no "-0"
    ax.set(xlabel=f"heading change (route's next waypoint at {route:+.0f}°)", ylabel="Q(s, a)",
           ylim=(bottom, decision.q.max() + 0.6 * (decision.q.max() - bottom) + 0.3), title=title)
    nearest = int(np.argmin(np.abs(decision.turns_deg - route)))
    ax.annotate("route", (nearest, bottom), xytext=(nearest, bottom + 0.15 * (decision.q.max() - bottom)),
                ha="center", arrowprops={"arrowstyle": "->"}, fontsize=8)
    ax.legend(loc="upper left", fontsize=7, ncol=3)


def draw_cpa(ax, fusion: RouteFusion, obs: np.ndarray, decision: FusionDecision) -> None:
    """Relative motion in the body frame: each observed vessel's track relative to ours for each heading,
    its closest point (DCPA at TCPA, from `rivernav.colregs.cpa_tcpa`, TCPA capped at the shield's horizon)
    and the shield's stop circle round our vessel."""
    shield = fusion.vessel
    view = decode(obs, fusion.sensor_range, shield.velocity_scale if shield is not None else 1.0)
    ax.plot(0, 0, marker=(3, 0, -90), color="k", ms=12)  # our vessel, bow along +x (forward)
    if shield is not None:
        ax.add_patch(plt.Circle((0, 0), shield.stop, color=VESSEL, alpha=0.15, label=f"stop {shield.stop:.0f} m"))
    horizon = shield.horizon if shield is not None else 60.0
    own_change = shield.own_change if shield is not None else np.zeros((len(ACTION_TURNS), 2))
    for a, turn in enumerate(decision.turns_deg):
        colour = CHOSEN if a == decision.chosen else ("0.6" if not decision.shield_kept[a] else KEPT)
        for p, w in zip(view.obstacle_positions, view.obstacle_velocities):
            dcpa, tcpa = cpa_tcpa(np.zeros(2), own_change[a], p, w)
            t = min(float(tcpa), horizon)
            track = p + (w - own_change[a]) * np.linspace(0, horizon, 20)[:, None]
            ax.plot(*track.T, color=colour, lw=2.5 if a == decision.chosen else 1, alpha=0.9)
            closest = p + (w - own_change[a]) * t
            ax.plot(*closest, "o", color=colour, ms=4)
            ax.annotate(f"{turn:+.0f}°", track[-1], fontsize=7, color=colour)
            if a == decision.chosen:
                ax.annotate(f"{turn:+.0f}°: DCPA {np.hypot(*closest):.0f} m\nat TCPA {t:.0f} s", closest,
                            xytext=(6, 6), textcoords="offset points", fontsize=8)
    for p in view.obstacle_positions:
        ax.plot(*p, "s", color=VESSEL, ms=7)
    ax.set_aspect("equal")
    ax.set(xlabel="forward [m]", ylabel="left [m]", title=f"vessels relative to us, {horizon:.0f} s ahead per heading")
    ax.legend(loc="lower left", fontsize=8)


@dataclass
class Replan:
    """One replan: where, the route before and after, the sensed vessels and their predicted discs."""

    step: int
    position: np.ndarray
    old_route: np.ndarray
    new_route: np.ndarray | None  # None: the planner found none, the old route stays
    vessels: np.ndarray  # (K, 2) positions of the sensed vessels
    velocities: np.ndarray  # (K, 2) their velocities
    blocked: np.ndarray  # HxW bool, the cells that counted as land for this plan


@dataclass
class Recorder:
    """A policy wrapper that keeps every observation and the action taken."""

    policy: object
    observations: list = field(default_factory=list)
    actions: list = field(default_factory=list)

    def __call__(self, obs) -> int:
        action = self.policy(obs)
        self.observations.append(np.array(obs, copy=True))
        self.actions.append(int(action))
        return action


class RecordingNavigator(HybridNavigator):
    """A HybridNavigator that records its decisions (`recorder`), its replans (`replans`) and the route it
    follows now (`followed_route`, the one each replan replaces)."""

    @classmethod
    def from_agent(cls, agent, fuse: bool = True, **kw) -> RecordingNavigator:
        nav = super().from_agent(agent, fuse=fuse, **kw)
        nav.fusion = nav.policy
        nav.recorder = Recorder(nav.policy)
        nav.policy = nav.recorder
        nav.replans, nav.followed_route = [], None
        return nav

    def navigate(self, grid, start, goal, traffic=None, seed: int = 0, route=None):
        self.recorder.observations.clear()
        self.recorder.actions.clear()
        self.replans, self.followed_route = [], route
        return super().navigate(grid, start, goal, traffic=traffic, seed=seed, route=route)

    def plan(self, grid, start, goal, cap_s=None, extra_land=None, batches=None, seed=0, attempt=0):
        new = super().plan(grid, start, goal, cap_s, extra_land, batches, seed=seed, attempt=attempt)
        if extra_land is None:  # the first plan
            self.followed_route = new
            return new
        positions, velocities = self.env.sensed_traffic()
        self.replans.append(Replan(len(self.recorder.actions), np.array(start, float), self.followed_route, new,
                                   positions, velocities, extra_land))
        if new is not None:
            self.followed_route = new
        return new


def pick_decision(nav: RecordingNavigator, decisions: list[FusionDecision] | None = None) -> int:
    """The step whose fusion decision teaches most: a vessel-shielded heading and a fused action that is not the
    greedy one first, then any shielded heading, then any fused action that is not greedy, else the first step.

    `decisions`: every step's `explain`, if already taken apart (`LiveDecisions.decisions`)."""
    if decisions is None:
        decisions = [explain(nav.fusion, obs) for obs in nav.recorder.observations]

    def score(d: FusionDecision) -> tuple:
        return ((~d.shield_kept & d.land_kept).any() and d.chosen != d.greedy, (~d.shield_kept).any(),
                d.chosen != d.greedy, int(d.allowed.sum()))

    return int(max(range(len(decisions)), key=lambda i: score(decisions[i])))


def draw_replan(ax, grid, replan: Replan, horizon: float, margin: float = 500.0) -> None:
    """The route before and after one replan, the sensed vessels with their predicted tracks, and the blocked cells."""
    draw_map(ax, grid, endpoints=False)
    if replan.blocked is not None and replan.blocked.any():
        shown = np.ma.masked_where(~replan.blocked, replan.blocked.astype(float))
        ax.imshow(shown, extent=[e / 1e3 for e in grid.extent], origin="upper", cmap="Oranges", vmin=0, vmax=1.5,
                  alpha=0.6, interpolation="nearest")
        ax.fill([], [], color="#f08c50", alpha=0.6, label="cells counted as land for this plan")  # legend entry
    draw_path(ax, replan.old_route, color="0.4", ls="--", label="route before")
    if replan.new_route is not None:
        draw_path(ax, replan.new_route, color=ROUTE_COLOURS["energy"], label="route after")
    for k, (p, v) in enumerate(zip(replan.vessels, replan.velocities)):
        ahead = np.array([p, p + v * horizon]) / 1e3
        ax.plot(*ahead.T, color=VESSEL, lw=2, label=f"predicted {horizon:.0f} s ahead" if k == 0 else None)
    if len(replan.vessels):
        ax.plot(*(replan.vessels / 1e3).T, "s", color=VESSEL, ms=6, label="sensed vessels")
    ax.plot(*(replan.position / 1e3), marker="o", color="k", ms=7, label="our vessel")
    zoom_to(ax, np.vstack((replan.position[None], replan.vessels.reshape(-1, 2))), margin)
    ax.legend(loc="lower left", fontsize=8)


class FusionReplay:
    """One episode sailed again per fusion setting (q_margin, land shield on/off, vessel shield on/off), cached."""

    def __init__(self, agent, grid, start, goal, seed: int, route, traffic=None, env=None, config=None,
                 planner_factory=None):
        self.agent, self.grid, self.start, self.goal, self.seed = agent, grid, start, goal, int(seed)
        self.planner_factory = planner_factory  # None: MEO-BIT*, as HybridNavigator
        self.route, self.traffic = np.asarray(route, float), traffic  # traffic: as HybridNavigator.navigate
        self.env = env
        self.base = config if config is not None else HybridNavigator.from_agent(agent, env=env).config
        self._records: dict[tuple, object] = {}
        self._plans: dict[tuple, object] = {}  # plan request -> route, shared by every setting's navigator
        self.sailed = 0  # episodes sailed so far (tests check that a cached setting sails none)

    def config(self, q_margin: float, land_shield: bool, vessel_shield: bool):
        """The navigator config of a setting: the shields off set their stop distances to 0."""
        if not (np.isfinite(q_margin) and q_margin >= 0):
            raise RivernavError(f"q_margin must be >= 0 (Q units), got {q_margin}")
        return replace(self.base, q_margin=float(q_margin), land_stop_m=self.base.land_stop_m if land_shield else 0.0,
                       vessel_stop_radii=self.base.vessel_stop_radii if vessel_shield else 0.0)

    def key(self, q_margin, land_shield, vessel_shield) -> tuple:
        return (round(float(q_margin), 6), bool(land_shield), bool(vessel_shield))

    def remember(self, q_margin: float, land_shield: bool, vessel_shield: bool, record) -> None:
        """Store a record already sailed with exactly this setting (the notebook's own run)."""
        self._records[self.key(q_margin, land_shield, vessel_shield)] = record

    def record(self, q_margin: float, land_shield: bool = True, vessel_shield: bool = True):
        """The episode's `EpisodeRecord` under a setting: sailed once, then from the cache."""
        key = self.key(q_margin, land_shield, vessel_shield)
        if key not in self._records:
            nav = SharedPlanNavigator.from_agent(self.agent, env=self.env, planner_factory=self.planner_factory,
                                                 config=self.config(q_margin, land_shield, vessel_shield))
            nav.shared_plans = self._plans
            self._records[key] = nav.navigate(self.grid, self.start, self.goal, traffic=self.traffic, seed=self.seed,
                                              route=self.route)
            self.sailed += 1
        return self._records[key]

    def precompute(self, settings) -> int:
        """Sail every (q_margin, land_shield, vessel_shield) of `settings` now; returns how many are cached.

        The settings share their replans: a plan asked for with the same start, goal, blocked cells, cap and
        seed is made once (the planner is seeded and counts its work, so it would give the same route again)."""
        for setting in settings:
            self.record(*setting)
        return self.cached

    @property
    def cached(self) -> int:
        return len(self._records)

    def show(self, q_margin: float = 0.5, land_shield: bool = True, vessel_shield: bool = True,
             reference: tuple = (0.5, True, True)):
        """The widget's callback: this setting's track over the reference setting's; returns the figure."""
        rec, ref = self.record(q_margin, land_shield, vessel_shield), self.record(*reference)
        fig, ax = plt.subplots(figsize=(9, 6.5))
        draw_map(ax, self.grid)
        draw_path(ax, self.route, color="0.3", ls=":", lw=1, label="first plan")
        draw_path(ax, ref.trajectory, color="0.55", lw=2, label=f"reference: margin {reference[0]:g}, both shields")
        draw_path(ax, rec.trajectory, color=ROUTE_COLOURS["trajectory"], lw=2, label="this setting")
        if not rec.success:
            ax.plot(*(rec.trajectory[-1] / 1e3), "X", color="r", ms=12, label=rec.outcome)
        same_count = len({np.shape(t) for t in rec.traffic}) == 1  # one track per vessel when none is redrawn
        tracks = np.array(rec.traffic) if rec.traffic and same_count else np.empty((0, 0, 2))  # (steps + 1, K, 2)
        for k in range(tracks.shape[1]):
            ax.plot(*(tracks[:, k] / 1e3).T, color=VESSEL, lw=1, alpha=0.6, label="other vessels" if k == 0 else None)
        zoom_to(ax, np.vstack((rec.trajectory, ref.trajectory)), 500)
        shields = ", ".join(s for s, on in (("land", land_shield), ("vessel", vessel_shield)) if on) or "none"
        ax.set_title(f"margin {q_margin:g}, shields: {shields}\n{rec.outcome} after {rec.steps} steps; turned "
                     f"{rec.smoothness:.1f} rad; closest vessel {rec.min_clearance_vessel:.0f} m; "
                     f"{rec.replans} replans",
                     fontsize=10)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        return fig


class SharedPlanNavigator(HybridNavigator):
    """A HybridNavigator whose plans come from `shared_plans` (a dict it fills) when the same plan was asked
    for before: same start, goal, blocked cells, cap, batches, seed and attempt give the same route."""

    shared_plans: dict

    def plan(self, grid, start, goal, cap_s=None, extra_land=None, batches=None, seed=0, attempt=0):
        blocked = None if extra_land is None else np.packbits(extra_land).tobytes()
        key = (grid.name, np.asarray(start, float).tobytes(), np.asarray(goal, float).tobytes(), blocked, cap_s,
               batches, int(seed), int(attempt))
        if key not in self.shared_plans:
            self.shared_plans[key] = super().plan(grid, start, goal, cap_s, extra_land, batches, seed=seed,
                                                  attempt=attempt)
        route = self.shared_plans[key]
        return None if route is None else route.copy()


def decision_figure(nav: RecordingNavigator, step: int, label: str = ""):
    """The two-panel figure of the fusion decision at `step` of `nav`'s last episode: Q bars and CPA picture.

    The callback of notebook 08's step slider; returns the figure."""
    steps = len(nav.recorder.observations)
    if not 0 <= int(step) < steps:
        raise RivernavError(f"step must be in 0..{steps - 1} (the recorded episode's decisions), got {step}")
    obs = nav.recorder.observations[int(step)]
    decision = explain(nav.fusion, obs)
    fig, (ax_q, ax_cpa) = plt.subplots(1, 2, figsize=(13, 5))
    draw_decision(ax_q, decision, f"{label}step {int(step)}: Q-values and what became of each heading")
    draw_cpa(ax_cpa, nav.fusion, obs, decision)
    return fig
