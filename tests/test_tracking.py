"""The target tracker (rivernav.env.tracking): smoothing, manoeuvres, track start and loss, and its wiring."""

import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv, SensingConfig, TrafficConfig, WorldConfig
from rivernav.env.sensing import Sensing, Sensor
from rivernav.env.tracking import (
    LOST_AFTER_STEPS,
    MANOEUVRE_STEPS,
    MANOEUVRE_TOLERANCE_DEG,
    TargetTracker,
    TrackingSensor,
    measurement_noise,
    motion_model,
)
from rivernav.errors import RivernavError
from rivernav.scenarios import open_water

DT = 5.0
SETTLED = 16  # steps after track start from which the course error is measured (~ a head-on's time in range)


def wrapped_deg(angle):
    return np.rad2deg((np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi)


def sail(sigma, seeds=30, steps=60, turn_deg=0.0, turn_at=30, speed=3.0):
    """Course errors (deg), tracked and raw, (seeds, steps), of one target sailing north (turning at `turn_at`)."""
    sensing = Sensing(sigma, 500.0, 6.0)
    tracked, raw = np.zeros((seeds, steps)), np.zeros((seeds, steps))
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        tracker = TargetTracker(1, DT, measurement_noise(sensing))
        position = np.zeros(2)
        for k in range(steps):
            course = np.deg2rad(90.0 + (turn_deg if k >= turn_at else 0.0))
            velocity = speed * np.array([np.cos(course), np.sin(course)])
            position = position + (velocity * DT if k else 0.0)
            (p,), (v,) = sensing.apply(position[None], velocity[None], rng)
            tracker.update(p[None], v[None], [True])
            vx, vy = tracker.state[0, 2:]
            tracked[seed, k] = wrapped_deg(np.arctan2(vy, vx) - course)
            raw[seed, k] = wrapped_deg(np.arctan2(v[1], v[0]) - course)
    return tracked, raw


def rms(values):
    return float(np.sqrt(np.mean(np.square(values))))


@pytest.mark.parametrize("sigma, tracked_below, raw_above", [(0.1, 3.0, 9.0), (0.3, 8.0, 30.0)])
def test_a_straight_target_s_tracked_course_is_far_steadier_than_the_raw_one(sigma, tracked_below, raw_above):
    tracked, raw = sail(sigma)
    assert rms(raw) > raw_above  # ~11 degrees at sigma 0.1, ~40 at 0.3
    assert rms(tracked[:, SETTLED:]) < tracked_below
    # and the step-to-step swing of the course a navigator reads is gone
    assert rms(np.diff(tracked[:, SETTLED:], axis=1)) < 0.2 * rms(np.diff(raw, axis=1))


def test_a_40_degree_turn_is_followed_within_the_named_number_of_steps():
    tracked, _ = sail(0.1, seeds=30, steps=80, turn_deg=40.0, turn_at=30)
    mean_error = np.abs(tracked[:, 30:]).mean(axis=0)
    assert mean_error[0] > 30.0  # the turn is news to the tracker
    assert mean_error[MANOEUVRE_STEPS] < MANOEUVRE_TOLERANCE_DEG
    assert mean_error[MANOEUVRE_STEPS:].max() < MANOEUVRE_TOLERANCE_DEG  # and it stays on the new course
    assert mean_error[MANOEUVRE_STEPS // 2] > MANOEUVRE_TOLERANCE_DEG  # the constant is not slack


def test_the_motion_model_is_constant_velocity_with_white_noise_acceleration():
    f, q = motion_model(2.0, 0.5)
    np.testing.assert_allclose(f @ [1.0, 2.0, 3.0, -1.0], [7.0, 0.0, 3.0, -1.0])
    np.testing.assert_allclose(q[[0, 0, 2], [0, 2, 2]], 0.5 * np.array([8 / 3, 2.0, 2.0]))
    np.testing.assert_allclose(measurement_noise(Sensing(0.1, 500.0, 6.0)).diagonal(), [2500, 2500, 0.36, 0.36])
    with pytest.raises(RivernavError, match="dt > 0"):
        motion_model(0.0)


# ----- track start and loss ---------------------------------------------------------------------------------
def tracker_of_two(sigma=0.1):
    return TargetTracker(2, DT, measurement_noise(Sensing(sigma, 500.0, 6.0)))


def test_a_track_starts_from_the_raw_measurement_and_then_smooths():
    t = tracker_of_two()
    z = np.array([[100.0, 50.0], [900.0, 0.0]]), np.array([[1.0, 2.0], [0.0, 0.0]])
    t.update(*z, [True, False])
    np.testing.assert_array_equal(t.state[0], [100.0, 50.0, 1.0, 2.0])  # the first estimate is the raw sample
    assert t.active.tolist() == [True, False] and np.isnan(t.state[1]).all()
    assert t.age[0] == 1 and t.track.tolist() == [0, -1]
    t.update(z[0] + [[30.0, 0.0], [0.0, 0.0]], z[1], [True, True])
    assert 100.0 + DT * 1.0 < t.state[0, 0] < 130.0 + DT  # between the prediction and the new sample
    np.testing.assert_array_equal(t.state[1], [900.0, 0.0, 0.0, 0.0])  # the second vessel starts its track
    assert t.age.tolist() == [2, 1] and t.track.tolist() == [0, 1]


def test_a_track_coasts_through_short_dropouts_and_is_lost_after_the_named_steps():
    t = tracker_of_two()
    p, v = np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([[2.0, 0.0], [0.0, 0.0]])
    t.update(p, v, [True, True])
    for _ in range(LOST_AFTER_STEPS):  # undetected, but still within the allowed drop-out
        t.update(p, v, [False, True])
    assert t.active[0] and t.track[0] == 0
    np.testing.assert_allclose(t.state[0, 0], 2.0 * DT * LOST_AFTER_STEPS)  # coasting at its velocity
    t.update(p, v, [True, True])  # back in range: the same track carries on
    assert t.track[0] == 0 and t.age[0] == LOST_AFTER_STEPS + 2
    for _ in range(LOST_AFTER_STEPS + 1):
        t.update(p, v, [False, True])
    assert not t.active[0] and t.track[0] == -1 and np.isnan(t.state[0]).all()
    t.update(p, v, [True, True])  # re-entry after the loss: a new track
    assert t.track[0] == 2 and t.age[0] == 1


def test_at_sigma_0_every_estimate_is_the_measurement_to_the_last_bit():
    t = tracker_of_two(sigma=0.0)
    rng = np.random.default_rng(4)
    for _ in range(20):  # awkward values: x + (z - x) would round away from z
        z = rng.normal(1e4, 3e3, (2, 2)), rng.normal(0.0, 3.0, (2, 2))
        t.update(*z, [True, True])
        np.testing.assert_array_equal(t.state, np.hstack(z))
        assert t.estimates(*z)[0] is z[0]  # the sensed arrays themselves, as without a tracker


def test_a_nan_measurement_is_one_clear_error_not_a_nan_track():
    t = tracker_of_two()
    with pytest.raises(RivernavError, match=r"vessel\(s\) \[1\].*NaN"):
        t.update([[0.0, 0.0], [np.nan, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [True, True])
    assert not t.active.any()  # nothing was changed
    with pytest.raises(RivernavError, match="follows 2 vessels"):
        t.update([[0.0, 0.0]], [[0.0, 0.0]], [True])
    with pytest.raises(RivernavError, match="tracking must be True or False"):
        SensingConfig(tracking="yes")


# ----- in the env ----------------------------------------------------------------------------------------------
# A slower vessel ahead on a parallel course, 100 m to port (in range throughout), and one far out of range.
AHEAD = {"start": (500.0, 1500.0), "goal": (2800.0, 1500.0), "heading": 0.0,
         "traffic": {"positions": [(800.0, 1600.0), (2900.0, 2900.0)], "velocities": [(1.5, 0.0), (0.0, 0.0)],
                     "redraw": False}}


def open_env(sigma, tracking):
    return RiverEnv(EnvConfig(world=WorldConfig(map_name=open_water(3000.0, 25.0)),
                              traffic=TrafficConfig(n_obstacles=2, obstacle_noise_m=0.0),
                              sensing=SensingConfig(observation_noise=sigma, tracking=tracking)))


def run(env, actions, seed=0, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    out = [(obs, env.sensed_traffic(), env.nearest_obstacles(), env.traffic_positions)]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append((obs, env.sensed_traffic(), env.nearest_obstacles(), env.traffic_positions, reward))
        if terminated or truncated:
            break
    return out


def same(a, b):
    for x, y in zip(a, b, strict=True):
        if isinstance(x, tuple):
            same(x, y)
        else:
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("kind", ["paper", "fairway"])
def test_at_sigma_0_tracking_passes_the_truth_through_bit_identically(kind):
    actions = np.random.default_rng(1).integers(0, 5, 60).tolist()
    options = AHEAD if kind == "paper" else None
    if kind == "paper":
        envs = [open_env(0.0, tracking) for tracking in (False, True)]
    else:
        envs = [RiverEnv(EnvConfig.from_settings(map_name="river_bend", traffic={"kind": "fairway"}, tracking=t))
                for t in (False, True)]
    off, on = (run(env, actions, seed=3, options=options) for env in envs)
    assert len(off) == len(on) > 10
    for a, b in zip(off, on, strict=True):
        same(a, b)
    tracks = envs[1].tracks()
    np.testing.assert_array_equal(tracks.positions, envs[1].sensed_traffic()[0])


def test_the_default_env_has_no_tracker_and_reads_each_sensed_vessel_as_its_own_track():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name=open_water(3000.0, 25.0)),
                             traffic=TrafficConfig(n_obstacles=2)))
    assert type(env.sensor) is Sensor
    env.reset(seed=0, options=AHEAD)
    tracks = env.tracks()
    positions, velocities = env.sensed_traffic()
    np.testing.assert_array_equal(tracks.positions, positions)  # the raw sample, nothing filtered
    np.testing.assert_array_equal(tracks.velocities, velocities)
    assert list(tracks.vessel) == list(tracks.track) and len(tracks.vessel) == len(positions)


def test_every_reading_of_the_env_is_the_tracked_estimate_and_steadier_than_raw():
    actions = [2] * 30  # straight on: the vessel ahead stays in range
    errors = {}
    for tracking in (False, True):
        env = open_env(0.1, tracking)
        assert isinstance(env.sensor, TrackingSensor) == tracking
        env.reset(seed=5, options=AHEAD)
        courses = []
        for a in actions:
            obs = env.step(a)[0]
            positions, velocities = env.sensed_traffic()
            assert len(positions) == 1  # the vessel ahead; the other is out of range
            courses.append(wrapped_deg(np.arctan2(velocities[0, 1], velocities[0, 0])))
            if tracking:
                tracks = env.tracks()
                np.testing.assert_array_equal(tracks.positions, positions)
                np.testing.assert_array_equal(tracks.velocities, velocities)
                assert tracks.vessel.tolist() == [0] and tracks.track.tolist() == [0]
                np.testing.assert_allclose(tracks.speed, np.hypot(*velocities.T))
                np.testing.assert_allclose(wrapped_deg(tracks.course), courses[-1])
                assert env.nearest_obstacles().tolist() == [0]
                c, s = np.cos(env.heading), np.sin(env.heading)  # the observation reads the same estimate
                relative = (velocities[0] - env.ground_velocity) @ np.array([[c, -s], [s, c]])
                np.testing.assert_allclose(env.decode(obs).obstacle_velocities[0], relative, atol=1e-5)
        if tracking:
            assert env.tracks().age.tolist() == [len(actions) + 1]  # started at reset, one step each since
        errors[tracking] = rms(courses[8:])
    assert errors[True] < 0.4 * errors[False]


def test_the_same_seed_gives_the_same_tracks_and_tracking_never_moves_the_traffic():
    actions = np.random.default_rng(2).integers(0, 5, 40).tolist()
    a, b = (run(open_env(0.3, True), actions, seed=9, options=AHEAD) for _ in range(2))
    for x, y in zip(a, b, strict=True):
        same(x, y)
    off = run(open_env(0.3, False), actions, seed=9, options=AHEAD)
    np.testing.assert_array_equal(off[-1][3], a[-1][3])  # the true traffic, whatever own ship senses
    assert not np.array_equal(off[-1][1][1], a[-1][1][1])  # while what it senses differs
