"""Notebook 08's two widgets, redrawn in place (`rivernav.teaching.live_frames`) so a move answers at once.

* `LiveDecisions(nav)`: the step slider over one recorded episode. Every step's decision is taken apart once
  (`explain`), the axes are fixed over the whole episode (the Q-values' range, the relative-motion window),
  and a move only sets the bars, tracks and texts of that step.
* `ReplayExplorer(replay)`: the margin and shield controls. Every setting of the controls is sailed when it is
  built (`FusionReplay.precompute`, replans shared between settings that ask for the same plan), so a move
  only draws the chosen setting's track on a fixed map window.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle

from rivernav.colregs import cpa_tcpa
from rivernav.env.observation import decode
from rivernav.plotting import ROUTE_COLOURS, draw_map, draw_path
from rivernav.teaching.hybrid_fusion import CHOSEN, KEPT, LAND, OUTSIDE_MARGIN, VESSEL, FusionDecision, explain
from rivernav.teaching.live_frames import FrameCache, LiveFrame

REASON_COLOURS = {"chosen": CHOSEN, "allowed": KEPT, "outside margin": OUTSIDE_MARGIN, "land shield": LAND,
                  "vessel shield": VESSEL}
TRACK_POINTS = 20  # points per relative track (our choice: straight lines, drawn smooth enough)
MAX_VESSELS = 3  # vessels in the DQN's state (the paper's obstacle slots)
GAP_FLOOR = -5.0  # Q units: the lowest gap drawn (our choice: ten times the tuned margin; lower bars are cut off)
# The margin slider's values (Q units): the greedy DQN (0), the tuned range, and a waypoint follower (100).
REPLAY_MARGINS = (0.0, 0.25, 0.5, 1.0, 2.0, 5.0, 100.0)


def _decisions(nav) -> list[FusionDecision]:
    return [explain(nav.fusion, obs) for obs in nav.recorder.observations]


class LiveDecisions:
    """`decision_figure` for every step of `nav`'s last episode, on fixed axes, redrawn in place."""

    def __init__(self, nav, label: str = "", decisions: list[FusionDecision] | None = None):
        self.nav, self.label = nav, label
        self.decisions = decisions if decisions is not None else _decisions(nav)
        self.shield = nav.fusion.vessel
        self.horizon = self.shield.horizon if self.shield is not None else 60.0
        self.views = [decode(obs, nav.fusion.sensor_range, self.shield.velocity_scale if self.shield else 1.0)
                      for obs in nav.recorder.observations]
        self.live = LiveFrame((13, 5))
        ax_q, ax_cpa = self.live.figure.subplots(1, 2)
        self._q_panel(ax_q)
        self._cpa_panel(ax_cpa)
        self.live.figure.tight_layout()
        self.frames = FrameCache(self._draw)

    def __len__(self) -> int:
        return len(self.decisions)

    def _q_panel(self, ax) -> None:
        """Q-values as gaps below the best shielded action, Q(s, a) - max Q over A_vessel: the rule's own measure,
        so the margin's cut sits at -m at every step and one fixed axis serves the whole episode."""
        gaps = [self._gaps(d) for d in self.decisions]
        margin = self.decisions[0].margin
        self.bottom = max(min(min(g.min() for g in gaps), -margin) - 0.3, GAP_FLOOR)
        top = max(max(g.max() for g in gaps), 0.0)
        self.q_top = top + 0.8 * (top - self.bottom) + 0.3  # room for the labels and the legend
        x = np.arange(len(self.decisions[0].q))
        self.bars = ax.bar(x, np.ones(len(x)), bottom=self.bottom, edgecolor="k")
        self.values = [ax.text(xi, 0, "", ha="center", va="bottom", fontsize=8) for xi in x]
        ax.axhline(-margin, color="k", ls="--", lw=1, label=f"cut: best - margin ({margin:g})")
        ax.axhline(0.0, color="0.6", lw=0.8)
        for name, colour in REASON_COLOURS.items():
            ax.bar([0], [0], bottom=self.bottom, color=colour, label=name)  # legend entries only (zero height)
        ax.set_xticks(x, [f"{t:+.0f}°" for t in self.decisions[0].turns_deg])
        self.route_mark = ax.annotate("route", (0, self.bottom), xytext=(0, self.bottom + 0.3 * (0 - self.bottom)),
                                      ha="center", arrowprops={"arrowstyle": "->"}, fontsize=8)
        ax.set(xlabel="heading change", ylabel="Q(s, a) - best shielded Q", ylim=(self.bottom, self.q_top),
               title=f"{self.label}step 0: Q-values and what became of each heading\nroute's next waypoint at +0°")
        ax.legend(loc="upper left", fontsize=7, ncol=3)  # still: the fixed top leaves the bars room below it
        self.q_title = ax.title
        self.live.moving(*self.bars, *self.values, self.route_mark, self.q_title)

    @staticmethod
    def _gaps(d: FusionDecision) -> np.ndarray:
        return d.q - d.q[d.shield_kept].max()

    def _tracks(self, step: int):
        """Per (action, vessel): the relative track over the horizon and the closest point (TCPA capped)."""
        view = self.views[step]
        own = self.shield.own_change if self.shield is not None else np.zeros((len(self.decisions[0].q), 2))
        times = np.linspace(0, self.horizon, TRACK_POINTS)[:, None]
        out = {}
        for a in range(len(own)):
            for j, (p, w) in enumerate(zip(view.obstacle_positions, view.obstacle_velocities)):
                relative = w - own[a]
                t = min(float(cpa_tcpa(np.zeros(2), own[a], p, w)[1]), self.horizon)
                out[a, j] = (p + relative * times, p + relative * t, t)
        return out

    def _cpa_panel(self, ax) -> None:
        points = [np.zeros((1, 2))]  # the window holds every sensed vessel and closest point; long tracks run off it
        for step in range(len(self)):
            points += [np.vstack((track[:1], closest)) for track, closest, _ in self._tracks(step).values()]
        stop = self.shield.stop if self.shield is not None else 0.0
        reach = max(float(np.abs(np.vstack(points)).max()), stop) * 1.15 + 30.0
        ax.plot(0, 0, marker=(3, 0, -90), color="k", ms=12)  # our vessel, bow along +x (forward)
        if self.shield is not None:
            ax.add_patch(Circle((0, 0), stop, color=VESSEL, alpha=0.15, label=f"stop {stop:.0f} m"))
        n_actions = len(self.decisions[0].q)
        self.tracks = {(a, j): ax.plot([], [], lw=1)[0] for a in range(n_actions) for j in range(MAX_VESSELS)}
        self.closest = {key: ax.plot([], [], "o", ms=4)[0] for key in self.tracks}
        self.turn_labels = {(a, 0): ax.annotate("", (0, 0), fontsize=7) for a in range(n_actions)}  # nearest vessel
        self.chosen_note = ax.annotate("", (0, 0), xytext=(6, 6), textcoords="offset points", fontsize=8)
        self.vessels, = ax.plot([], [], "s", color=VESSEL, ms=7)
        ax.set_aspect("equal")
        ax.set(xlim=(-reach, reach), ylim=(-reach, reach), xlabel="forward [m]", ylabel="left [m]",
               title=f"vessels relative to us, {self.horizon:.0f} s ahead per heading")
        if self.shield is not None:
            ax.legend(loc="lower left", fontsize=8)
        self.live.moving(*self.tracks.values(), *self.closest.values(), *self.turn_labels.values(), self.chosen_note,
                         self.vessels)

    def update(self, step: int) -> FusionDecision:
        """Set every moving artist to decision `step`."""
        d = self.decisions[int(step)]
        reasons = [d.reason(a) for a in range(len(d.q))]
        for bar, text, q, gap, reason in zip(self.bars, self.values, d.q, self._gaps(d), reasons):
            bar.set_height(max(gap, self.bottom) - self.bottom)
            bar.set_facecolor(REASON_COLOURS[reason])
            bar.set_linewidth(2.5 if reason == "chosen" else 0.5)
            text.set_position((bar.get_x() + bar.get_width() / 2, max(gap, self.bottom) + 0.03))
            text.set_text(f"Q {q:.2f}\n{reason}")
        route = round(d.route_bearing_deg) + 0.0  # + 0.0: no "-0"
        nearest = int(np.argmin(np.abs(d.turns_deg - route)))
        self.route_mark.xy = (nearest, self.bottom)
        self.route_mark.set_position((nearest, self.bottom + 0.3 * (0 - self.bottom)))
        self.q_title.set_text(f"{self.label}step {int(step)}: Q-values and what became of each heading\n"
                              f"route's next waypoint at {route:+.0f}°")
        self._update_tracks(int(step), d)
        return d

    def _update_tracks(self, step: int, d: FusionDecision) -> None:
        tracks = self._tracks(step)
        self.chosen_note.set_visible(False)
        for key, line in self.tracks.items():
            a, _ = key
            shown = key in tracks
            label = self.turn_labels.get(key)
            for artist in (line, self.closest[key], *([label] if label else [])):
                artist.set_visible(shown)
            if not shown:
                continue
            track, closest, tcpa = tracks[key]
            colour = CHOSEN if a == d.chosen else ("0.6" if not d.shield_kept[a] else KEPT)
            line.set_data(*track.T)
            line.set_color(colour)
            line.set_linewidth(2.5 if a == d.chosen else 1)
            self.closest[key].set_data([closest[0]], [closest[1]])
            self.closest[key].set_color(colour)
            if label is not None:
                label.xy = tuple(track[-1])
                label.set_text(f"{d.turns_deg[a]:+.0f}°")
                label.set_color(colour)
            if a == d.chosen:
                self.chosen_note.set_visible(True)
                self.chosen_note.xy = tuple(closest)
                self.chosen_note.set_text(f"{d.turns_deg[a]:+.0f}°: DCPA {np.hypot(*closest):.0f} m\n"
                                          f"at TCPA {tcpa:.0f} s")
        view = self.views[step]
        self.vessels.set_data(*np.asarray(view.obstacle_positions, float).reshape(-1, 2).T)

    def _draw(self, step: int) -> bytes:
        self.update(step)
        return self.live.png()

    def png(self, step: int) -> bytes:
        """Decision `step` as PNG bytes (drawn once, then from the cache)."""
        if not 0 <= int(step) < len(self):
            from rivernav.errors import RivernavError

            raise RivernavError(f"step must be in 0..{len(self) - 1} (the recorded episode's decisions), got {step}")
        return self.frames(int(step))

    def widget(self, step: int = 0):
        """A step slider over the decision figure, drawn at once at `step`."""
        import ipywidgets as widgets

        from rivernav.teaching.live_frames import image_widget

        slider = widgets.IntSlider(value=int(step), min=0, max=len(self) - 1, description="step")
        return image_widget(self.png, {"step": slider}, note="move the slider: that step's decision is drawn here")


