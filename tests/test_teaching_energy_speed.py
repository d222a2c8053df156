"""Notebook 02's speed slider, headless: its callback and the widget's redraw."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from rivernav.energy import VesselModel  # noqa: E402
from rivernav.teaching.energy_speed import draw_speed_bars, energy_per_km, speed_widget  # noqa: E402


def test_against_the_current_costs_most_and_still_water_is_symmetric():
    vessel = VesselModel()
    per_km = energy_per_km(vessel, 3.0, 0.5)
    assert per_km["with"] < per_km["across"] < per_km["against"]
    still = energy_per_km(vessel, 3.0, 0.0)
    assert np.allclose(list(still.values()), still["with"])


def test_bars_follow_the_speed():
    vessel = VesselModel()
    slow, fast = draw_speed_bars(vessel, 1.0, 0.5), draw_speed_bars(vessel, 3.0, 0.5)
    heights = lambda fig: [p.get_height() for p in fig.axes[0].patches]  # noqa: E731
    assert heights(slow) != heights(fast)
    assert "3.0 m/s" in fast.axes[0].get_title()


def test_moving_the_slider_shows_the_bars_of_the_new_speed():
    from rivernav.teaching.energy_speed import SpeedBars
    from rivernav.teaching.live_frames import shown_frame

    box = speed_widget(VesselModel(), current=0.5, speed=2.05, top_speed=4.0)
    slider = box.children[0].children[0]
    assert 2.05 in [value for _, value in slider.options]  # the notebook's speed joins the slider's
    bars = SpeedBars(VesselModel(), 0.5, 0.5, 4.0)
    first = shown_frame(box)
    assert first == bars.png(2.05)  # the first bars, at the notebook's speed, drawn at once
    slider.value = 3.0
    assert shown_frame(box) == bars.png(3.0) != first  # the browser shows that speed's frame


def test_the_bars_sit_on_one_fixed_axis_that_holds_every_speed_of_the_slider():
    from rivernav.teaching.energy_speed import MIN_SPEED, energy_axis

    vessel = VesselModel()
    limits = energy_axis(vessel, 0.5, MIN_SPEED, 6.0)
    slow, fast = draw_speed_bars(vessel, 1.0, 0.5, limits), draw_speed_bars(vessel, 6.0, 0.5, limits)
    assert slow.axes[0].get_ylim() == fast.axes[0].get_ylim() == limits
    assert slow.axes[0].get_yscale() == "log"
    for fig in (slow, fast):
        tops = [p.get_height() for p in fig.axes[0].patches]
        assert all(limits[0] < t < limits[1] for t in tops), tops  # no bar leaves the axis
    assert energy_axis(vessel, 0.5, MIN_SPEED, 4.0)[1] < limits[1]  # the axis follows the slider's range
