"""The inland addition to the fairway traffic (FairwayTraffic.narrows_width_m): in a narrow reach the upbound
vessel waits for the downbound one. Off by default."""

import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv
from rivernav.env.fairway import narrow_reaches
from rivernav.env.vessel_traffic import DOWNBOUND, UPBOUND, FairwayTraffic, VesselTraffic
from rivernav.errors import RivernavError
from rivernav.maps import GridMap

RES = 10.0


@pytest.fixture(scope="module")
def pinched():
    """A straight channel 3 km west to east, 400 m wide, pinched to 160 m between x = 1400 and 1600 m."""
    land = np.ones((60, 300), dtype=bool)
    land[10:50, :] = False
    land[10:22, 140:160] = True
    land[38:50, 140:160] = True
    return GridMap(land, RES, name="pinched", default_start=(50.0, 300.0), default_goal=(2950.0, 300.0))


def test_narrow_reaches_are_the_runs_below_the_width():
    arc = np.arange(0.0, 1000.0, 100.0)
    width = np.array([400, 400, 150, 150, 400, 400, 120, 400, 400, 400], dtype=float)
    np.testing.assert_array_equal(narrow_reaches(arc, width, 200.0), [[150.0, 350.0], [550.0, 650.0]])
    assert narrow_reaches(arc, width, 0.0).shape == (0, 2)  # off


def test_the_pinch_is_found_and_the_default_finds_none(pinched):
    on = VesselTraffic(pinched, 2, 3.0, FairwayTraffic(narrows_width_m=250.0))
    (top, bottom), = on.narrows
    assert abs(top - 1350.0) < 30.0 and abs(bottom - 1550.0) < 30.0  # x = 1400-1600 m; the centre line starts at x = 50
    assert VesselTraffic(pinched, 2, 3.0, FairwayTraffic()).narrows.shape == (0, 2)


def sail(grid, model, steps=80):
    """An upbound vessel 300 m below the narrows meets a downbound one entering them; arcs per step."""
    traffic = VesselTraffic(grid, 2, 3.0, model)
    top, bottom = VesselTraffic(grid, 2, 3.0, FairwayTraffic(narrows_width_m=250.0)).narrows[0]
    traffic.place_on_fairway([bottom + 300.0, top - 50.0], [UPBOUND, DOWNBOUND], [3.0, 1.5])
    arcs, waiting = [traffic.arc.copy()], [traffic.waiting.copy()]
    for _ in range(steps):
        traffic.step(5.0, np.random.default_rng(0))
        arcs.append(traffic.arc.copy())
        waiting.append(traffic.waiting.copy())
    return np.array(arcs), np.array(waiting), (top, bottom)


def test_an_upbound_vessel_waits_below_the_narrows_until_the_downbound_one_is_through(pinched):
    arcs, waiting, (top, bottom) = sail(pinched, FairwayTraffic(narrows_width_m=250.0))
    up, down = arcs[:, 0], arcs[:, 1]
    inside = lambda s: (s >= top) & (s <= bottom)  # noqa: E731
    assert waiting[:, 0].any() and not waiting[:, 1].any()  # the upbound one waits, the downbound never
    assert not (inside(up) & inside(down)).any()  # never both in the narrows
    assert up[waiting[:, 0]].min() > bottom  # it waits below them
    resumed = np.flatnonzero(waiting[:, 0])[-1] + 1
    assert down[resumed] > bottom  # it went on once the downbound vessel was through
    assert up[-1] < top  # and then went through


def test_without_the_option_both_meet_in_the_narrows(pinched):
    arcs, waiting, (top, bottom) = sail(pinched, FairwayTraffic())
    inside = lambda s: (s >= top) & (s <= bottom)  # noqa: E731
    assert not waiting.any()
    assert (inside(arcs[:, 0]) & inside(arcs[:, 1])).any()


def test_bad_narrows_settings_are_one_clear_error(pinched):
    with pytest.raises(RivernavError, match="narrows_width"):
        FairwayTraffic(narrows_width_m=-1.0)
    with pytest.raises(RivernavError, match="narrows_wait"):
        FairwayTraffic(narrows_wait_m=0.0)
    traffic = VesselTraffic(pinched, 1, 3.0, FairwayTraffic())
    with pytest.raises(RivernavError, match="directions"):
        traffic.place_on_fairway([100.0], [0.5], [3.0])
    with pytest.raises(RivernavError, match="arcs within"):
        traffic.place_on_fairway([1e6], [DOWNBOUND], [3.0])


@pytest.mark.parametrize("map_name", ["river_bend", "achao"])
def test_downbound_is_downstream_on_the_shipped_maps(map_name):
    env = RiverEnv(EnvConfig.from_settings(map_name=map_name, traffic=FairwayTraffic()))
    fairway = env.traffic.fairway
    points, tangents, _ = fairway.frame(fairway.arc[:-1] + 1.0)
    along = np.array([np.dot(env.current_at(x, y), t) for (x, y), t in zip(points, tangents, strict=True)])
    assert DOWNBOUND == 1.0 and (along > 0).mean() > 0.95  # down the centre line (+1) is with the current