class ReplayExplorer:
    """`FusionReplay.show` for every margin x land shield x vessel shield setting, sailed up front, drawn in place
    on one map window that holds every setting's track."""

    def __init__(self, replay, reference: tuple, margins=REPLAY_MARGINS, margin_m: float = 500.0):
        self.replay, self.reference, self.margins = replay, tuple(reference), tuple(margins)
        self.settings = [(m, land, vessel) for m in self.margins for land in (False, True) for vessel in (False, True)]
        replay.precompute([*self.settings, self.reference])
        records = {s: replay.record(*s) for s in self.settings}
        ref = replay.record(*self.reference)
        self.live = LiveFrame((9, 6.5))
        ax = self.live.figure.add_subplot()
        draw_map(ax, replay.grid)
        draw_path(ax, replay.route, color="0.3", ls=":", lw=1, label="first plan")
        draw_path(ax, ref.trajectory, color="0.55", lw=2,
                  label=f"reference: margin {self.reference[0]:g}, both shields")
        self.track, = ax.plot([], [], lw=2, color=ROUTE_COLOURS["trajectory"], label="this setting")
        self.end, = ax.plot([], [], "X", color="r", ms=12, label="where it failed")
        most = max((np.shape(r.traffic[0])[0] for r in records.values() if r.traffic), default=0)
        self.boats = [ax.plot([], [], color=VESSEL, lw=1, alpha=0.6, label="other vessels" if k == 0 else None)[0]
                      for k in range(most)]
        everything = np.vstack([ref.trajectory, *[r.trajectory for r in records.values()]]) / 1e3
        lo, hi = everything.min(axis=0) - margin_m / 1e3, everything.max(axis=0) + margin_m / 1e3
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]))
        ax.set_title("margin 0, shields: none\nsuccess after 0 steps; turned 0.0 rad; closest vessel 0 m; 0 replans",
                     fontsize=10)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        self.live.figure.tight_layout()
        self.title = ax.title
        self.live.moving(*self.boats, self.track, self.end, self.title)
        self.frames = FrameCache(self._draw)

    def update(self, q_margin: float, land_shield: bool, vessel_shield: bool):
        rec = self.replay.record(q_margin, land_shield, vessel_shield)
        self.track.set_data(*(rec.trajectory / 1e3).T)
        self.end.set_visible(not rec.success)
        self.end.set_data([rec.trajectory[-1, 0] / 1e3], [rec.trajectory[-1, 1] / 1e3])
        same_count = len({np.shape(t) for t in rec.traffic}) == 1  # one track per vessel when none is redrawn
        tracks = np.array(rec.traffic) if rec.traffic and same_count else np.empty((0, 0, 2))
        for k, line in enumerate(self.boats):
            line.set_visible(k < tracks.shape[1])
            if k < tracks.shape[1]:
                line.set_data(*(tracks[:, k] / 1e3).T)
        shields = ", ".join(s for s, on in (("land", land_shield), ("vessel", vessel_shield)) if on) or "none"
        self.title.set_text(f"margin {q_margin:g}, shields: {shields}\n{rec.outcome} after {rec.steps} steps; "
                            f"turned {rec.smoothness:.1f} rad; closest vessel {rec.min_clearance_vessel:.0f} m; "
                            f"{rec.replans} replans")
        return rec

    def _draw(self, key: tuple) -> bytes:
        self.update(*key)
        return self.live.png()

    def png(self, q_margin: float, land_shield: bool, vessel_shield: bool) -> bytes:
        return self.frames(self.replay.key(q_margin, land_shield, vessel_shield))

    def widget(self, q_margin: float = 0.0, land_shield: bool = False, vessel_shield: bool = False):
        """The shield toggles and the margin slider over the replayed track: every setting drawn now, switched by
        the browser (`rivernav.teaching.live_frames.stacked_widget`); first shown at the given setting."""
        import ipywidgets as widgets

        from rivernav.teaching.live_frames import stacked_widget

        onoff = [("off", False), ("on", True)]
        land = widgets.ToggleButtons(options=onoff, value=bool(land_shield), description="land shield")
        vessel = widgets.ToggleButtons(options=onoff, value=bool(vessel_shield), description="vessel shield")
        margin = widgets.SelectionSlider(options=list(self.margins), value=q_margin, description="margin m",
                                         style={"description_width": "initial"})
        frames = [[[self.png(m, ls, vs) for m in self.margins] for vs in (False, True)] for ls in (False, True)]
        return stacked_widget(frames, [land, vessel, margin], note="move a control: that setting's episode "
                                                                   "(sailed and drawn when the cell ran) is shown here")
