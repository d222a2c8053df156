"""The epsilon schedule and the discount, as numbers and as the figure behind notebook 07's sliders.

Per step (the kit's default) the action at environment step t is random with probability
    eps_t = max(eps_min, eps_start * decay**t)
because `DQNAgent.observe` decays epsilon once after every stored transition. Per episode, t is replaced
by the number of finished episodes. The expected number of random actions in the first T steps is the
sum of eps_t. The discount weighs a reward k steps ahead by gamma**k; the weights sum to 1 / (1 - gamma),
the "effective horizon" in steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rivernav.dqn.config import DQNConfig
from rivernav.errors import RivernavError


def epsilon_per_step(config: DQNConfig, total_steps: int, steps_per_episode: int) -> np.ndarray:
    """Epsilon used for the action at each step 0..total_steps-1 under `config.epsilon_schedule`.

    `steps_per_episode` (a fixed episode length) matters only for the per-episode schedule.
    """
    if total_steps < 1 or steps_per_episode < 1:
        raise RivernavError(f"need total_steps >= 1 and steps_per_episode >= 1, got {total_steps}, "
                            f"{steps_per_episode}")
    t = np.arange(total_steps)
    decays = t if config.epsilon_schedule == "step" else t // steps_per_episode
    return np.maximum(config.epsilon_min, config.epsilon_start * config.epsilon_decay ** decays.astype(float))


def discount_weights(gamma: float, horizon: int) -> np.ndarray:
    """gamma**k for k = 0..horizon-1: the weight of a reward k steps ahead in the return."""
    if not 0 <= gamma < 1:
        raise RivernavError(f"gamma must be in [0, 1), got {gamma}")
    return gamma ** np.arange(int(horizon), dtype=float)


def steps_until_weight(gamma: float, weight: float) -> int:
    """Smallest k with gamma**k < `weight`: how far ahead a reward still counts for at least that fraction."""
    if gamma == 0:
        return 1
    return max(0, math.floor(math.log(weight) / math.log(gamma)) + 1)


@dataclass(frozen=True)
class ScheduleSummary:
    """The numbers the widget prints beside its figure."""

    floor_step: int  # first step whose action uses the floor value of epsilon
    random_actions: float  # expected random actions in the first total_steps steps (sum of eps_t)
    random_fraction: float  # random_actions / total_steps
    horizon: float  # 1 / (1 - gamma), in steps
    horizon_m: float  # the horizon in metres at step_length
    tenth_weight_step: int  # first k with gamma**k < 0.1: a reward this far ahead counts for < 10 %


def summarize_schedule(config: DQNConfig, total_steps: int, steps_per_episode: int,
                       step_length: float = 15.0) -> ScheduleSummary:
    """The floor step, expected random actions and horizon of `config` over `total_steps` steps."""
    eps = epsilon_per_step(config, total_steps, steps_per_episode)
    at_floor = np.flatnonzero(eps <= config.epsilon_min)
    floor_step = int(at_floor[0]) if len(at_floor) else total_steps
    horizon = 1.0 / (1.0 - config.gamma)
    return ScheduleSummary(floor_step, float(eps.sum()), float(eps.mean()), horizon, horizon * step_length,
                           steps_until_weight(config.gamma, 0.1))


def draw_schedule(fig, epsilon_start: float = 0.9, epsilon_decay: float = 0.995, epsilon_min: float = 0.1,
                  gamma: float = 0.9, steps_per_episode: int = 300, total_steps: int = 3000,
                  step_length: float = 15.0) -> ScheduleSummary:
    """The widget's callback: epsilon per step and per episode over `total_steps`, and the discount weights.

    Clears `fig` and draws two panels on it; returns the per-step schedule's summary.
    """
    config = DQNConfig(epsilon_start=epsilon_start, epsilon_decay=epsilon_decay, epsilon_min=epsilon_min,
                       gamma=gamma, epsilon_schedule="step")
    per_step = summarize_schedule(config, total_steps, steps_per_episode, step_length)
    fig.clear()
    ax_eps, ax_gamma = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.4, 1]})
    t = np.arange(total_steps)
    for schedule, style in (("step", "-"), ("episode", "--")):
        eps = epsilon_per_step(config.replace(epsilon_schedule=schedule), total_steps, steps_per_episode)
        ax_eps.plot(t, eps, style, label=f"per {schedule}: {eps.sum():,.0f} random actions expected")
    if per_step.floor_step < total_steps:
        ax_eps.axvline(per_step.floor_step, color="0.5", lw=0.8, ls=":")
        ax_eps.annotate(f"floor at step {per_step.floor_step}", (per_step.floor_step, epsilon_min),
                        xytext=(5, 12), textcoords="offset points", fontsize=8)
    ax_eps.set(xlabel="environment step t", ylabel="epsilon", ylim=(0, 1.02),
               title=f"eps_t = max({epsilon_min:g}, {epsilon_start:g} x {epsilon_decay:g}^t)")
    ax_eps.legend(fontsize=8)
    shown = max(10, min(200, math.ceil(4 * per_step.horizon)))
    weights = discount_weights(gamma, shown)
    ax_gamma.bar(np.arange(shown), weights, width=1.0, color="tab:green")
    ax_gamma.axvline(per_step.horizon, color="k", lw=1, ls="--",
                     label=f"1 / (1 - gamma) = {per_step.horizon:.1f} steps")
    ax_gamma.set(xlabel="steps ahead k", ylabel="weight gamma^k", ylim=(0, 1.02),
                 title=f"gamma = {gamma:g}: horizon ~{per_step.horizon_m:,.0f} m")
    ax_gamma.legend(fontsize=8)
    fig.tight_layout()
    return per_step


# Our choice: the discount panel's fixed width in steps ahead, twice the horizon at the gamma slider's top (0.99),
# so the axis never moves while gamma does.
WEIGHTS_SHOWN = 200
NOTE_BOX = {"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1.5}  # notes stay legible over curves
SLIDER_NAMES = ("epsilon_start", "epsilon_decay", "epsilon_min", "gamma", "steps_per_episode")


class ScheduleExplorer:
    """`draw_schedule`'s two panels redrawn in place for notebook 07's sliders: fixed axes (steps 0..total_steps,
    epsilon and weight 0..1.02, `WEIGHTS_SHOWN` steps ahead), the curves, markers and titles set per move."""

    def __init__(self, config: DQNConfig | None = None, steps_per_episode: int = 300, total_steps: int = 3000,
                 step_length: float = 15.0):
        from rivernav.teaching.live_frames import FrameCache, LiveFrame

        config = config or DQNConfig()
        self.total_steps, self.step_length = int(total_steps), float(step_length)
        self.values = {"epsilon_start": config.epsilon_start, "epsilon_decay": config.epsilon_decay,
                       "epsilon_min": config.epsilon_min, "gamma": config.gamma,
                       "steps_per_episode": int(steps_per_episode)}
        self.live = LiveFrame((11, 3.6))
        ax_eps, ax_gamma = self.live.figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.4, 1]})
        t = np.arange(self.total_steps)
        self.step_line, = ax_eps.plot(t, np.zeros(len(t)), "-", color="C0", label="per step (the kit's)")
        self.episode_line, = ax_eps.plot(t, np.zeros(len(t)), "--", color="C1", label="per episode")
        self.floor_line = ax_eps.axvline(0, color="0.5", lw=0.8, ls=":")
        self.floor_note = ax_eps.annotate("", (0, 0), xytext=(5, 12), textcoords="offset points", fontsize=8)
        self.counts = ax_eps.text(0.98, 0.62, "", transform=ax_eps.transAxes, ha="right", fontsize=8, bbox=NOTE_BOX)
        ax_eps.set(xlabel="environment step t", ylabel="epsilon", xlim=(0, self.total_steps), ylim=(0, 1.02),
                   title="eps_t = max(0.1, 0.9 x 0.995^t)")
        legends = [ax_eps.legend(fontsize=8, loc="upper right")]
        k = np.arange(WEIGHTS_SHOWN + 1)
        self.weights = ax_gamma.stairs(np.zeros(WEIGHTS_SHOWN), k, fill=True, color="tab:green")
        self.horizon_line = ax_gamma.axvline(0, color="k", lw=1, ls="--", label="1 / (1 - gamma) steps")
        self.horizon_note = ax_gamma.text(0.98, 0.75, "", transform=ax_gamma.transAxes, ha="right", fontsize=8,
                                          bbox=NOTE_BOX)
        ax_gamma.set(xlabel="steps ahead k", ylabel="weight gamma^k", xlim=(0, WEIGHTS_SHOWN), ylim=(0, 1.02),
                     title="gamma = 0.9: horizon ~150 m")
        legends.append(ax_gamma.legend(fontsize=8, loc="upper right"))
        self.live.figure.tight_layout()
        self.titles = (ax_eps.title, ax_gamma.title)
        self.live.moving(self.step_line, self.episode_line, self.floor_line, self.floor_note,
                         self.weights, self.horizon_line, *self.titles, *legends, self.counts, self.horizon_note)
        self.frames = FrameCache(self._draw)
        self.update()  # the artists hold the first values, so a saved copy of the figure shows them

    def summary(self, **values) -> ScheduleSummary:
        """The per-step schedule's summary at `values` (the sliders' names; missing ones: the current values)."""
        return summarize_schedule(self._config(values), self.total_steps, self._merged(values)["steps_per_episode"],
                                  self.step_length)

    def _merged(self, values: dict) -> dict:
        merged = {**self.values, **values}
        merged["epsilon_min"] = min(merged["epsilon_min"], merged["epsilon_start"])  # a floor above the start: none
        return merged

    def _config(self, values: dict) -> DQNConfig:
        v = self._merged(values)
        return DQNConfig(epsilon_start=v["epsilon_start"], epsilon_decay=v["epsilon_decay"],
                         epsilon_min=v["epsilon_min"], gamma=v["gamma"], epsilon_schedule="step")

    def update(self, **values) -> ScheduleSummary:
        """Set every moving artist to `values`; returns the per-step summary drawn."""
        v = self._merged(values)
        config, per_episode = self._config(v), int(v["steps_per_episode"])
        summary = summarize_schedule(config, self.total_steps, per_episode, self.step_length)
        per_step = epsilon_per_step(config, self.total_steps, per_episode)
        by_episode = epsilon_per_step(config.replace(epsilon_schedule="episode"), self.total_steps, per_episode)
        self.step_line.set_ydata(per_step)
        self.episode_line.set_ydata(by_episode)
        floored = summary.floor_step < self.total_steps
        for artist in (self.floor_line, self.floor_note):
            artist.set_visible(floored)
        self.floor_line.set_xdata([summary.floor_step] * 2)
        self.floor_note.xy = (summary.floor_step, config.epsilon_min)
        self.floor_note.set_text(f"floor at step {summary.floor_step}")
        self.counts.set_text(f"random actions expected:\nper step {per_step.sum():,.0f}, "
                             f"per episode {by_episode.sum():,.0f}")
        self.weights.set_data(discount_weights(config.gamma, WEIGHTS_SHOWN))
        self.horizon_line.set_xdata([summary.horizon] * 2)
        self.horizon_note.set_text(f"1 / (1 - gamma) = {summary.horizon:.1f} steps")
        self.titles[0].set_text(f"eps_t = max({config.epsilon_min:g}, {config.epsilon_start:g} x "
                                f"{config.epsilon_decay:g}^t)")
        self.titles[1].set_text(f"gamma = {config.gamma:g}: horizon ~{summary.horizon_m:,.0f} m")
        return summary

    def _draw(self, key: tuple) -> bytes:
        self.update(**dict(zip(SLIDER_NAMES, key)))
        return self.live.png()

    def png(self, **values) -> bytes:
        """The two panels at `values` as PNG bytes (drawn once per setting, then from the cache)."""
        v = self._merged(values)
        return self.frames(tuple(round(float(v[name]), 6) for name in SLIDER_NAMES))

    def caption(self, **values) -> str:
        """The line under the figure: floor step, random actions, horizon and the 10 % weight step."""
        s = self.summary(**values)
        return (f"per step: floor at step {s.floor_step}; {s.random_actions:,.0f} of {self.total_steps:,} actions "
                f"random on average ({100 * s.random_fraction:.1f} %); horizon {s.horizon:.1f} steps = "
                f"{s.horizon_m:,.0f} m; a reward {s.tenth_weight_step} steps ahead counts < 10 %")

    def widget(self):
        """Sliders for epsilon start, decay, floor, gamma and episode length over the figure, drawn at once at
        the explorer's values. Returned, not displayed: the notebook's cell shows it once, as its value."""
        import ipywidgets as widgets

        from rivernav.teaching.live_frames import image_widget

        v = self.values
        sliders = {
            "epsilon_start": widgets.FloatSlider(value=v["epsilon_start"], min=0.1, max=1.0, step=0.05,
                                                 description="eps start"),
            "epsilon_decay": widgets.FloatSlider(value=v["epsilon_decay"], min=0.95, max=0.9999, step=0.0001,
                                                 description="decay", readout_format=".4f"),
            "epsilon_min": widgets.FloatSlider(value=v["epsilon_min"], min=0.0, max=0.5, step=0.01,
                                               description="eps floor"),
            "gamma": widgets.FloatSlider(value=v["gamma"], min=0.0, max=0.99, step=0.01, description="gamma"),
            "steps_per_episode": widgets.IntSlider(value=min(max(v["steps_per_episode"], 50), 1000), min=50,
                                                   max=1000, step=50, description="steps/ep"),
        }
        return image_widget(self.png, sliders, text=self.caption,
                            rows=[list(SLIDER_NAMES[:3]), list(SLIDER_NAMES[3:])])


def schedule_widget(total_steps: int = 3000, step_length: float = 15.0, config: DQNConfig | None = None,
                    steps_per_episode: int = 300):
    """`ScheduleExplorer(...).widget()`: the sliders over the schedule's figure, drawn at once."""
    return ScheduleExplorer(config, steps_per_episode, total_steps, step_length).widget()
