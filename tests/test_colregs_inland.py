import numpy as np
import pytest

from rivernav.colregs.inland import (
    along_direction,
    inland_checks,
    meets_downbound_in_narrows,
    overtakes_in_narrows,
    reach_index,
)
from rivernav.errors import RivernavError

NARROWS = [[1000.0, 1400.0]]  # one narrow reach; arc length grows downstream


def sailing(start, speed, n=60, dt=5.0):
    """Arc length per step of a vessel at `speed` m/s along the fairway (+ downbound, - upbound, 0 waiting)."""
    return start + speed * dt * np.arange(n + 1)


def test_reaches_and_directions():
    assert list(reach_index([900.0, 1000.0, 1200.0, 1500.0], NARROWS)) == [-1, 0, 0, -1]
    assert list(along_direction([0.0, 10.0, 10.0, 5.0])) == [1.0, 1.0, 0.0, -1.0]


def test_upbound_meeting_a_downbound_vessel_in_the_narrows_breaks_the_rule():
    own = sailing(1600.0, -3.0)  # upbound, enters the narrows from below at step ~13
    down = sailing(700.0, 3.0)  # downbound, enters from above at step ~20
    assert meets_downbound_in_narrows(own, down[:, None], NARROWS).tolist() == [True]


def test_upbound_waiting_below_the_narrows_keeps_the_rule():
    down = sailing(700.0, 3.0)  # through the narrows by step 47
    own = np.concatenate((np.full(48, 1500.0), 1500.0 - 15.0 * np.arange(1, 14)))  # waits, then sails up
    assert meets_downbound_in_narrows(own, down[:, None], NARROWS).tolist() == [False]


def test_the_rule_binds_the_upbound_vessel_only():
    own = sailing(700.0, 3.0)  # we are the downbound one
    up = sailing(1600.0, -3.0)
    assert meets_downbound_in_narrows(own, up[:, None], NARROWS).tolist() == [False]


def test_overtaking_inside_the_narrows_breaks_the_rule_and_outside_does_not():
    own = sailing(600.0, 3.0)
    slow_in_narrows = sailing(1000.0, 1.0)  # we pass it at 1200 m, inside the reach
    slow_before = sailing(700.0, 1.0)  # we pass it at 750 m, above the reach
    result = overtakes_in_narrows(own, np.column_stack((slow_in_narrows, slow_before)), NARROWS)
    assert result.tolist() == [True, False]
    checks = inland_checks(own, np.column_stack((slow_in_narrows, slow_before)), NARROWS)
    assert checks == [{"upbound_gives_way": True, "no_overtaking_in_narrows": False},
                      {"upbound_gives_way": True, "no_overtaking_in_narrows": True}]


def test_being_overtaken_is_not_our_breach():
    own = sailing(1050.0, 1.0)
    fast = sailing(900.0, 3.0)
    assert overtakes_in_narrows(own, fast[:, None], NARROWS).tolist() == [False]


def test_bad_tracks_are_one_clear_error():
    with pytest.raises(RivernavError, match="same steps"):
        inland_checks(np.zeros(5), np.zeros((4, 1)), NARROWS)
