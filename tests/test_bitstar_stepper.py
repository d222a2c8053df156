"""Notebook 03's stepper, headless: recording a run batch by batch, and the widget callback's drawing."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rivernav import RivernavError, load_map
from rivernav.energy import EnergyCost
from rivernav.flow import FlowField
from rivernav.planning import BITStar, PlanningProblem
from rivernav.teaching.bitstar_stepper import BatchStepper, informed_area, lower_bound_per_metre


@pytest.fixture(scope="module")
def bend():
    grid = load_map("river_bend")
    return PlanningProblem(grid, grid.default_start, grid.default_goal)


@pytest.fixture(scope="module")
def stepper(bend):
    return BatchStepper.record(bend, batches=5, seed=0, batch_size=100)


def test_records_every_batch_with_its_best_path(stepper, bend):
    assert len(stepper) == 5 and len(stepper.best_paths) == 5
    costs = [s.c_best for s in stepper.snapshots]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    for snap, path in zip(stepper.snapshots, stepper.best_paths):
        assert bend.cost.path_cost(path) == pytest.approx(snap.c_best, rel=1e-12)
    # each batch samples below the cost the previous one ended with
    assert [s.c_best_at_start for s in stepper.snapshots[1:]] == costs[:-1]


def test_the_informed_set_shrinks_as_the_best_cost_falls(stepper):
    fractions = [stepper.informed_fraction(i) for i in range(len(stepper))]
    assert fractions[0] == 1.0  # no solution yet: all the water
    assert all(b <= a for a, b in zip(fractions, fractions[1:]))
    assert fractions[-1] < 0.8 * fractions[1]
    assert stepper.shrink_batch() == 1


def test_every_new_sample_lies_in_the_informed_set_it_was_drawn_from(stepper, bend):
    for snap in stepper.snapshots[1:]:
        pts = snap.new_samples
        n = len(pts)
        focal = (bend.cost.lower_bound(np.repeat([bend.start], n, 0), pts)
                 + bend.cost.lower_bound(pts, np.repeat([bend.goal], n, 0)))
        assert (focal < snap.c_best_at_start).all()


def test_draw_shows_each_batch_and_another_batch_draws_something_else(stepper):
    fig = plt.figure()
    first = stepper.draw(fig, 0)
    assert not first["ellipse"] and first["new"] == 100 and first["queued"] > 0
    title_first = fig.axes[0].get_title()
    last = stepper.draw(fig, len(stepper) - 1)
    assert last["ellipse"] and last["tree"] > first["tree"] and last["path"] >= 2
    assert len(fig.axes) == 1 and fig.axes[0].get_title() != title_first
    labels = {t.get_text() for t in fig.axes[0].get_legend().get_texts()}
    assert {"tree", "informed set sampled", "best path", "previous batch's informed set"} <= labels
    plt.close(fig)
    with pytest.raises(RivernavError, match="batch must be"):
        stepper.draw(plt.figure(), len(stepper))
    plt.close("all")


def test_the_widget_shows_each_batch_on_a_slider_move(stepper):
    from rivernav.teaching.live_frames import shown_frame

    slider, box = stepper.widget()
    first = shown_frame(box)
    assert first[:8] == b"\x89PNG\r\n\x1a\n" and first == stepper.png(0)
    slider.value = 2
    assert shown_frame(box) == stepper.png(2) != first
    slider.value = 0
    assert shown_frame(box) == first  # the same batch, the same picture


def test_works_with_the_fast_planner_and_an_energy_cost():
    grid = load_map("river_bend")
    cost = EnergyCost(FlowField.from_map(grid, mean_current=1.0))
    problem = PlanningProblem(grid, grid.default_start, grid.default_goal, cost=cost, clearance=20.0)  # downstream
    stepper = BatchStepper.record(problem, batches=3, batch_size=100, planner_class=BITStar)
    assert stepper.planner == "BIT*" and stepper.per_metre == pytest.approx(cost.lower_bound_per_metre)
    assert stepper.informed_fraction(2) < 1.0
    fig = plt.figure()
    assert stepper.draw(fig, 2)["ellipse"]
    plt.close(fig)


def test_informed_area_is_pi_a_b():
    assert lower_bound_per_metre(PlanningProblem(load_map("river_bend"), (50.0, 1200.0), (60.0, 1200.0)).cost) == 1.0
    # foci 8 m apart, focal sum 10 m: a = 5, b = 3
    assert informed_area((0.0, 0.0), (8.0, 0.0), 10.0, 1.0) == pytest.approx(np.pi * 15.0)
    assert informed_area((0.0, 0.0), (8.0, 0.0), 20.0, 2.0) == pytest.approx(np.pi * 15.0)
    assert informed_area((0.0, 0.0), (8.0, 0.0), np.inf, 1.0) == np.inf
