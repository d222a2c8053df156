import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rivernav.colregs import (
    COUNTERPART,
    GIVE_WAY,
    HEAD_ON,
    HEAD_ON_HALF_ANGLE,
    NONE,
    OVERTAKEN,
    OVERTAKING,
    STAND_ON,
    STERN_SECTOR_EDGE,
    assess_track,
    classify,
    classify_pair,
    fairway_offsets,
    nautical_to_env,
    relative_bearing,
    starboard_share,
)
from rivernav.errors import RivernavError

NORTH = float(nautical_to_env(0.0))
DT, SPEED, SAFE = 5.0, 3.0, 50.0


def sail(start, courses_deg, speed=SPEED, dt=DT):
    """A track from a start point and one nautical course per step."""
    heading = nautical_to_env(np.asarray(courses_deg, float))
    steps = speed * dt * np.column_stack((np.cos(heading), np.sin(heading)))
    return np.vstack((start, start + np.cumsum(steps, axis=0)))


def schedule(n, turns):
    """n steps of nautical courses starting at 0 (north); turns = {step: new course}."""
    courses, course = [], 0.0
    for i in range(n):
        course = turns.get(i, course)
        courses.append(course)
    return courses


# ----- classification ----------------------------------------------------------------------------
@pytest.mark.parametrize("target, course, expected", [
    ((0, 1000), 180, HEAD_ON),
    ((700, 700), 270, GIVE_WAY),  # from starboard: we give way (Rule 15)
    ((-700, 700), 90, STAND_ON),  # from port: we stand on
    ((0, 300), 0, OVERTAKING),  # we come up from its stern (Rule 13)
    ((0, -300), 0, OVERTAKEN),
    ((0, -300), 180, NONE),  # stern to stern
])
def test_textbook_geometries(target, course, expected):
    assert classify_pair([0, 0], NORTH, target, nautical_to_env(course)) == expected


def test_head_on_threshold_is_the_named_constant():
    inside, outside = HEAD_ON_HALF_ANGLE - 0.1, HEAD_ON_HALF_ANGLE + 0.1
    assert classify(inside, -inside) == HEAD_ON
    assert classify(outside, 0.0) == GIVE_WAY
    assert classify(0.0, outside) == STAND_ON  # dead ahead, it sees us to starboard: it gives way


def test_overtaking_sector_starts_22_5_deg_abaft_the_beam():
    assert STERN_SECTOR_EDGE == 90 + 22.5
    assert classify(10.0, 112.4) == GIVE_WAY
    assert classify(10.0, 112.6) == OVERTAKING
    assert classify(112.6, 10.0) == OVERTAKEN
    assert classify(-112.6, -112.6) == NONE


def test_vectorised_classification():
    out = classify(np.array([0.0, 45.0, -45.0]), np.array([0.0, -30.0, 150.0]))
    assert list(out) == [HEAD_ON, GIVE_WAY, OVERTAKING]


def test_relative_bearing_is_clockwise_from_the_bow():
    assert relative_bearing([0, 0], NORTH, [100, 0]) == pytest.approx(90.0)  # east: starboard beam
    assert relative_bearing([0, 0], NORTH, [-100, 0]) == pytest.approx(-90.0)
    with pytest.raises(RivernavError, match="last axis"):
        relative_bearing([0, 0, 0], NORTH, [1, 1, 1])


coordinate = st.floats(-2000, 2000, allow_nan=False)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
THRESHOLDS = np.array([0.0, HEAD_ON_HALF_ANGLE, -HEAD_ON_HALF_ANGLE, STERN_SECTOR_EDGE, -STERN_SECTOR_EDGE, 180.0])


def away_from_thresholds(p_own, h_own, p_other, h_other, margin=1e-3):
    beta = relative_bearing(p_own, h_own, p_other)
    alpha = relative_bearing(p_other, h_other, p_own)
    gaps = np.abs(np.concatenate((THRESHOLDS - beta, THRESHOLDS - alpha, THRESHOLDS + 180 - np.abs(beta))))
    return np.hypot(*np.subtract(p_other, p_own)) > 1.0 and gaps.min() > margin


def rotate(p, theta, centre):
    c, s = np.cos(theta), np.sin(theta)
    d = np.subtract(p, centre)
    return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]]) + centre


