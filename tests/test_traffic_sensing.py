"""Sensing noise (rivernav.env.sensing): one noisy sample per step for everything our vessel senses,
seeded by the episode, the true traffic untouched, and sigma 0 exactly as before the noise existed."""

import math

import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv, SensingConfig, TrafficConfig, WaypointFollower
from rivernav.env.observation import nearest_obstacles
from rivernav.env.sensing import STUDY_SIGMAS, Sensing, Sensor, checked_sigma
from rivernav.env.vessel_traffic import FairwayTraffic
from rivernav.errors import RivernavError

# Seeded episodes recorded at commit c3d9095, before sensing had a module of its own: (config, seed) ->
# (steps, outcome, final x, final y, sum of the final traffic positions, sum of every observation, sum of
# every sensed_traffic() position and velocity), WaypointFollower for at most 80 steps on Achao.
RECORDED = {
    ("paper", 0): (79, "vessel", 16998.873879, 2008.948817, 185700.788003, 400.596894, 665000.441444),
    ("paper", 1): (80, "running", 17818.712725, 9260.941672, 278032.815947, 996.737992, 3772471.729415),
    ("fairway", 0): (80, "running", 16984.13801, 2006.146291, 301292.558059, 409.692254, 0.0),
    ("fairway", 1): (80, "running", 17818.712725, 9260.941672, 263413.165279, 862.418141, 5162617.711609),
}
CONFIGS = {"paper": EnvConfig(), "fairway": EnvConfig(traffic=TrafficConfig(model=FairwayTraffic(ferries=2)))}


def fingerprint(cfg, seed, steps=80):
    env = RiverEnv(cfg)
    obs, _ = env.reset(seed=seed)
    follow = WaypointFollower(cfg.world.heading_step_rad)
    obs_sum, sensed_sum = float(obs.astype(float).sum()), 0.0
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(follow(obs))
        positions, velocities = env.sensed_traffic()
        obs_sum += float(obs.astype(float).sum())
        sensed_sum += float(positions.sum() + velocities.sum())
        if terminated or truncated:
            break
    return (env.steps, info["outcome"], *env.position, float(env.traffic.positions.sum()), obs_sum, sensed_sum)


@pytest.mark.parametrize("key", sorted(RECORDED))
def test_sigma_zero_episodes_are_as_recorded_before_the_sensing_module(key):
    got, want = fingerprint(CONFIGS[key[0]], key[1]), RECORDED[key]
    assert got[:2] == want[:2]
    np.testing.assert_allclose(got[2:], want[2:], rtol=0, atol=1e-5)


def test_sigma_zero_senses_the_true_arrays_themselves():
    env = RiverEnv(EnvConfig(traffic=TrafficConfig(model=FairwayTraffic()),
                             sensing=SensingConfig(observation_noise=0.0)))
    env.reset(seed=2)
    positions, velocities = env.sensor.sense(env.traffic.positions, env.traffic.velocities)
    assert positions is env.traffic.positions and velocities is env.traffic.velocities  # nothing drawn or copied
    assert env.sensor.rng is None


def noisy_env(sigma, **model):
    env = RiverEnv(EnvConfig.from_settings(map_name="river_bend", traffic={"observation_noise": sigma, **model}))
    env.reset(seed=4)
    return env


def test_the_observation_and_sensed_traffic_read_one_sample_per_step():
    env = noisy_env(0.3)
    for _ in range(40):
        obs, *_ = env.step(2)
        sensed_p, sensed_v = env.sensed_traffic()
        again_p, again_v = env.sensed_traffic()
        np.testing.assert_array_equal(sensed_p, again_p)  # the same step: the same look
        np.testing.assert_array_equal(sensed_v, again_v)
        nearest = nearest_obstacles(env.position, sensed_p, 3, env.config.sensing.sensor_range_m)
        view = env.decode(obs)
        c, s = math.cos(env.heading), math.sin(env.heading)
        to_body = np.array([[c, -s], [s, c]])
        np.testing.assert_allclose(view.obstacle_positions, (sensed_p[nearest] - env.position) @ to_body, atol=0.01)
        relative = (sensed_v[nearest] - env.ground_velocity) @ to_body
        unclipped = np.hypot(*relative.T) < env.velocity_scale
        np.testing.assert_allclose(view.obstacle_velocities[unclipped], relative[unclipped], atol=0.01)
        if env.outcome != "running":
            break
    assert len(sensed_p)  # the checks above saw traffic


