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


def test_moving_the_slider_redraws_with_the_new_speed():
    box = speed_widget(VesselModel(), current=0.5, speed=2.0, top_speed=4.0)
    slider, image = box.children[0].children[0], box.children[-1]
    first = bytes(image.value)
    assert first.startswith(b"\x89PNG")  # the first bars are drawn at once, into the widget
    slider.value = 3.0
    assert bytes(image.value) != first
    slider.value = 2.0
    assert bytes(image.value) == first  # the same speed, the same picture (kept, not drawn again)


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