@settings(max_examples=300, deadline=None)
@given(coordinate, coordinate, angle, coordinate, coordinate, angle, angle, coordinate, coordinate)
def test_rotating_an_encounter_keeps_its_class(x0, y0, h0, x1, y1, h1, theta, cx, cy):
    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    assume(away_from_thresholds(p0, h0, p1, h1))
    centre = np.array([cx, cy])
    before = classify_pair(p0, h0, p1, h1)
    after = classify_pair(rotate(p0, theta, centre), h0 + theta, rotate(p1, theta, centre), h1 + theta)
    assert after == before


@settings(max_examples=300, deadline=None)
@given(coordinate, coordinate, angle, coordinate, coordinate, angle)
def test_mirror_image_swaps_give_way_and_stand_on(x0, y0, h0, x1, y1, h1):
    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    assume(away_from_thresholds(p0, h0, p1, h1))
    before = classify_pair(p0, h0, p1, h1)
    mirror = np.array([-1.0, 1.0])  # x -> -x; a heading theta (CCW from east) becomes pi - theta
    after = classify_pair(p0 * mirror, np.pi - h0, p1 * mirror, np.pi - h1)
    swapped = {GIVE_WAY: STAND_ON, STAND_ON: GIVE_WAY}.get(before, before)
    assert after == swapped


speed = st.floats(0.5, 5.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coordinate, coordinate, angle, angle, speed, speed, st.floats(60.0, 600.0))
def test_on_a_collision_course_the_target_sees_the_counterpart(mx, my, h0, h1, s0, s1, time_to_meet):
    # Both reach the meeting point M after the same time: a collision course (constant bearing).
    meet = np.array([mx, my])
    p0 = meet - s0 * time_to_meet * np.array([np.cos(h0), np.sin(h0)])
    p1 = meet - s1 * time_to_meet * np.array([np.cos(h1), np.sin(h1)])
    assume(away_from_thresholds(p0, h0, p1, h1))
    ours = classify_pair(p0, h0, p1, h1)
    assert ours != NONE  # converging vessels are never stern to stern
    assert classify_pair(p1, h1, p0, h0) == COUNTERPART[ours]


# ----- compliance on recorded tracks ---------------------------------------------------------------
def head_on(turn_to=None, at=26, n=70):
    own = sail(np.zeros(2), schedule(n, {} if turn_to is None else {at: turn_to}))
    target = sail(np.array([0.0, 1200.0]), [180.0] * n)
    return assess_track(own, target[:, None], DT, SAFE)


def only(assessments):
    assert len(assessments) == 1
    return assessments[0]


def test_head_on_starboard_pass_is_compliant():
    a = only(head_on(turn_to=30.0))
    assert a.kind == HEAD_ON
    assert a.passing_side == "port"
    assert a.checks["starboard"] and a.checks["port_to_port"]
    assert a.compliant


def test_head_on_port_turn_is_not_compliant():
    a = only(head_on(turn_to=-30.0))
    assert a.kind == HEAD_ON
    assert a.max_port_deg == pytest.approx(30.0)
    assert not a.checks["starboard"]
    assert not a.checks["port_to_port"]
    assert not a.compliant


def test_head_on_without_action_is_not_compliant():
    a = only(head_on())
    assert a.first_action_step is None
    assert not a.checks["starboard"] and not a.checks["safe_pass"]


def crossing_from_starboard(turns, n=80, target_start=(900.0, 900.0), target_speed=SPEED):
    own = sail(np.zeros(2), schedule(n, turns))
    target = sail(np.array(target_start), [270.0] * n, speed=target_speed)
    return only(assess_track(own, target[:, None], DT, SAFE))


def test_give_way_early_substantial_astern_is_compliant():
    a = crossing_from_starboard({40: 60.0})
    assert a.kind == GIVE_WAY
    assert a.tcpa_at_action >= 60.0 and a.max_starboard_deg == pytest.approx(60.0)
    assert not a.crossed_ahead
    assert a.compliant, a.checks


def test_give_way_that_acts_late_is_not_early():
    a = crossing_from_starboard({52: 60.0})
    assert a.kind == GIVE_WAY
    assert a.checks["acted"] and a.checks["substantial"]
    assert not a.checks["early"]


def test_give_way_small_alteration_is_not_substantial():
    a = crossing_from_starboard({40: 15.0})
    assert a.checks["acted"] and not a.checks["substantial"]


