"""Notebook 02's speed slider: energy per kilometre with, across and against a uniform current."""

from __future__ import annotations

import numpy as np

from rivernav.energy import VesselModel

DIRECTIONS = ("with", "across", "against")


def energy_per_km(vessel: VesselModel, speed: float, current: float) -> dict[str, float]:
    """MJ per km through the water at `speed` (m/s) in a uniform `current` (m/s) along, across and
    against the course; infinite where the vessel cannot make headway."""
    along_across = {"with": (current, 0.0), "across": (0.0, current), "against": (-current, 0.0)}
    return {k: float(vessel.energy_per_metre(speed, a, c)) * 1e-3 for k, (a, c) in along_across.items()}


MIN_SPEED = 0.5  # m/s, the slider's low end (our choice: below it a 0.5 m/s current stops the vessel)
AXIS_SAMPLES = 60  # speeds sampled for the widget's fixed axis (our choice: the curves are smooth)
AXIS_PADDING = 2.0  # the fixed axis reaches this factor beyond the extremes (room for the bar labels)


def energy_axis(vessel: VesselModel, current: float, low: float, high: float) -> tuple[float, float]:
    """MJ/km limits that hold every finite bar between `low` and `high` m/s, padded: the slider's fixed axis.

    Logarithmic, because energy per km grows about 3,000-fold over a 0.5-6 m/s slider (wave-making
    resistance grows with the Froude number to the fourth power)."""
    values = np.array([e for s in np.linspace(low, high, AXIS_SAMPLES) for e in energy_per_km(vessel, s, current)
                       .values()])
    finite = values[np.isfinite(values) & (values > 0)]
    return float(finite.min() / AXIS_PADDING), float(finite.max() * AXIS_PADDING)


def draw_speed_bars(vessel: VesselModel, speed: float, current: float, limits: tuple[float, float] | None = None):
    """The slider's callback: a bar per direction, titled with the speed and the engine power. With `limits`
    (MJ/km) the axis is logarithmic and fixed there, so bars rise and fall as the slider moves."""
    import matplotlib.pyplot as plt

    per_km = energy_per_km(vessel, speed, current)
    fig, ax = plt.subplots(figsize=(6, 3))
    floor = limits[0] if limits else 0.0
    heights = [e if np.isfinite(e) else floor for e in per_km.values()]
    bars = ax.bar(list(per_km), heights, color=["C0", "C2", "C3"])
    ax.bar_label(bars, labels=[f"{e:.2f}" if np.isfinite(e) else "no headway" for e in per_km.values()])
    ax.set(ylabel="MJ per km", title=f"{speed:.1f} m/s through the water: power {vessel.power(speed) / 1e3:.2f} kW")
    if limits:
        ax.set_yscale("log")
        ax.set_ylim(*limits)
        ax.set_ylabel("MJ per km (log scale)")
    else:
        ax.margins(y=0.2)
    return fig


class SpeedBars:
    """`draw_speed_bars` redrawn in place for the slider: three bars on the fixed log axis of `energy_axis`,
    their heights, labels and the title changed per speed, each speed's frame kept once drawn."""

    def __init__(self, vessel: VesselModel, current: float, low: float = MIN_SPEED, high: float = 6.0):
        from rivernav.teaching.live_frames import FrameCache, LiveFrame

        self.vessel, self.current = vessel, float(current)
        self.limits = energy_axis(vessel, current, low, high)
        self.live = LiveFrame((6, 3))
        ax = self.live.figure.add_subplot()
        floor = self.limits[0]
        self.bars = ax.bar(list(DIRECTIONS), [floor] * 3, bottom=floor, color=["C0", "C2", "C3"])
        self.labels = [ax.annotate("", (x, floor), xytext=(0, 3), textcoords="offset points", ha="center",
                                   va="bottom") for x in range(len(DIRECTIONS))]
        ax.set_yscale("log")
        ax.set_ylim(*self.limits)
        ax.set(ylabel="MJ per km (log scale)", title="0.0 m/s through the water: power 0.00 kW")
        self.live.figure.tight_layout()
        self.live.moving(*self.bars, *self.labels, ax.title)
        self.title = ax.title
        self.frames = FrameCache(self._draw)

    def update(self, speed: float) -> dict[str, float]:
        """Set the bars, labels and title to `speed` (m/s); returns the MJ/km drawn."""
        per_km = energy_per_km(self.vessel, speed, self.current)
        floor = self.limits[0]
        for bar, label, energy in zip(self.bars, self.labels, per_km.values()):
            top = energy if np.isfinite(energy) else floor
            bar.set_height(top - floor)
            label.xy = (bar.get_x() + bar.get_width() / 2, top)
            label.set_text(f"{energy:.2f}" if np.isfinite(energy) else "no headway")
        self.title.set_text(f"{speed:.1f} m/s through the water: power {self.vessel.power(speed) / 1e3:.2f} kW")
        return per_km

    def _draw(self, speed: float) -> bytes:
        self.update(speed)
        return self.live.png()

    def png(self, speed: float) -> bytes:
        """The bars at `speed` as PNG bytes (drawn once per speed, then from the cache)."""
        return self.frames(round(float(speed), 6))


SLIDER_STEP = 0.1  # m/s between the slider's speeds (our choice: fine enough to watch the wave term take over)


def slider_speeds(speed: float, top_speed: float) -> list[float]:
    """The slider's speeds: MIN_SPEED to `top_speed` every SLIDER_STEP m/s, with the notebook's `speed` among them."""
    count = int(round((top_speed - MIN_SPEED) / SLIDER_STEP)) + 1
    return sorted({*np.round(MIN_SPEED + SLIDER_STEP * np.arange(count), 6).tolist(), round(float(speed), 6)})


def speed_widget(vessel: VesselModel, current: float, speed: float, top_speed: float):
    """A speed slider over `SpeedBars` on one fixed axis: every speed's bars drawn now (a few dozen small frames),
    switched by the browser as the slider moves; the first bars are those at `speed`."""
    import ipywidgets as widgets

    from rivernav.teaching.live_frames import stacked_widget

    bars = SpeedBars(vessel, current, MIN_SPEED, top_speed)
    speeds = slider_speeds(speed, top_speed)
    slider = widgets.SelectionSlider(options=[(f"{s:.1f}", s) for s in speeds], value=round(float(speed), 6),
                                     description="speed [m/s]")
    return stacked_widget([bars.png(s) for s in speeds], [slider],
                          note="move the slider: the bars are redrawn here, on a fixed axis")
