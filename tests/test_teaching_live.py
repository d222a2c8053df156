"""Widgets that answer at once: figures redrawn in place, frames cached, the explored settings computed up front.

Wall-clock limits would be flaky on a shared machine, so these tests check what makes a redraw fast instead:
a move draws only the moving artists on fixed axes, a value seen before draws nothing, and the cached path of a
widget plans or sails nothing. The browser test (tests/browser/test_lab.py) times the redraws themselves.
"""

import io

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from rivernav.errors import RivernavError  # noqa: E402
from rivernav.teaching.live_frames import FrameCache, LiveFrame, encode_png, image_widget, png_size  # noqa: E402


def pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def test_a_blitted_frame_is_the_full_drawing_of_the_same_figure():
    live = LiveFrame((3, 2), dpi=50)
    ax = live.figure.add_subplot()
    ax.set(xlim=(0, 1), ylim=(0, 1))
    line, = ax.plot([], [], color="r", lw=3)
    live.moving(line)
    frames = []
    for y in (0.2, 0.7):  # two frames in a row: the second must not keep the first's line
        line.set_data([0.2, 0.8], [y, 0.5])
        frames.append(live.png())
    with live.whole():
        live.canvas.draw()
        full = encode_png(live.canvas)
    frame = frames[-1]
    assert np.array_equal(pixels(frame), pixels(full))  # nothing lost, nothing stale from the last frame
    assert not np.array_equal(pixels(frames[0]), pixels(frame))
    assert live.frames == 2 and png_size(frame) == (150, 100)
    assert line.get_animated()  # `whole` hands the artist back to the frames


def test_the_frame_cache_draws_a_key_once_and_forgets_the_oldest():
    drawn = []
    cache = FrameCache(lambda key: drawn.append(key) or bytes([key]), size=2)
    assert cache(1) == b"\x01" and cache(1) == b"\x01" and drawn == [1]
    cache(2), cache(3)  # 1 is now the oldest and falls out
    assert len(cache) == 2 and cache.drawn == 3
    cache(1)
    assert drawn == [1, 2, 3, 1]


def test_the_image_widget_shows_the_first_frame_at_once_and_its_caption_follows():
    import ipywidgets as widgets

    calls = []
    slider = widgets.IntSlider(value=1, min=1, max=3)
    frame = LiveFrame((1, 1), dpi=20)

    def render(a):
        calls.append(a)
        return frame.png()

    box = image_widget(render, {"a": slider}, text=lambda a: f"a is {a}")
    image, caption = box.children[-2], box.children[-1]
    assert calls == [1] and bytes(image.value).startswith(b"\x89PNG") and caption.value == "a is 1"
    slider.value = 3
    assert calls == [1, 3] and caption.value == "a is 3"
    assert image.layout.width == "20px"


def test_the_speed_bars_move_on_one_fixed_axis_and_a_speed_seen_before_draws_nothing():
    from rivernav.energy import VesselModel
    from rivernav.teaching.energy_speed import MIN_SPEED, SpeedBars, energy_axis, energy_per_km, speed_widget

    vessel = VesselModel()
    bars = SpeedBars(vessel, 0.5, MIN_SPEED, 4.0)
    ax = bars.live.figure.axes[0]
    slow = bars.png(1.0)
    limits = ax.get_ylim()
    fast = bars.png(3.0)
    assert ax.get_ylim() == limits == energy_axis(vessel, 0.5, MIN_SPEED, 4.0)  # the axis never rescales
    expected = energy_per_km(vessel, 3.0, 0.5)
    tops = [b.get_y() + b.get_height() for b in bars.bars]
    np.testing.assert_allclose(tops, list(expected.values()))
    assert "3.0 m/s" in bars.title.get_text() and slow != fast
    assert bars.png(1.0) == slow and bars.frames.drawn == 2  # back to 1 m/s: the kept frame

    from rivernav.teaching.live_frames import shown_frame

    box = speed_widget(vessel, current=0.5, speed=2.0, top_speed=4.0)
    slider = box.children[0].children[0]
    assert len(box.links) == 1 and box.links[0].source == (slider, "index")  # the browser switches, no kernel
    first = shown_frame(box)
    slider.value = 3.0
    assert shown_frame(box) != first and shown_frame(box).startswith(b"\x89PNG")


def test_the_schedule_figure_follows_the_sliders_on_fixed_axes():
    from rivernav.dqn.config import DQNConfig
    from rivernav.teaching.dqn_schedule import WEIGHTS_SHOWN, ScheduleExplorer, epsilon_per_step

    explorer = ScheduleExplorer(DQNConfig(), steps_per_episode=100, total_steps=800)
    ax_eps, ax_gamma = explorer.live.figure.axes
    summary = explorer.update(epsilon_start=1.0, epsilon_decay=0.99, epsilon_min=0.05, gamma=0.5)
    config = DQNConfig(epsilon_start=1.0, epsilon_decay=0.99, epsilon_min=0.05, gamma=0.5)
    np.testing.assert_allclose(explorer.step_line.get_ydata(), epsilon_per_step(config, 800, 100))
    np.testing.assert_allclose(explorer.episode_line.get_ydata(),
                               epsilon_per_step(config.replace(epsilon_schedule="episode"), 800, 100))
    np.testing.assert_allclose(explorer.weights.get_data().values, 0.5 ** np.arange(WEIGHTS_SHOWN))
    assert summary.floor_step == 299 and explorer.floor_line.get_xdata()[0] == 299
    assert ax_eps.get_xlim() == (0, 800) and ax_gamma.get_xlim() == (0, WEIGHTS_SHOWN)
    explorer.update(epsilon_min=0.0, epsilon_decay=0.9999)  # no floor within the 800 steps: no floor marker
    assert not explorer.floor_line.get_visible() and not explorer.floor_note.get_visible()

    box = explorer.widget()
    sliders = [w for row in box.children[:2] for w in row.children]
    image, caption = box.children[-2], box.children[-1]
    first, text = bytes(image.value), caption.value
    sliders[3].value = 0.99  # gamma
    assert bytes(image.value) != first and "horizon 100.0 steps" in caption.value and caption.value != text