def test_give_way_that_crosses_ahead_breaks_rule_15():
    # A slow target from starboard: holding on (then a port turn), we cross its course ahead of its bow.
    a = crossing_from_starboard({40: -20.0}, target_start=(600.0, 900.0), target_speed=1.5)
    assert a.kind == GIVE_WAY
    assert a.crossed_ahead
    assert not a.checks["not_ahead"]


def test_stand_on_turning_to_port_breaks_rule_17():
    n = 80
    target = sail(np.array([-900.0, 900.0]), [90.0] * n)
    held = only(assess_track(sail(np.zeros(2), schedule(n, {})), target[:, None], DT, SAFE))
    to_port = only(assess_track(sail(np.zeros(2), schedule(n, {45: -45.0})), target[:, None], DT, SAFE))
    to_starboard = only(assess_track(sail(np.zeros(2), schedule(n, {45: 45.0})), target[:, None], DT, SAFE))
    assert held.kind == to_port.kind == to_starboard.kind == STAND_ON
    assert held.checks["no_port_turn"]
    assert not to_port.checks["no_port_turn"]
    assert to_starboard.checks["no_port_turn"]


def test_overtaking_must_act():
    n = 120
    target = sail(np.array([0.0, 300.0]), [0.0] * n, speed=1.5)
    plain = only(assess_track(sail(np.zeros(2), schedule(n, {})), target[:, None], DT, SAFE))
    assert plain.kind == OVERTAKING
    assert not plain.checks["acted"]


def test_no_encounter_without_risk():
    own = sail(np.zeros(2), [0.0] * 60)
    target = sail(np.array([2000.0, 0.0]), [90.0] * 60)  # far off and opening
    assert assess_track(own, target[:, None], DT, SAFE) == []


def test_bad_tracks_are_one_clear_error():
    with pytest.raises(RivernavError, match="same steps"):
        assess_track(np.zeros((5, 2)), np.zeros((4, 1, 2)), DT, SAFE)


# ----- Rule 9: the fairway side ---------------------------------------------------------------------
def test_starboard_side_of_the_fairway_depends_on_direction_of_travel():
    centreline = np.array([[0.0, 0.0], [0.0, 2000.0]])
    east_side_north = np.column_stack((np.full(20, 50.0), np.linspace(100, 1900, 20)))
    assert starboard_share(east_side_north, centreline) == 1.0  # northbound on the east side: starboard
    assert starboard_share(east_side_north[::-1], centreline) == 0.0  # southbound there: port side
    assert fairway_offsets(east_side_north, centreline)[0] == pytest.approx(50.0)


def test_sighting_class_is_read_when_the_target_comes_into_range():
    from rivernav.colregs import sighting_class

    n = 100
    own = sail(np.zeros(2), [0.0] * n)[:n]
    target = sail(np.array([0.0, 1500.0]), [180.0] * n)[:n]
    kind, step = sighting_class(own, np.full(n, NORTH), target, np.full(n, nautical_to_env(180.0)), 500.0)
    assert kind == HEAD_ON
    assert np.hypot(*(target[step] - own[step])) <= 500.0 < np.hypot(*(target[step - 1] - own[step - 1]))
    assert sighting_class(own, np.full(n, NORTH), target + 1e5, np.full(n, NORTH), 500.0) == (NONE, None)


def test_being_overtaken_must_not_turn_toward_the_overtaking_vessel():
    n = 60
    target = sail(np.array([60.0, -400.0]), [0.0] * n, speed=6.0)  # from astern, on our starboard quarter
    to_starboard = only(assess_track(sail(np.zeros(2), schedule(n, {5: 30.0})), target[:, None], DT, SAFE))
    to_port = only(assess_track(sail(np.zeros(2), schedule(n, {5: -30.0})), target[:, None], DT, SAFE))
    assert to_starboard.kind == to_port.kind == OVERTAKEN
    assert not to_starboard.checks["not_toward_overtaker"]
    assert to_port.checks["not_toward_overtaker"]


def test_an_alteration_on_the_first_step_counts_from_the_initial_heading():
    # The target is in range and on a collision course from the first point; own ship turns at once.
    n = 60
    own = sail(np.zeros(2), schedule(n, {0: 45.0}))
    target = sail(np.array([330.0, 330.0]), [270.0] * n)
    told = only(assess_track(own, target[:, None], DT, SAFE, initial_heading=NORTH))
    assert told.start_step == 0 and told.kind == GIVE_WAY
    assert told.max_starboard_deg == pytest.approx(45.0) and told.checks["substantial"]
    untold = assess_track(own, target[:, None], DT, SAFE)  # the first step's course is taken as the one held
    assert all(a.max_starboard_deg == 0.0 for a in untold)


