"""FlowField: direction along the channel, bank profile, mean speed, still and disconnected water, tides."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav import GridMap, RivernavError, load_map
from rivernav.flow import FlowConfig, FlowField

RES = 10.0


def straight_channel(arm: bool = False, lake: bool = False) -> GridMap:
    """A west-east channel 21 cells wide and 120 long; optionally a dead-end arm north and a separate lake."""
    occ = np.ones((60, 120), dtype=bool)
    occ[30:51, :] = False  # rows 30..50 water: the channel, centre row 40
    if arm:
        occ[2:30, 58:64] = False  # a 6-cell arm going north from the channel, closed at its end
    if lake:
        occ[5:15, 5:25] = False  # water joined to nothing
    start = (2 * RES, (60 - 40 - 0.5) * RES)  # west end, centre row
    goal = (117 * RES, (60 - 40 - 0.5) * RES)
    return GridMap.from_array(occ, RES, name="channel", default_start=start, default_goal=goal)


def centre_of(grid: GridMap, row: int, col: int) -> np.ndarray:
    return grid.cell_to_world([[row, col]])[0]


@pytest.fixture(scope="module")
def bend():
    grid = load_map("river_bend")
    return grid, FlowField.from_map(grid, mean_current=0.5)


def body_cells(grid: GridMap, point) -> np.ndarray:
    labels = grid.components(0.0)
    r, c = grid.world_to_cell([point])[0]
    return labels == labels[r, c]


@pytest.mark.parametrize("mean", [0.3, 1.2])
def test_discharge_weighted_mean_speed_over_the_river_body_is_the_parameter(bend, mean):
    grid, _ = bend
    flow = FlowField.from_map(grid, mean_current=mean)
    speed = np.hypot(flow.u, flow.v)[body_cells(grid, grid.default_start)]
    assert flow.max_speed < FlowConfig().peak_ratio * mean  # no cell capped on this map, so the mean is exact
    assert (speed**2).sum() / speed.sum() == pytest.approx(mean, rel=1e-9)
    assert flow.discharge_mean_speed() == pytest.approx(mean, rel=1e-9)


def test_peaks_are_capped_at_peak_ratio_times_the_mean(bend):
    grid, _ = bend
    flow = FlowField.from_map(grid, mean_current=0.5, config=FlowConfig(peak_ratio=1.2))
    assert flow.max_speed == pytest.approx(0.6)
    uncapped = FlowField.from_map(grid, mean_current=0.5)
    slow = uncapped.speed < 0.6
    np.testing.assert_allclose(flow.speed[slow], uncapped.speed[slow])  # the cap touches only the peaks


def test_current_runs_from_upstream_to_downstream_round_the_bend(bend):
    grid, flow = bend
    # The bend is a quarter ring about the south-west corner from the west edge to the south edge:
    # downstream is clockwise, tangent (y, -x) / r. Check mid-channel cells away from the two ends.
    rows, cols = np.nonzero((grid.distance_field > 60) & ~grid.occupancy)
    pts = grid.cell_to_world(np.column_stack((rows, cols)))
    angle = np.arctan2(pts[:, 1], pts[:, 0])
    pts = pts[(angle > 0.3) & (angle < np.pi / 2 - 0.3)]
    tangent = np.column_stack((pts[:, 1], -pts[:, 0])) / np.hypot(*pts.T)[:, None]
    vel = flow.velocity(pts)
    along = np.einsum("ij,ij->i", vel, tangent)
    assert (along > 0).all()
    assert np.median(along / np.hypot(*vel.T)) > 0.95  # mostly parallel to the banks


def test_speed_is_highest_mid_channel_and_falls_to_zero_at_the_banks():
    grid = straight_channel()
    flow = FlowField.from_map(grid, mean_current=0.5)
    section = flow.u[30:51, 60]  # a cross-section halfway along
    assert (section > 0).all()  # everything flows east
    half = section[:11]
    assert (np.diff(half) > 0).all()  # rising from the north bank to the centre row
    np.testing.assert_allclose(section, section[::-1], rtol=1e-6)  # symmetric about the centre line
    assert section[0] < 0.5 * section[10]  # the bank cell is at most half as fast as mid-channel
    # Between the bank cell's centre and the land, bilinear interpolation fades the speed towards 0.
    bank_y = (60 - 30) * RES - 1e-6  # just inside the northern-most water cell, at the land's edge
    near = flow.velocity([[600.0, bank_y - 0.5 * RES + 1e-3], [600.0, bank_y]])
    assert np.hypot(*near[1]) < np.hypot(*near[0])


def test_straight_channel_flows_straight():
    grid = straight_channel()
    flow = FlowField.from_map(grid, mean_current=0.5)
    mid = (slice(30, 51), slice(40, 80))
    assert np.abs(flow.v[mid]).max() < 1e-3 * np.abs(flow.u[mid]).max()


def test_dead_end_arm_is_nearly_still_and_disconnected_water_is_still():
    grid = straight_channel(arm=True, lake=True)
    flow = FlowField.from_map(grid, mean_current=0.5)
    arm_far = flow.speed[2:12, 58:64]
    channel = flow.speed[35:46, 20:100]
    assert arm_far.max() < 0.01 * channel.mean()
    assert (flow.speed[5:15, 5:25] == 0).all()
    assert (flow.speed[grid.occupancy] == 0).all()


def test_zero_current_and_zero_field_are_still():
    grid = straight_channel()
    for flow in (FlowField.zero(grid), FlowField.from_map(grid, mean_current=0.0)):
        assert flow.max_speed == 0.0
        assert (flow.velocity(grid.sample_free(50, np.random.default_rng(0))) == 0).all()


def test_scaled_reverses_and_multiplies(bend):
    grid, flow = bend
    pts = grid.sample_free(200, np.random.default_rng(1))
    np.testing.assert_allclose(flow.scaled(-1.0).velocity(pts), -flow.velocity(pts))
    assert flow.scaled(2.0).max_speed == pytest.approx(2 * flow.max_speed)
    assert flow.scaled(0.0).max_speed == 0.0


def test_swapping_upstream_and_downstream_reverses_the_direction():
    grid = straight_channel()
    down = FlowField.from_map(grid, 0.5)
    up = FlowField.from_map(grid, 0.5, upstream=grid.default_goal, downstream=grid.default_start)
    mid = (slice(30, 51), slice(40, 80))
    np.testing.assert_allclose(up.u[mid], -down.u[mid], rtol=1e-6, atol=1e-9)


def test_velocity_is_bilinear_between_cell_centres_and_zero_off_water(bend):
    grid, flow = bend
    rng = np.random.default_rng(2)
    rows, cols = np.nonzero(grid.distance_field > 30)
    pick = rng.integers(0, len(rows), 100)
    r, c = rows[pick], cols[pick]
    centres = grid.cell_to_world(np.column_stack((r, c)))
    cell_value = lambda rr, cc: np.column_stack((flow.u[rr, cc], flow.v[rr, cc]))  # noqa: E731
    np.testing.assert_allclose(flow.velocity(centres), cell_value(r, c), atol=1e-12)
    east = grid.cell_to_world(np.column_stack((r, c + 1)))
    halfway = flow.velocity(0.5 * (centres + east))
    expect = 0.5 * (cell_value(r, c) + cell_value(r, c + 1))
    np.testing.assert_allclose(halfway, expect, atol=1e-12)
    land = grid.cell_to_world(np.argwhere(grid.occupancy)[:100])
    outside = np.array([[-1.0, 5.0], [grid.width + 1, 5.0], [5.0, grid.height], [np.nan, 3.0]])
    assert (flow.velocity(np.vstack((land, outside))) == 0).all()


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-100, 2100), y=st.floats(-100, 2100))
def test_velocity_never_exceeds_max_speed(bend, x, y):
    _, flow = bend
    assert np.hypot(*flow.velocity([x, y])[0]) <= flow.max_speed + 1e-12


def test_bad_input_is_refused():
    grid = straight_channel(lake=True)
    with pytest.raises(RivernavError, match="mean_current must be a finite speed"):
        FlowField.from_map(grid, mean_current=-0.1)
    with pytest.raises(RivernavError, match="land"):
        FlowField.from_map(grid, upstream=(5.0, 595.0))
    lake_point = centre_of(grid, 10, 10)
    with pytest.raises(RivernavError, match="same body of water"):
        FlowField.from_map(grid, upstream=lake_point)
    with pytest.raises(RivernavError, match="shape"):
        FlowField(grid, np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(RivernavError, match="finite"):
        FlowField.zero(grid).scaled(np.inf)
    no_defaults = GridMap.from_array(grid.occupancy, RES)
    with pytest.raises(RivernavError, match="default_start"):
        FlowField.from_map(no_defaults)
    with pytest.raises(RivernavError, match="too close"):
        FlowField.from_map(grid, downstream=centre_of(grid, 40, 4))


def test_the_current_has_one_name_and_one_default(bend):
    """`mean_current` everywhere (flow, env, CLI, experiments), one default: rivernav.flow.MEAN_CURRENT."""
    import inspect

    from rivernav.env import WorldConfig
    from rivernav.flow import MEAN_CURRENT
    from rivernav.study.planner_runs import run_planner_comparison

    grid, _ = bend
    assert inspect.signature(FlowField.from_map).parameters["mean_current"].default == MEAN_CURRENT
    assert WorldConfig().mean_current_m_s == MEAN_CURRENT
    assert inspect.signature(run_planner_comparison).parameters["mean_current"].default == MEAN_CURRENT
    assert "mean_speed" not in inspect.signature(FlowField.from_map).parameters  # the former name is gone
    with pytest.raises(RivernavError, match="mean_current must be a finite speed"):
        FlowField.from_map(grid, mean_current="0.5")