def test_set_path_keeps_this_steps_sample():
    env = noisy_env(0.3)
    obs, *_ = env.step(2)
    before = env.sensed_traffic()
    obs_again = env.set_path(env.route_ahead(500.0, 50.0))
    np.testing.assert_array_equal(env.sensed_traffic()[0], before[0])
    np.testing.assert_array_equal(obs_again[16:28], obs[16:28])  # the obstacle block: the same sensed traffic


def test_same_seed_same_noise_and_the_true_traffic_is_the_same_at_every_sigma():
    runs = {}
    for sigma in (0.0, 0.3, 0.3):
        env = RiverEnv(EnvConfig.from_settings(map_name="river_bend", observation_noise=sigma))
        env.reset(seed=11)
        truth, sensed = [], []
        for action in [2, 1, 3, 2, 2, 0, 4, 2] * 3:  # fixed actions: only the sensing differs
            env.step(action)
            truth.append(env.traffic.positions.copy())
            sensed.append(env.sensor.sense(env.traffic.positions, env.traffic.velocities)[0])
        runs.setdefault(sigma, []).append((np.array(truth), np.array(sensed)))
    (exact_truth, exact_sensed), = runs[0.0]
    (truth_a, sensed_a), (truth_b, sensed_b) = runs[0.3]
    np.testing.assert_array_equal(truth_a, exact_truth)  # noise draws never shift the traffic's own stream
    np.testing.assert_array_equal(sensed_a, sensed_b)  # same seed, same answer
    np.testing.assert_array_equal(exact_sensed, exact_truth)
    assert not np.allclose(sensed_a, truth_a)


def test_noise_is_sigma_of_the_values_scale():
    sensing = Sensing(0.1, position_scale=500.0, velocity_scale=6.0)
    sensor = Sensor(sensing).started(np.random.default_rng(3))
    zeros = np.zeros((20000, 2))
    sensor.sample(len(zeros))
    positions, velocities = sensor.sense(zeros, zeros)
    assert positions.std() == pytest.approx(50.0, rel=0.03)
    assert velocities.std() == pytest.approx(0.6, rel=0.03)
    assert abs(np.corrcoef(positions[:, 0], velocities[:, 0])[0, 1]) < 0.03  # independent draws


def test_the_env_scales_noise_by_its_sensor_range_and_velocity_scale():
    env = noisy_env(0.1)
    assert env.sensor.sensing.position_scale == env.config.sensing.sensor_range_m
    assert env.sensor.sensing.velocity_scale == env.velocity_scale == pytest.approx(2 * env.speed)
    assert env.config.sensing.observation_noise == 0.1


@pytest.mark.parametrize("sigma", [-0.1, math.nan, math.inf, "0.1", True, None])
def test_bad_sigma_is_one_clear_error(sigma):
    with pytest.raises(RivernavError, match="observation_noise must be a finite number >= 0"):
        SensingConfig(observation_noise=sigma)
    with pytest.raises(RivernavError, match="sigma must be a finite number >= 0"):
        checked_sigma(sigma)


def test_a_sample_for_other_traffic_is_refused_not_misapplied():
    env = noisy_env(0.1)
    with pytest.raises(RivernavError, match="sensing sample covers"):
        env.sensor.sense(np.zeros((1, 2)), np.zeros((1, 2)))
    assert STUDY_SIGMAS == (0.0, 0.1, 0.3)


def test_the_drawn_state_shows_the_traffic_where_it_is_sensed():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rivernav.env.render import draw_state

    env = noisy_env(0.3)
    while not len(env.last_parts["seen"]):
        env.step(2)
    fig, ax = plt.subplots()
    draw_state(ax, env)
    rings = [c for c in ax.collections if c.get_label() == "as sensed (noise)"]
    seen = env.last_parts["seen"]
    sensed, _ = env.sensor.sense(env.traffic.positions, env.traffic.velocities)
    np.testing.assert_allclose(rings[0].get_offsets(), sensed[seen])
    plt.close(fig)
