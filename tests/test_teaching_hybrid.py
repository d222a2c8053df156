"""The callbacks of notebooks 04 and 08's widgets, run headless."""

import matplotlib

matplotlib.use("Agg")  # headless here; the notebooks draw inline

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rivernav.errors import RivernavError
from rivernav.teaching.hybrid_current_route import CurrentRouteExplorer, informed_ellipse


@pytest.fixture(scope="module")
def explorer():
    return CurrentRouteExplorer("river_bend", seed=0, batch_size=200, n_batches=4)


def test_current_route_callback_draws_both_routes(explorer):
    fig = explorer.show(0.5, "with")
    ax = fig.axes[0]
    route = explorer.route(0.5, "with")
    drawn = [line.get_xydata() for line in ax.get_lines()]
    assert any(np.allclose(xy, route.energy_path / 1e3) for xy in drawn if xy.shape == route.energy_path.shape)
    assert "0.50 m/s with" in ax.get_title()
    plt.close(fig)


def test_current_route_is_cached_and_repeatable(explorer):
    first = explorer.route(0.75, "against")
    count = explorer.cached
    assert explorer.route(0.75, "against") is first  # a second look plans nothing
    assert explorer.cached == count
    fresh = CurrentRouteExplorer("river_bend", seed=0, batch_size=200, n_batches=4).route(0.75, "against")
    np.testing.assert_array_equal(fresh.energy_path, first.energy_path)  # same seed, same batches, same route


def test_the_current_changes_the_energy_and_its_sign_matters(explorer):
    still, down, up = explorer.route(0.0), explorer.route(1.0, "with"), explorer.route(1.0, "against")
    assert down.energy_J < still.energy_J < up.energy_J  # the river carries one way and fights the other
    assert up.saving > 0  # against a strong current the least-energy route beats the shortest one
    assert abs(still.saving) < 1.0  # in still water the shortest route is (almost) the least-energy one


def test_current_route_rejects_bad_settings(explorer):
    with pytest.raises(RivernavError, match="direction"):
        explorer.route(0.5, "sideways")
    with pytest.raises(RivernavError, match="mean_current"):
        explorer.route(-0.1, "with")


def test_informed_ellipse_has_the_focal_sum_on_its_boundary():
    start, goal = np.array([0.0, 0.0]), np.array([300.0, 400.0])
    boundary = informed_ellipse(start, goal, 700.0)
    sums = np.hypot(*(boundary - start).T) + np.hypot(*(boundary - goal).T)
    np.testing.assert_allclose(sums, 700.0)
    with pytest.raises(RivernavError, match="at least the start-goal distance"):
        informed_ellipse(start, goal, 400.0)
    flat = informed_ellipse(start, goal, 500.0)  # a straight route: the set shrinks to the segment
    np.testing.assert_allclose(np.hypot(*(flat - start).T) + np.hypot(*(flat - goal).T), 500.0)


def test_live_figure_redraws_with_the_controls_values_only_when_one_moves():
    import ipywidgets as widgets

    from rivernav.teaching.hybrid_widgets import live_figure

    calls = []

    def callback(a, b):
        calls.append((a, b))
        return plt.figure()

    a, b = widgets.FloatSlider(value=0.5), widgets.ToggleButtons(options=["x", "y"], value="x")
    box = live_figure(callback, {"a": a, "b": b})
    assert calls == []  # nothing is drawn while the cell runs
    a.value = 0.75
    b.value = "y"
    assert calls == [(0.75, "x"), (0.75, "y")]
    assert box.children[-1].__class__.__name__ == "Output"


def test_live_image_draws_its_first_frame_at_once_and_each_move_after():
    import ipywidgets as widgets

    from rivernav.teaching.hybrid_widgets import live_image

    calls, figures = [], []

    def callback(a):
        calls.append(a)
        figures.append(plt.figure(figsize=(1 + a, 1)))
        return figures[-1]

    a = widgets.IntSlider(value=1, min=1, max=3)
    box = live_image(callback, {"a": a}, note="move")
    image = box.children[-1]
    assert calls == [1] and bytes(image.value).startswith(b"\x89PNG")
    first = bytes(image.value)
    a.value = 2
    assert calls == [1, 2] and bytes(image.value) != first  # the wider figure replaced the first
    import io

    from PIL import Image

    from rivernav.teaching.hybrid_widgets import png_width

    width = Image.open(io.BytesIO(bytes(image.value))).size[0]
    assert png_width(bytes(image.value)) == width > png_width(first)
    assert image.layout.width == f"{width}px"  # shown at its own size, not stretched to the page
    assert not any(plt.fignum_exists(f.number) for f in figures)  # closed: the inline backend shows none again


def test_the_current_widget_plans_and_draws_every_setting_up_front_so_a_move_needs_no_kernel():
    from rivernav.teaching.hybrid_current_route import DIRECTIONS, SLIDER_CURRENTS
    from rivernav.teaching.live_frames import shown_frame

    small = CurrentRouteExplorer("river_bend", seed=1, batch_size=100, n_batches=2)
    box = small.widget(0.6, "against")  # 0.6 is not a slider value: it joins the options
    toggle, slider = box.children[0].children
    assert 0.6 in slider.options and slider.value == 0.6
    settings = len(SLIDER_CURRENTS) + 1
    assert small.cached == settings * len(DIRECTIONS)
    plans = 1 + 1 + (settings - 1) * len(DIRECTIONS)  # the shortest route once, still water once, the rest
    assert small.plans == plans and small._live.frames.drawn == settings * len(DIRECTIONS)
    assert len(box.links) == 1 + len(DIRECTIONS)  # the toggle picks a stack, the slider a frame in each
    first = shown_frame(box)
    assert first == small.png(0.6, "against")
    slider.value, toggle.value = 1.5, "with"
    assert shown_frame(box) == small.png(1.5, "with") != first
    assert small.plans == plans and small._live.frames.drawn == settings * len(DIRECTIONS)  # nothing new
    ax = small._live.live.figure.axes[0]
    extent = [e / 1e3 for e in small.grid.extent]
    assert ax.get_xlim() == tuple(extent[:2]) and ax.get_ylim() == tuple(extent[2:])  # fixed axes
    assert small._live._draw((1.5, "with")) == small.png(1.5, "with")  # the kept frame is that setting's drawing
    np.testing.assert_allclose(small._live.energy.get_xydata(), small.route(1.5, "with").energy_path / 1e3)