# ----- each threshold and check, at its edge (the audit: a wrong rule fails one of these) ------------
def test_a_collision_risk_starts_under_the_named_dcpa():
    from rivernav.colregs import RISK_DCPA_RADII

    n, risk = 90, RISK_DCPA_RADII * SAFE
    own = sail(np.zeros(2), [0.0] * n)
    for offset, expected in ((risk - 5.0, 1), (risk + 5.0, 0)):  # a reciprocal course passing `offset` m abeam
        target = sail(np.array([offset, 1200.0]), [180.0] * n)
        assert len(assess_track(own, target[:, None], DT, SAFE)) == expected, offset


def test_an_alteration_under_the_named_minimum_is_no_action():
    from rivernav.colregs import ACTION_MIN_DEG

    assert crossing_from_starboard({40: ACTION_MIN_DEG - 5.0}).first_action_step is None
    assert crossing_from_starboard({40: ACTION_MIN_DEG}).first_action_step == 40


def test_substantial_is_the_named_alteration():
    from rivernav.colregs import SUBSTANTIAL_CHANGE_DEG

    assert crossing_from_starboard({40: SUBSTANTIAL_CHANGE_DEG}).checks["substantial"]
    assert not crossing_from_starboard({40: SUBSTANTIAL_CHANGE_DEG - 5.0}).checks["substantial"]


def test_early_is_the_tcpa_at_the_first_alteration_against_the_named_constant():
    from rivernav.colregs import EARLY_TCPA_S

    seen = set()
    for step in range(38, 58, 2):  # the target comes into range at step 37
        a = crossing_from_starboard({step: 60.0})
        assert a.checks["early"] == (a.tcpa_at_action >= EARLY_TCPA_S)
        seen.add(a.checks["early"])
    assert seen == {True, False}  # the edge lies inside the steps tried


def test_head_on_starboard_turn_too_small_to_pass_port_to_port_is_not_compliant():
    # The target a little to starboard; a late 10 deg turn to starboard leaves it on our starboard side.
    n = 70
    own = sail(np.zeros(2), schedule(n, {34: 10.0}))
    target = sail(np.array([30.0, 1200.0]), [180.0] * n)
    a = only(assess_track(own, target[:, None], DT, SAFE))
    assert a.kind == HEAD_ON and a.checks["starboard"]
    assert a.passing_side == "starboard" and not a.checks["port_to_port"] and not a.compliant


def test_being_overtaken_from_the_port_quarter_must_not_turn_to_port():
    n = 60
    target = sail(np.array([-60.0, -400.0]), [0.0] * n, speed=6.0)
    to_port = only(assess_track(sail(np.zeros(2), schedule(n, {5: -30.0})), target[:, None], DT, SAFE))
    to_starboard = only(assess_track(sail(np.zeros(2), schedule(n, {5: 30.0})), target[:, None], DT, SAFE))
    assert to_port.kind == to_starboard.kind == OVERTAKEN
    assert not to_port.checks["not_toward_overtaker"] and to_starboard.checks["not_toward_overtaker"]


def test_a_designed_class_overrides_the_one_read_at_the_start():
    own = sail(np.zeros(2), [0.0] * 70)
    target = sail(np.array([0.0, 1200.0]), [180.0] * 70)
    (a,) = assess_track(own, target[:, None], DT, SAFE, kinds={0: STAND_ON})
    assert a.kind == STAND_ON and set(a.checks) == {"safe_pass", "no_port_turn"}


def test_starboard_share_is_the_share_of_points_right_of_the_direction_of_travel():
    from rivernav.colregs import FAIRWAY_STARBOARD_SHARE

    centreline = np.array([[0.0, 0.0], [0.0, 2000.0]])
    y = np.linspace(100, 1900, 20)
    track = np.column_stack((np.where(np.arange(20) < 17, 40.0, -40.0), y))  # 17 of 20 points on the east side
    assert starboard_share(track, centreline) == pytest.approx(0.85)
    assert (starboard_share(track, centreline) >= FAIRWAY_STARBOARD_SHARE) is True
