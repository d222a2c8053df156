"""RiverEnv: the Gymnasium contract, the 36-dim state, collisions, goal, traffic and determinism.

Everything runs on the small `river_bend` map (2 km square, 10 m cells): a quarter-circle river
900-1500 m from the south-west corner, so geometry can be worked out by hand.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav.env import (
    ENV_ID,
    LAND,
    N_ACTIONS,
    OBS_DIM,
    OUTCOMES,
    RUNNING,
    SLICES,
    SUCCESS,
    TENTACLE_OFFSETS,
    TIMEOUT,
    VESSEL,
    EnvConfig,
    EpisodeConfig,
    RandomPolicy,
    RewardConfig,
    RiverEnv,
    TrafficConfig,
    WaypointFollower,
    WorldConfig,
    run_episode,
)
from rivernav.env.collision import tracks_clear
from rivernav.env.guidance import PathGuide
from rivernav.env.physics import PointCurrent
from rivernav.env.traffic import Traffic
from rivernav.errors import RivernavError
from rivernav.flow import flow_for
from rivernav.maps import GridMap, load_map

SMALL = EnvConfig(world=WorldConfig(map_name="river_bend"))
STILL = EnvConfig(world=WorldConfig(map_name="river_bend", mean_current_m_s=0.0), traffic=TrafficConfig(n_obstacles=0))
# A 200 m leg due north in mid-channel (radius 1300-1390 m); land lies 214 m east of its start.
LEG = np.array([(1200.0, 500.0), (1200.0, 700.0)])

ENV = RiverEnv(SMALL)  # shared: hypothesis runs many examples on one env


def rollout(env, seed, actions, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    out = [(obs, 0.0, False, False)]
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append((obs, r, term, trunc))
        if term or trunc:
            break
    return out


def test_check_env_passes():
    check_env(RiverEnv(SMALL), skip_render_check=True)
    # Through the registry (a spec), so the checker also exercises render_mode="rgb_array".
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(ENV_ID, config=SMALL, render_mode="rgb_array").unwrapped)


def test_registered_with_time_limit():
    env = gym.make(ENV_ID, config=SMALL)
    assert env.spec.max_episode_steps == EpisodeConfig.max_episode_steps
    obs, info = env.reset(seed=3)
    assert obs.shape == (OBS_DIM,) and obs.dtype == np.float32
    assert set(info) >= {"is_success", "collision", "energy_used", "distance_to_goal", "path_deviation"}


@settings(max_examples=15, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**16), actions=st.lists(st.integers(0, 4), min_size=1, max_size=80))
def test_observations_float32_in_bounds(seed, actions):
    for obs, reward, _, _ in rollout(ENV, seed, actions):
        assert obs.dtype == np.float32 and obs.shape == (OBS_DIM,)
        assert ENV.observation_space.contains(obs)
        assert np.isfinite(reward)


def test_same_seed_same_episode_different_seed_different():
    actions = np.random.default_rng(0).integers(0, 5, 120).tolist()
    a = rollout(RiverEnv(SMALL), 11, actions)
    b = rollout(RiverEnv(SMALL), 11, actions)
    assert len(a) == len(b)
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        assert (ra, ta, ua) == (rb, tb, ub)
    c = rollout(RiverEnv(SMALL), 12, actions)
    assert not np.array_equal(a[0][0], c[0][0])


def test_reset_twice_on_one_env_repeats_traffic():
    env = RiverEnv(SMALL)
    env.reset(seed=5)
    first = env.traffic.positions.copy(), env.start.copy(), env.goal.copy()
    env.reset(seed=6)
    env.reset(seed=5)
    for x, y in zip(first, (env.traffic.positions, env.start, env.goal), strict=True):
        np.testing.assert_array_equal(x, y)


def test_drawn_route_is_on_connected_water_and_traffic_keeps_away_from_start():
    env = RiverEnv(SMALL)
    for seed in range(5):
        env.reset(seed=seed)
        cfg = env.config
        assert env.grid.connected(env.start[None], env.goal[None], cfg.episode.clearance_m)[0]
        assert np.hypot(*(env.goal - env.start)) >= min(cfg.episode.route_distance_m[0], 0.3 * math.hypot(2000, 2000))
        assert env.grid.segments_free(env.guide.points[:-1], env.guide.points[1:], 0.0).all()
        assert len(env.traffic.positions) == cfg.traffic.n_obstacles
        assert (np.hypot(*(env.traffic.positions - env.start).T) >= cfg.traffic.spawn_min_distance_m).all()


def test_land_collision_terminates_with_penalty():
    env = RiverEnv(STILL)
    env.reset(seed=0, options={"path": LEG, "heading": 0.0})  # heading east, toward the outer bank
    for _ in range(30):
        _, reward, term, trunc, info = env.step(2)
        if term or trunc:
            break
    assert term and info["collision"] == "land" and not info["is_success"]
    assert reward <= RewardConfig().land_collision + 5
    # The bank is where the river's outer radius (1500 m) crosses y = 500 m.
    assert env.position[0] >= math.sqrt(1500**2 - 500**2) - 10


def test_vessel_collision_terminates_with_penalty():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", mean_current_m_s=0.0),
                             traffic=TrafficConfig(n_obstacles=1, obstacle_noise_m=0.0)))
    env.reset(seed=0, options={"path": LEG})
    env.traffic.positions = np.array([[1200.0, 600.0]])
    env.traffic.velocities = np.zeros((1, 2))
    env.traffic.speed = 0.0
    steps = 0
    while True:
        _, reward, term, trunc, info = env.step(2)
        steps += 1
        if term or trunc:
            break
    assert term and info["collision"] == "vessel"
    # Sailing north at 15 m/step, the vessel first comes within 50 m of (1200, 600) at y >= 550.
    assert steps == math.ceil(50 / 15) and reward <= RewardConfig().vessel_collision + 5


def test_goal_gives_success_and_goal_reward():
    env = RiverEnv(STILL)
    _, info = env.reset(seed=0, options={"path": LEG})
    assert info["distance_to_goal"] == pytest.approx(200.0)
    total = 0.0
    for _ in range(30):
        _, reward, term, trunc, info = env.step(2)
        total += reward
        if term or trunc:
            break
    assert term and info["is_success"] and info["collision"] is None
    assert info["distance_to_goal"] <= env.config.episode.goal_radius_m
    rw = RewardConfig()
    # Straight along the path: progress * metres gained + steps * step cost + the goal reward.
    expected = rw.progress * env.progress + env.steps * rw.step_cost + rw.goal
    assert total == pytest.approx(expected, abs=1e-6)


def test_energy_is_power_times_time():
    env = RiverEnv(STILL)
    env.reset(seed=0, options={"path": LEG})
    for _ in range(5):
        _, _, _, _, info = env.step(2)
    assert info["energy_used"] == pytest.approx(5 * env.config.world.step_s * float(env.vessel.power(env.speed)))


def test_current_drifts_the_vessel():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0)))
    env.reset(seed=0, options={"path": LEG})
    before = env.position.copy()
    env.step(2)
    expected = before + env.config.world.step_s * (env.speed * np.array([0.0,
                                                                         1.0]) + env.flow.velocity(before[None])[0])
    np.testing.assert_allclose(env.position, expected, atol=1e-9)
    assert np.hypot(*(env.position - before - env.config.world.step_s * env.speed * np.array([0.0, 1.0]))) > 1.0


def test_actions_turn_by_the_heading_step():
    env = RiverEnv(STILL)
    for action in range(5):
        env.reset(seed=0, options={"path": LEG})
        before = env.heading
        env.step(action)
        turn = (env.heading - before + math.pi) % (2 * math.pi) - math.pi
        assert turn == pytest.approx((action - 2) * env.config.world.heading_step_rad)


def test_tentacles_match_marched_rays_in_the_documented_order():
    env = RiverEnv(STILL)
    heading = 0.3
    obs, _ = env.reset(seed=0, options={"path": LEG, "heading": heading})
    rays = obs[SLICES["tentacles"]]
    r = env.config.sensing.sensor_range_m
    # Front, front-45 (front-right), right, ..., front+45: counter-clockwise offsets from the bow.
    np.testing.assert_allclose(np.rad2deg(TENTACLE_OFFSETS), [0, -45, -90, -135, 180, 135, 90, 45])
    for k, offset in enumerate(TENTACLE_OFFSETS):
        d = np.arange(0.0, r, 0.25)
        pts = env.position + d[:, None] * np.array([math.cos(heading + offset), math.sin(heading + offset)])
        blocked = ~env.grid.is_free(pts)
        marched = d[np.argmax(blocked)] if blocked.any() else r
        assert (rays[k] + 1) * r / 2 == pytest.approx(marched, abs=0.5), k
    # East of the start the bank is ~214 m away; west, the inner bank is ~(1200 - sqrt(900^2 - 500^2)) m.
    env.reset(seed=0, options={"path": LEG, "heading": 0.0})
    tent = (env.last_parts["rays"])
    assert tent[0] == pytest.approx(math.sqrt(1500**2 - 500**2) - 1200, abs=10)
    assert tent[4] == pytest.approx(1200 - math.sqrt(900**2 - 500**2), abs=10)


def test_waypoints_are_in_the_body_frame_and_padded_with_zeros():
    env = RiverEnv(STILL)
    obs, _ = env.reset(seed=0, options={"path": LEG, "heading": math.pi / 2})  # bow north, path north
    wp = obs[SLICES["waypoints"]].reshape(5, 2)
    # Waypoints 100 m and 200 m (the goal) dead ahead, scaled by the 500 m sensor range; then zeros.
    np.testing.assert_allclose(wp[:2], [[0.2, 0.0], [0.4, 0.0]], atol=1e-6)
    np.testing.assert_array_equal(wp[2:], 0.0)
    obs, _ = env.reset(seed=0, options={"path": LEG, "heading": 0.0})  # bow east: the path is to port
    np.testing.assert_allclose(obs[SLICES["waypoints"]][:2], [0.0, 0.2], atol=1e-6)
    goal = obs[SLICES["goal"]]
    np.testing.assert_allclose(goal[:2], [0.0, 0.4], atol=1e-6)
    assert goal[2] == pytest.approx(200 / math.hypot(2000, 2000), rel=1e-5)


def test_obstacles_observed_nearest_first_relative_to_the_bow():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", mean_current_m_s=0.0),
                             traffic=TrafficConfig(n_obstacles=4)))
    env.reset(seed=0, options={"path": LEG, "heading": math.pi / 2})
    env.traffic.positions = np.array([[1200.0, 900.0], [1300.0, 500.0], [1200.0, 1200.0], [1100.0, 500.0]])
    env.traffic.velocities = np.array([[0.0, -1.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    obs, _ = env._observe()
    obst = obs[SLICES["obstacles"]].reshape(3, 4)
    v = 2 * env.speed
    # Nearest: 100 m to starboard (right, so left = -100), then 100 m to port, then 400 m ahead.
    np.testing.assert_allclose(obst[0], [0.0, -0.2, -env.speed / v, 0.0], atol=1e-6)
    np.testing.assert_allclose(obst[1], [0.0, 0.2, -env.speed / v, -1.0 / v], atol=1e-6)
    np.testing.assert_allclose(obst[2], [0.8, 0.0, (-1.0 - env.speed) / v, 0.0], atol=1e-6)


def test_unseen_obstacles_are_zeros():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", mean_current_m_s=0.0),
                             traffic=TrafficConfig(n_obstacles=2)))
    env.reset(seed=0, options={"path": LEG})
    env.traffic.positions = np.array([[50.0, 1200.0], [600.0, 1200.0]])  # both > 500 m away
    obs, _ = env._observe()
    np.testing.assert_array_equal(obs[SLICES["obstacles"]], 0.0)


def test_traffic_stays_on_water_and_moves():
    grid = load_map("river_bend")
    traffic = Traffic(grid, n=40, speed=0.9, noise_std=20.0, redraw_s=30.0)
    rng = np.random.default_rng(1)
    traffic.spawn(rng, lambda p: np.zeros(len(p)), 800.0, np.array([50.0, 1200.0]), 100.0)
    start = traffic.positions.copy()
    for _ in range(300):
        traffic.step(5.0, rng)
        assert grid.is_free(traffic.positions).all()
    assert np.median(np.hypot(*(traffic.positions - start).T)) > 50.0
    np.testing.assert_allclose(np.hypot(*traffic.velocities.T), 0.9)


def test_traffic_redraws_directions_on_schedule():
    grid = load_map("river_bend")
    traffic = Traffic(grid, n=20, speed=0.9, noise_std=0.0, redraw_s=30.0)
    rng = np.random.default_rng(2)
    traffic.spawn(rng, lambda p: np.zeros(len(p)), 800.0, np.array([50.0, 1200.0]), 0.0)
    for step in range(1, 13):
        pos, vel = traffic.positions.copy(), traffic.velocities.copy()
        traffic.step(5.0, rng)
        turned = np.any(vel != traffic.velocities, axis=1)
        if step % 6 == 0:  # every 30 s all directions are re-drawn
            assert turned.all()
        else:  # between re-draws only an obstacle whose move was refused (it stayed put) turns
            stayed = np.all(pos == traffic.positions, axis=1)
            assert not (turned & ~stayed).any()
            np.testing.assert_allclose(traffic.positions[~stayed], pos[~stayed] + 5.0 * vel[~stayed])


def test_safe_navigation_bonus_decays_by_gamma_after_an_encounter():
    env = RiverEnv(STILL)
    env.reset(seed=0, options={"path": LEG})
    rw, caution = env.rewards, env.config.reward.caution_radius_m
    gaps = [1000, caution - 1, caution - 1, 1000, 1000, 1000, caution - 1, 1000]
    got = [env._safe_term(g) for g in gaps]
    b, g = rw.safe_bonus, rw.gamma
    np.testing.assert_allclose(got, [0, 0, 0, b, b * g, b * g * g, 0, b])


def test_progress_projection_cannot_jump_along_the_path():
    # A hairpin: out 1000 m east, back 1000 m west 40 m to the north; the far leg is close by.
    path = np.array([(0.0, 0.0), (1000.0, 0.0), (1000.0, 40.0), (0.0, 40.0)])
    guide = PathGuide(path, 100.0, window=50.0)
    s, dist = guide.project(np.array([100.0, 30.0]), 100.0)
    assert s == pytest.approx(100.0, abs=1e-9) and dist == pytest.approx(30.0)
    assert guide.project(np.array([100.0, 30.0]), 1950.0)[0] == pytest.approx(1940.0)
    np.testing.assert_allclose(guide.waypoint_arc[-1], guide.length)


def test_point_current_equals_flow_velocity():
    grid = load_map("river_bend")
    flow = flow_for(grid, 0.5)
    current = PointCurrent(flow)
    pts = np.random.default_rng(0).uniform(-30, 2030, (3000, 2))
    got = np.array([current(x, y) for x, y in pts])
    np.testing.assert_allclose(got, flow.velocity(pts), atol=1e-12)


def test_tracks_clear_equals_exact_segment_test():
    grid = load_map("river_bend")
    rng = np.random.default_rng(0)
    a = grid.sample_free(4000, rng)
    b = a + rng.normal(0, 30, a.shape)
    for clearance in (0.0, 25.0):
        np.testing.assert_array_equal(tracks_clear(grid, a, b, clearance), grid.segments_free(a, b, clearance))


def test_waypoint_follower_beats_random_without_traffic():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0)))
    follower = WaypointFollower(env.config.world.heading_step_rad)
    outcomes = [run_episode(env, follower, seed)["outcome"] for seed in range(4)]
    assert outcomes.count("success") >= 3


def test_bad_input_raises_clear_errors():
    env = RiverEnv(STILL)
    with pytest.raises(RivernavError, match="reset"):
        RiverEnv(STILL).step(0)
    env.reset(seed=0, options={"path": LEG})
    with pytest.raises(RivernavError, match="action"):
        env.step(7)
    with pytest.raises(RivernavError, match="on land"):
        env.reset(seed=0, options={"start": (10.0, 10.0), "goal": (1200.0, 700.0)})
    with pytest.raises(RivernavError, match="both"):
        env.reset(seed=0, options={"start": (1200.0, 500.0)})
    with pytest.raises(RivernavError, match="render_mode"):
        RiverEnv(STILL, render_mode="human")
    with pytest.raises(RivernavError, match="safe_radius"):
        EnvConfig(reward=RewardConfig(caution_radius_m=10.0))


def test_render_draws_an_image():
    env = RiverEnv(SMALL, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10  # not a blank canvas


def test_episode_truncates_after_the_time_limit():
    env = RiverEnv(STILL)
    env.reset(seed=0, options={"path": LEG})
    limit = math.ceil(env.config.episode.time_limit_factor * 200.0 / (env.speed * env.config.world.step_s)) + 20
    assert env.step_limit == limit
    truncated_at = None
    for step in range(1, limit + 1):  # +30 deg a step: a ~60 m circle that never reaches the goal
        _, _, term, trunc, info = env.step(4)
        assert not term
        if trunc:
            truncated_at = step
            break
    assert truncated_at == limit and not info["is_success"] and info["collision"] is None


def test_reset_option_map_switches_the_world():
    lake = np.ones((80, 80), dtype=bool)
    lake[5:75, 5:75] = False  # 700 m of open water inside a ring of land, 10 m cells
    env = RiverEnv(SMALL)
    obs, info = env.reset(seed=0, options={"map": GridMap.from_array(lake, 10.0, name="lake"),
                                           "start": (150.0, 400.0), "goal": (650.0, 400.0)})
    assert env.grid.name == "lake" and env.flow.max_speed == 0.0  # no upstream/downstream: still water
    assert info["distance_to_goal"] == pytest.approx(500.0)
    assert env.grid.is_free(env.traffic.positions).all()
    follower = WaypointFollower(env.config.world.heading_step_rad)
    env.traffic.positions[:] = (100.0, 100.0)  # out of the way
    env.traffic.velocities[:] = 0.0
    for _ in range(60):
        obs, _, term, trunc, info = env.step(follower(obs))
        if term or trunc:
            break
    assert info["is_success"]


# ----- the episode contract: outcomes, policies, run_episode, named views -----------------------
def test_info_names_every_ending_in_the_kit_vocabulary():
    env = RiverEnv(STILL)
    _, info = env.reset(seed=0, options={"path": LEG})
    assert info["outcome"] == RUNNING
    for action, expected in ((2, SUCCESS), (4, TIMEOUT)):  # straight to the goal; circling until the limit
        env.reset(seed=0, options={"path": LEG})
        done = False
        while not done:
            _, _, term, trunc, info = env.step(action)
            done = term or trunc
        assert info["outcome"] == expected and info["is_success"] == (expected == SUCCESS)
    env.reset(seed=0, options={"path": LEG, "heading": 0.0})  # east, into the outer bank
    for _ in range(30):
        _, _, term, trunc, info = env.step(2)
        if term or trunc:
            break
    assert info["outcome"] == LAND == info["collision"] and set(OUTCOMES) == {SUCCESS, LAND, VESSEL, TIMEOUT}


def test_run_episode_reports_energy_in_joules_and_the_track():
    env = RiverEnv(STILL)
    episode = run_episode(env, lambda obs: 2, seed=0, options={"path": LEG})
    assert episode["outcome"] == SUCCESS and episode["success"]
    assert episode["energy_used"] == pytest.approx(episode["steps"] * env.energy_per_step)  # J, not MJ
    assert episode["track"].shape == (episode["steps"] + 1, 2)
    np.testing.assert_allclose(episode["track"][-1], env.position)
    cut = run_episode(env, lambda obs: 2, seed=0, options={"path": LEG}, max_steps=3)
    assert cut["outcome"] == RUNNING and cut["steps"] == 3 and not cut["success"]


def test_a_wrapper_time_limit_counts_as_timeout():
    env = gym.make(ENV_ID, config=STILL, max_episode_steps=3)
    episode = run_episode(env, lambda obs: 4, seed=0, options={"path": LEG})
    assert episode["outcome"] == TIMEOUT and episode["steps"] == 3


def test_one_random_policy_and_the_agent_are_policies():
    from rivernav.dqn import DQNAgent

    obs = np.zeros(OBS_DIM, np.float32)
    by_seed, by_generator = RandomPolicy(seed=3), RandomPolicy(N_ACTIONS, np.random.default_rng(3))
    draws = [by_seed(obs) for _ in range(20)]
    assert draws == [by_generator(obs) for _ in range(20)] and set(draws) <= set(range(N_ACTIONS))
    agent = DQNAgent(OBS_DIM, N_ACTIONS, seed=0)
    agent.epsilon = 1.0  # act() explores; calling the agent is its greedy action
    assert agent(obs) == agent.act(obs, greedy=True) == int(np.argmax(agent.q_values(obs)))
    assert isinstance(agent(obs), int) and isinstance(WaypointFollower(0.26)(obs), int)


def test_decode_reads_rays_and_obstacles_back_in_metres():
    env = RiverEnv(STILL)
    env.reset(seed=0, options={"path": LEG, "heading": math.pi / 2,
                               "traffic": {"positions": [(1200.0, 750.0)], "velocities": [(0.0, -1.0)]}})
    obs, *_ = env.step(2)
    view = env.decode(obs)
    np.testing.assert_allclose(view.rays, env.last_parts["rays"], atol=0.05)  # float32 rounding of 2 d / range - 1
    ahead = env.traffic.positions[0] - env.position  # north = the bow: (forward, left) = (dy, -dx)
    np.testing.assert_allclose(view.obstacle_positions, [[ahead[1], -ahead[0]]], atol=0.05)
    closing = env.traffic.velocities[0] - env.ground_velocity
    np.testing.assert_allclose(view.obstacle_velocities, [[closing[1], -closing[0]]], atol=1e-3)
    assert view.heading == pytest.approx(math.pi / 2, abs=1e-6) and len(view.waypoints) >= 1


@pytest.mark.parametrize("options, phrase", [
    ({"heading": math.nan}, r"options\['heading'\] must be a finite angle"),
    ({"heading": math.inf}, r"options\['heading'\] must be a finite angle"),
    ({"heading": "north"}, r"options\['heading'\] must be a finite angle"),
    ({"path": [(1200.0, 500.0), (math.nan, 700.0)]}, r"options\['path'\] holds NaN"),
    ({"traffic": {"positions": [(1200.0, 800.0)]}}, r"'velocities'"),
    ({"traffic": {"positions": [(1200.0, 800.0)], "velocities": [(math.inf, 0.0)]}}, r"velocities'\] must be finite"),
    ({"start": (1200.0, 500.0), "goal": (1200.0, 500.0)}, r"0 m apart, within the goal radius"),
    ({"headng": 0.0}, r"unknown reset option"),
])
def test_bad_reset_options_raise_one_clear_error_and_change_nothing(options, phrase):
    env, untouched = RiverEnv(STILL), RiverEnv(STILL)
    for e in (env, untouched):
        e.reset(seed=0, options={"path": LEG})
        e.step(3)
    with pytest.raises(RivernavError, match=phrase):
        env.reset(seed=1, options={"path": LEG, **options} if "start" not in options else options)
    np.testing.assert_array_equal(env.step(1)[0], untouched.step(1)[0])  # the same episode goes on


def test_a_failed_reset_on_another_map_keeps_the_old_map_and_episode():
    lake = np.ones((80, 80), dtype=bool)
    lake[5:75, 5:75] = False
    env, untouched = RiverEnv(STILL), RiverEnv(STILL)
    for e in (env, untouched):
        e.reset(seed=0, options={"path": LEG})
    with pytest.raises(RivernavError, match="start .* on land"):
        env.reset(seed=0, options={"map": GridMap.from_array(lake, 10.0, name="lake"), "start": (10.0, 10.0),
                                   "goal": (400.0, 400.0)})
    assert env.grid.name == "river_bend" and env.traffic.grid is env.grid
    np.testing.assert_array_equal(env.step(2)[0], untouched.step(2)[0])


@pytest.mark.parametrize("code", [
    "import rivernav, gymnasium as gym; env = gym.make('rivernav/RiverNav-v0')",  # the package import registers
    "import gymnasium as gym; env = gym.make('rivernav:rivernav/RiverNav-v0')",  # no import: Gymnasium imports it
])
def test_gym_make_works_in_a_fresh_interpreter(code):
    check = code + "; assert type(env.unwrapped).__name__ == 'RiverEnv'"
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_navigator_surface_senses_only_traffic_within_range():
    env = RiverEnv(STILL)
    near, far = (1200.0, 750.0), (700.0, 1212.0)  # 250 m ahead; 870 m away, beyond the 500 m sensors
    env.reset(seed=0, options={"path": LEG, "traffic": {"positions": [near, far], "velocities": [(0, -1), (1, 0)]}})
    positions, velocities = env.sensed_traffic()
    np.testing.assert_array_equal(positions, [near])
    np.testing.assert_array_equal(velocities, [(0, -1)])
    seen = env.traffic_positions
    seen[:] = 0.0  # a copy: the navigator cannot move the traffic
    assert env.traffic.positions[0, 1] == 750.0
    np.testing.assert_allclose(env.route_ahead(100.0, 50.0), [(1200.0, 500.0), (1200.0, 550.0)])


# --- the compiled tentacles and the remembered routes ---

def test_tentacles_equal_the_grids_ray_cast_to_the_last_bit():
    from rivernav.env.observation import TENTACLE_OFFSETS, tentacle_ranges

    grid = load_map("achao")
    rng = np.random.default_rng(0)
    points = np.column_stack((rng.uniform(-60, grid.width + 60, 400), rng.uniform(-60, grid.height + 60, 400)))
    points[:100] = np.round(points[:100] / grid.resolution) * grid.resolution  # on grid lines and corners
    points = np.vstack((points, grid.sample_free(400, rng)))
    headings = rng.uniform(-math.pi, math.pi, len(points))
    headings[:200] = rng.integers(-4, 5, 200) * math.pi / 4  # along and diagonal to the axes
    for sensor_range in (500.0, 137.5):
        for p, h in zip(points, headings, strict=True):
            fast = tentacle_ranges(grid, p, h, sensor_range)
            reference = grid.ray_distances(p[None], (h + TENTACLE_OFFSETS)[None], sensor_range)[0]
            assert np.array_equal(fast, reference), (p, h)
    assert (fast >= 0).all() and (fast <= sensor_range).all()


def test_the_route_planner_answers_a_known_route_from_memory():
    from rivernav.env.physics import RoutePlanner
    from rivernav.planning import PlanningProblem

    grid, planner = load_map("river_bend"), RoutePlanner()
    start, goal = grid.sample_free(2, np.random.default_rng(2), 30.0)
    first = planner.plan(PlanningProblem(grid, tuple(start), tuple(goal), clearance=30.0))
    again = planner.plan(PlanningProblem(grid, tuple(start), tuple(goal), clearance=30.0))
    assert again is first and first.solved and not first.path.flags.writeable
    fresh = RoutePlanner().astar.plan(PlanningProblem(grid, tuple(start), tuple(goal), clearance=30.0))
    assert np.array_equal(fresh.path, first.path)


def test_a_replayed_episode_seed_gives_the_same_episode():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend")))
    actions = [2, 3, 1, 2, 2, 4, 0, 2] * 5
    first, again = rollout(env, 11, actions), rollout(env, 11, actions)  # the second one's route from memory
    assert len(first) == len(again)
    for (obs_a, *rest_a), (obs_b, *rest_b) in zip(first, again, strict=True):
        assert np.array_equal(obs_a, obs_b) and rest_a == rest_b