def test_the_live_stepper_frame_is_the_static_drawing():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from rivernav.maps import load_map
    from rivernav.planning import PlanningProblem
    from rivernav.teaching.bitstar_stepper import BatchStepper

    grid = load_map("river_bend")
    stepper = BatchStepper.record(PlanningProblem(grid, grid.default_start, grid.default_goal), 3, batch_size=60)
    for batch in (0, 2):
        fig = Figure(figsize=(7.5, 6.0))
        stepper.draw(fig, batch)
        canvas = FigureCanvasAgg(fig)
        fig.savefig(buffer := io.BytesIO(), format="png", dpi=90)
        # above the legend (whose live copy lists every entry, the static one only those drawn at this batch)
        upper = slice(0, int(0.6 * 540))
        differ = np.any(pixels(stepper.png(batch))[upper] != pixels(buffer.getvalue())[upper], axis=2)
        assert differ.mean() < 0.01, f"batch {batch}: {100 * differ.mean():.1f} % of the pixels differ"
        del canvas
    live = stepper._live[((7.5, 6.0), 90)]
    assert live.frames.drawn == 2 and stepper.png(0) and live.frames.drawn == 2


class FakeNavigator:
    """Plans a fixed route and ends every seed with the outcome its table gives (no sailing)."""

    def __init__(self, outcomes: dict, env):
        self.outcomes, self.env, self.sailed = outcomes, env, []

    def plan(self, grid, start, goal, budget=None, seed=0):
        return np.array([start, goal], float)

    def navigate(self, grid, start, goal, seed=0, route=None):
        from types import SimpleNamespace

        self.sailed.append(seed)
        return SimpleNamespace(outcome=self.outcomes[seed], steps=10, path_length=1000.0, min_clearance_vessel=50.0,
                               trajectory=route, traffic=[])


def test_the_contrast_is_the_first_seed_where_every_navigator_ends_differently():
    from rivernav.env import RiverEnv
    from rivernav.maps import load_map
    from rivernav.teaching.hybrid_contrast import describe_contrast, find_contrast

    env, grid = RiverEnv(), load_map("achao")
    table = {"hybrid": {1: "success", 2: "success", 3: "success", 4: "success"},
             "planner-only": {1: "success", 2: "vessel", 3: "vessel", 4: "vessel"},
             "DQN-only": {1: "success", 2: "vessel", 3: "land", 4: "timeout"}}
    navs = {name: FakeNavigator(outcomes, env) for name, outcomes in table.items()}
    found = find_contrast(navs, grid, [1, 2, 3, 4], env)
    assert found.seed == 3 and found.searched == 3 and found.distinct == 3
    assert navs["hybrid"].sailed == [1, 2, 3]  # it stops at the first that holds
    sentence = describe_contrast(found)
    assert "hybrid reaches the goal" in sentence and "planner-only hits a vessel" in sentence
    assert "DQN-only runs aground" in sentence
    fallback = find_contrast(navs, grid, [1, 2], env)  # none has three outcomes: the most different, first
    assert fallback.seed == 2 and "2 outcomes" in describe_contrast(fallback)
    assert find_contrast(navs, grid, [1, 2, 3, 4], env, tries=2).seed == 2
    with pytest.raises(RivernavError, match="navigators"):
        find_contrast({}, grid, [1], env)


def test_contrast_candidates_rank_seeds_by_how_differently_they_ended():
    from rivernav.teaching.hybrid_contrast import contrast_candidates

    rows = [("dense", "hybrid", 5, "success"), ("dense", "planner-only", 5, "vessel"), ("dense", "DQN-only", 5, "land"),
            ("dense", "hybrid", 2, "success"), ("dense", "planner-only", 2, "success"),
            ("dense", "DQN-only", 2, "success"), ("dense", "hybrid", 9, "success"),
            ("dense", "planner-only", 9, "success"), ("dense", "DQN-only", 9, "land"),
            ("paper", "hybrid", 1, "success"), ("paper", "planner-only", 1, "vessel"), ("paper", "DQN-only", 1, "land")]
    table = pd.DataFrame(rows, columns=["regime", "navigator", "seed", "outcome"])
    assert contrast_candidates(table, "dense") == [5, 9, 2]  # most different first
    table["steps"] = 100
    table.loc[(table.seed == 5) & (table.navigator == "hybrid"), "steps"] = 400
    table = pd.concat([table, table[table.seed == 5].assign(seed=7, steps=50)])
    assert contrast_candidates(table, "dense")[:2] == [7, 5]  # among equals, the cheaper episode first
    with pytest.raises(RivernavError, match="regime"):
        contrast_candidates(table, "sparse")
