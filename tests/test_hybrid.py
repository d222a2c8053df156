"""HybridNavigator, the Table-2 encounter scenarios, and the env hooks they use (placed traffic, set_path)."""

import subprocess
import sys

import numpy as np
import pytest

from rivernav import RivernavError, load_map
from rivernav.env import ACTION_TURNS, EnvConfig, EpisodeConfig, RiverEnv, TrafficConfig, WaypointFollower, WorldConfig
from rivernav.env.observation import observe
from rivernav.hybrid import HybridNavigator, NavigatorConfig, RouteFusion, VesselShield, plan_seed, track_loops
from rivernav.planning import AStar, Budget, MEOBITStar
from rivernav.scenarios import encounter_traffic
from rivernav.study.navigation_runs import navigators

CONFIG = EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0),
                   episode=EpisodeConfig(route_distance_m=(900.0, 1400.0), clearance_m=20.0))


@pytest.fixture(scope="module")
def grid():
    return load_map("river_bend")


@pytest.fixture
def env():
    return RiverEnv(CONFIG)


def follower(env):
    return WaypointFollower(env.config.world.heading_step_rad)


def navigator(env, policy=None, **kw):
    return HybridNavigator(policy or follower(env), planner_factory=AStar, env=env,
                           config=NavigatorConfig(energy_cost=False, **kw))


def tangent_at_start(route):
    d = route[1] - route[0]
    return d / np.linalg.norm(d)


def test_encounters_are_placed_on_water_and_aimed_as_named(grid, env):
    route = navigator(env).plan(grid, grid.default_start, grid.default_goal, cap_s=5.0)
    speed, other = 3.0, 0.9
    head_on = encounter_traffic("head_on", route, grid, speed, other)
    overtake = encounter_traffic("overtaking", route, grid, speed, other)
    crossing = encounter_traffic("crossing", route, grid, speed, other)
    assert encounter_traffic("dense", route, grid, speed, other) is None
    for t in (head_on, overtake, crossing):
        assert grid.is_free(t["positions"]).all() and not t["redraw"]
        np.testing.assert_allclose(np.hypot(*t["velocities"].T), other)
    # Overtaken: ahead of us on the route, sailing our way; head-on: sailing against the route.
    assert np.dot(overtake["velocities"][0], tangent_at_start(route)) > 0.8 * other
    to_start = grid.default_start - head_on["positions"][0]
    assert np.dot(head_on["velocities"][0], to_start) > 0
    with pytest.raises(RivernavError, match="unknown scenario"):
        encounter_traffic("ramming", route, grid, speed, other)


def test_placed_traffic_holds_its_course_and_is_observed(grid, env):
    vel = np.array([[0.0, 0.9]])
    start, goal = np.array(grid.default_start), np.array(grid.default_goal)
    ahead = start + [200.0, 0.0]
    assert grid.is_free([ahead])[0]
    obs, _ = env.reset(seed=1, options={"start": start, "goal": goal,
                                        "traffic": {"positions": [ahead], "velocities": vel, "redraw": False}})
    assert obs[16:20].any() and not obs[20:28].any()  # one obstacle observed, two slots zero
    for _ in range(10):
        env.step(2)
    np.testing.assert_array_equal(env.traffic.velocities, vel)
    with pytest.raises(RivernavError, match="on water"):
        env.reset(seed=1, options={"traffic": {"positions": [(1990.0, 1990.0)], "velocities": [(0.0, 0.0)]}})


def test_set_path_restarts_progress_on_the_new_route(env):
    env.reset(seed=2)
    for _ in range(5):
        before, *_ = env.step(2)
    detour = env.position + np.array([[0.0, 200.0], [300.0, 200.0]])
    obs = env.set_path(detour)
    assert env.progress == pytest.approx(0.0, abs=1e-6) and env.deviation == pytest.approx(0.0, abs=1e-6)
    assert not np.allclose(obs[6:16], before[6:16])  # the five waypoints now lie on the detour
    np.testing.assert_array_equal(obs[16:], before[16:])  # traffic and tentacles are unchanged
    np.testing.assert_allclose(env.guide.points[-1], detour[-1])


def test_navigating_without_traffic_reaches_the_goal_on_water(grid, env):
    record = navigator(env).navigate(grid, grid.default_start, grid.default_goal, seed=3)
    assert record.success and record.outcome == "success" and record.collisions == {"land": 0, "vessel": 0}
    track = record.trajectory
    assert grid.segments_free(track[:-1], track[1:]).all()
    assert record.path_length >= np.hypot(*np.subtract(grid.default_goal,
                                                       grid.default_start)) - env.config.episode.goal_radius_m
    assert record.energy == pytest.approx(record.steps * env.energy_per_step)
    assert record.min_clearance_land > 0 and record.decision_latency > 0 and record.replans == 0


def test_straying_from_the_route_triggers_a_replan(grid, env):
    follow = follower(env)
    steps = {"n": 0}

    def wanders_then_follows(obs):  # hard to port for a while, then back to following
        steps["n"] += 1
        return 4 if steps["n"] <= 4 else follow(obs)

    record = navigator(env, wanders_then_follows, replan_deviation_m=30.0).navigate(
        grid, grid.default_start, grid.default_goal, seed=4)
    assert record.replans >= 1
    assert record.success


def test_the_replanner_knows_only_the_vessels_its_sensors_see(grid, env):
    nav = navigator(env)
    route = nav.plan(grid, grid.default_start, grid.default_goal, cap_s=5.0)
    options = {"map": grid, "start": grid.default_start, "goal": grid.default_goal, "path": route,
               "traffic": {"positions": [route[-1]], "velocities": [[0.0, 0.0]]}}
    env.reset(seed=0, options=options)
    ahead = env.route_ahead(nav.config.route_check_m, 10.0)
    beyond = ahead[np.hypot(*(ahead - env.position).T) > env.config.sensing.sensor_range_m + 20.0]
    assert len(beyond)  # the route check reaches past the sensors on this route
    env.traffic.place(beyond[:1], [[0.0, 0.0]])  # moored on the route, out of sight
    assert not nav._route_blocked() and not nav._traffic_discs(grid).any()
    env.traffic.place(ahead[20:21], [[0.0, 0.0]])  # 200 m ahead on the route: seen, and in the way
    assert nav._route_blocked() and nav._traffic_discs(grid).any()


def test_navigator_plans_are_counted_in_batches_not_seconds(grid):
    """Same seed, same episode: on a loaded machine and with another wall cap (the cap only guards a stall)."""
    traffic_env = RiverEnv(CONFIG.with_settings(n_obstacles=6))

    def sail(**caps):
        config = NavigatorConfig(energy_cost=False, plan_batches=4, replan_batches=2, **caps)
        nav = HybridNavigator(follower(traffic_env), env=traffic_env, config=config)  # the default MEO-BIT*
        return nav.navigate(grid, grid.default_start, grid.default_goal, seed=1)

    quiet = sail()
    assert quiet.replans >= 3  # traffic blocks the route: the replans are under test too
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]  # both cores busy
    try:
        busy = sail(plan_cap_s=60.0, replan_cap_s=30.0)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    np.testing.assert_array_equal(busy.trajectory, quiet.trajectory)
    np.testing.assert_array_equal(busy.planned_path, quiet.planned_path)
    assert busy.replans == quiet.replans


def test_the_default_planner_stops_at_the_configured_batches(grid, env):
    budgets = []

    class Spy(MEOBITStar):
        def plan(self, problem, budget=None):
            budgets.append(budget)
            return super().plan(problem, budget)

    nav = HybridNavigator(follower(env), Spy, env=env, config=NavigatorConfig(energy_cost=False))
    assert nav.plan(grid, grid.default_start, grid.default_goal, batches=3) is not None
    assert budgets == [Budget(batches=3, seconds=NavigatorConfig().plan_cap_s)]
    assert NavigatorConfig().plan_batches > NavigatorConfig().replan_batches >= 1
    assert isinstance(navigator(env).planner(), AStar)  # a custom planner_factory is used as given


def test_the_episode_seed_reaches_the_planner(grid, env):
    """Two seeds, two routes; one seed, one route; and navigate's own plan is plan(..., seed=seed)."""
    nav = HybridNavigator(follower(env), env=env, config=NavigatorConfig(energy_cost=False, plan_batches=3),
                          replan=False)  # the default MEO-BIT*
    start, goal = grid.default_start, grid.default_goal
    first, second, again = (nav.plan(grid, start, goal, seed=s) for s in (0, 1, 1))
    assert first.shape != second.shape or not np.array_equal(first, second)
    np.testing.assert_array_equal(second, again)
    np.testing.assert_array_equal(nav.navigate(grid, start, goal, seed=1).planned_path, second)
    seeds = {plan_seed(s, k) for s in (0, 1) for k in (0, 1, 2)}
    assert len(seeds) == 6 and plan_seed(1, 2) == plan_seed(np.int64(1), 2)  # each replan its own stream
    with pytest.raises(RivernavError, match="seed must be a whole number >= 0"):
        nav.navigate(grid, start, goal, seed=-1)


def test_dqn_only_sees_no_route(grid, env):
    nav = HybridNavigator(follower(env), planner_factory=AStar, env=env, config=NavigatorConfig(energy_cost=False),
                          use_path=False)
    record = nav.navigate(grid, grid.default_start, grid.default_goal, seed=5)
    assert len(env.guide.points) == 2  # the straight line start -> goal, all that DQN-only is shown
    assert record.replans == 0


# ----- RouteFusion: the hybrid's action selection ------------------------------------------------
STEP = np.deg2rad(15.0)
RANGE = 500.0


def fusion_obs(bearing_deg: float, rays=None) -> np.ndarray:
    """An observation with the next waypoint at `bearing_deg` (CCW from the bow) and the given tentacles."""
    obs = np.zeros(36, dtype=np.float32)
    b = np.deg2rad(bearing_deg)
    obs[6:8] = 0.2 * np.cos(b), 0.2 * np.sin(b)
    obs[28:36] = 1.0 if rays is None else 2 * np.asarray(rays) / RANGE - 1  # +1: no land within range
    return obs


def fusion(q, margin=0.5, land_stop=60.0):
    return RouteFusion(lambda obs: np.asarray(q, float), STEP, RANGE, margin, land_stop)


@pytest.mark.parametrize("bearing, route_action", [(-40.0, 0), (-12.0, 1), (3.0, 2), (20.0, 3), (90.0, 4)])
def test_an_indifferent_dqn_leaves_the_choice_to_the_route(bearing, route_action):
    obs = fusion_obs(bearing)
    assert WaypointFollower(STEP)(obs) == route_action
    rng = np.random.default_rng(7)
    for _ in range(20):  # any Q whose spread is inside the margin
        q = 10.0 + rng.uniform(0.0, 0.4, 5)
        assert fusion(q)(obs) == route_action


def test_a_clear_preference_of_the_dqn_overrides_the_route():
    obs = fusion_obs(0.0)  # the route says straight on
    assert fusion([10.0, 10.0, 8.0, 10.0, 13.0])(obs) == 4  # the DQN says hard to port, by 3 reward units
    # Inside the margin of the best the route decides among the near-best: here +d over +2d.
    assert fusion([10.0, 10.0, 8.0, 12.7, 13.0])(obs) == 3
    # A zero margin is the greedy DQN.
    assert fusion([10.0, 10.1, 10.05, 10.0, 10.0], margin=0.0)(obs) == 1


def test_with_no_vessel_in_sight_the_route_decides_whatever_the_dqn_prefers():
    """The circling on unseen waterways: in empty water the DQN's Q gap (here 3 units for hard to port)
    turned the vessel off its route; with route_when_clear the route decides until a vessel is in sight."""
    q = [10.0, 10.0, 8.0, 10.0, 13.0]
    clear = fusion_obs(0.0)  # the route says straight on, no vessel observed
    routed = RouteFusion(lambda obs: np.asarray(q), STEP, RANGE, 0.5, 60.0, clear_watch=shield(stop=3 * SAFE))
    assert routed.route_decides(clear) and routed(clear) == 2
    assert fusion(q)(clear) == 4  # without it, the DQN's preference binds as before
    passing = clear.copy()
    passing[16:20] = 400.0 / RANGE, 300.0 / RANGE, -SPEED / VSCALE, 0.0  # in range, far off to port, parallel
    assert routed.route_decides(passing) and routed(passing) == 2  # in sight but no threat: still the route
    closing = clear.copy()
    closing[16:20] = 200.0 / RANGE, 0.0, (-SPEED - 0.9) / VSCALE, 0.0  # head-on: we meet in 51 s
    assert not routed.route_decides(closing) and routed(closing) == 4  # a threat: the DQN has its say again
    # The land shield still binds while the route decides: land 15 m front-right, the route says starboard.
    bank = fusion_obs(-40.0, [500.0, 15.0, 200.0, 500.0, 500.0, 500.0, 500.0, 500.0])
    assert routed(bank) == 2


def test_a_waypoint_behind_is_turned_to_the_short_way_round():
    """Waypoint 170 deg to starboard, astern; land shields both starboard turns. Turning hard to port leaves
    160 deg to go, holding course 170: the fusion must turn, not sail on away from its route."""
    obs = fusion_obs(-170.0, [500.0, 10.0, 500.0, 500.0, 500.0, 500.0, 500.0, 500.0])
    f = fusion([0.0] * 5, margin=10.0)
    assert not (f.land_range(obs)[:2] >= 60.0).any() and (f.land_range(obs)[2:] >= 60.0).all()
    np.testing.assert_allclose(np.rad2deg(f.route_errors(obs)), [140.0, 155.0, 170.0, 175.0, 160.0], atol=1e-3)
    assert f(obs) == 4
    # With every heading open the fusion turns to starboard, as the waypoint follower does.
    assert fusion([0.0] * 5, margin=10.0)(fusion_obs(-170.0)) == WaypointFollower(STEP)(fusion_obs(-170.0)) == 0


def test_track_loops_counts_circles_not_zig_zags():
    t = np.linspace(0.0, 2 * np.pi * 3, 3 * 36 + 1)
    circles = np.column_stack((30 * np.cos(t), 30 * np.sin(t)))
    assert track_loops(circles) == pytest.approx(3.0, abs=0.05)
    assert track_loops(circles[::-1]) == pytest.approx(3.0, abs=0.05)  # clockwise as well
    zig = np.column_stack((np.arange(50) * 15.0, 5.0 * (np.arange(50) % 2)))
    assert track_loops(zig) < 0.1
    assert track_loops(np.zeros((5, 2))) == 0.0


def test_the_navigator_hands_the_clear_water_rule_to_its_fusion(env):
    class FakeAgent:
        def q_values(self, obs):
            return np.zeros(5)

        def __call__(self, obs):
            return 0

    assert NavigatorConfig().route_when_clear is True
    watch = HybridNavigator.from_agent(FakeAgent(), env=env,
                                       config=NavigatorConfig(clear_cpa_radii=2.0)).policy.clear_watch
    assert watch.stop == 2.0 * env.config.world.safe_radius_m and watch.horizon == NavigatorConfig().vessel_horizon_s
    off = HybridNavigator.from_agent(FakeAgent(), env=env, config=NavigatorConfig(route_when_clear=False))
    assert off.policy.route_when_clear is False


def test_the_shield_reads_each_heading_between_its_tentacles():
    # A straight bank 100 m ahead, square to the bow: the rays at 0 and +-45 deg read 100 and 141 m.
    obs = fusion_obs(0.0, [100.0, 100 * np.sqrt(2), 500.0, 500.0, 500.0, 500.0, 500.0, 100 * np.sqrt(2)])
    got = fusion([0.0] * 5).land_range(obs)
    true = 100.0 / np.cos(np.deg2rad([30.0, 15.0, 0.0, 15.0, 30.0]))
    np.testing.assert_allclose(got[2], 100.0, rtol=1e-5)
    assert np.all(got >= true * (1 - 1e-5)) and np.all(got <= 1.1 * true)  # within 10 % of the bank's true range


def test_the_shield_never_steers_into_land_ahead_while_another_heading_is_open():
    # Land 50 m ahead and 30 m front-right, open front-left: route and DQN both favour straight/starboard.
    obs = fusion_obs(-20.0, [50.0, 30.0, 200.0, 500.0, 500.0, 500.0, 500.0, 500.0])
    ranges = fusion([0.0] * 5).land_range(obs)
    assert np.all(ranges[:3] < 60.0) and np.all(ranges[3:] >= 60.0)
    assert fusion([10.0, 20.0, 20.0, 9.0, 9.0])(obs) in (3, 4)
    assert fusion([10.0, 20.0, 20.0, 9.0, 9.0], land_stop=0.0)(obs) == 1  # unshielded: the DQN's starboard
    rng = np.random.default_rng(3)
    for _ in range(50):  # whatever the Q-values and the route say
        assert fusion(rng.normal(10.0, 5.0, 5), margin=rng.uniform(0.0, 3.0))(obs) in (3, 4)
    # Land close everywhere ahead: the shield stands aside and the fused choice is taken as usual.
    closed = fusion_obs(0.0, [20.0] * 8)
    assert fusion([0.0, 0.0, 0.0, 0.0, 5.0])(closed) == 4
    assert fusion([0.0, 0.0, 0.3, 0.0, 0.0])(closed) == 2


def test_the_hybrid_fuses_and_dqn_only_stays_greedy():
    class FakeAgent:  # a Policy (its greedy action) with Q-values, as DQNAgent is
        def q_values(self, obs):
            return np.array([10.0, 10.2, 10.1, 10.0, 10.0])

        def __call__(self, obs):
            return int(np.argmax(self.q_values(obs)))

    navs = navigators(FakeAgent(), planner_factory=AStar, env=RiverEnv(CONFIG))
    obs = fusion_obs(30.0)
    assert isinstance(navs["hybrid"].policy, RouteFusion) and navs["hybrid"].policy(obs) == 4
    assert navs["DQN-only"].policy(obs) == 1  # plain argmax Q
    assert navs["planner-only"].policy(obs) == 4


# ----- VesselShield: the hybrid's CPA shield against traffic -------------------------------------
SPEED, VSCALE, SAFE = 3.0, 6.0, 50.0


def shield(stop=1.5 * SAFE, horizon=60.0):
    return VesselShield(SPEED, STEP, RANGE, VSCALE, stop, horizon)


def traffic_obs(*vessels) -> np.ndarray:
    """An open-water observation with vessels given as (forward, left, v forward, v left): metres and m/s
    relative to us, body frame (scaled here as observation.py scales them)."""
    obs = fusion_obs(0.0)
    for i, (fwd, left, vf, vl) in enumerate(vessels):
        obs[16 + 4 * i : 20 + 4 * i] = fwd / RANGE, left / RANGE, vf / VSCALE, vl / VSCALE
    return obs


def test_a_head_on_vessel_shields_straight_ahead_and_the_small_turns():
    obs = traffic_obs((200.0, 0.0, -SPEED - 0.9, 0.0))  # dead ahead, closing at both speeds: we meet in 51 s
    cpa = shield().cpa(obs)
    assert cpa[2] == pytest.approx(0.0, abs=1e-3)  # straight on: we meet
    assert cpa[0] == pytest.approx(cpa[4]) and cpa[0] > cpa[1] > cpa[2]  # the harder the turn, the wider the pass
    kept = shield(stop=cpa[1] + 1.0).keep(obs, np.ones(5, bool))
    np.testing.assert_array_equal(kept, [True, False, False, False, True])


def test_a_receding_or_far_vessel_shields_nothing():
    behind = traffic_obs((-120.0, 10.0, -SPEED + 0.9, 0.0))  # astern, going our way slower than we do
    passing = traffic_obs((400.0, 300.0, -SPEED, 0.0))  # far off to port, parallel course
    for obs in (behind, passing, fusion_obs(0.0)):  # the last: no vessel in range (empty slots)
        assert shield().keep(obs, np.ones(5, bool)).all()
    assert np.all(shield().cpa(fusion_obs(0.0)) == np.inf)
    np.testing.assert_allclose(shield().cpa(behind), np.hypot(120.0, 10.0), rtol=1e-5)  # closest is now


def test_when_every_heading_is_unsafe_the_widest_pass_is_kept():
    obs = traffic_obs((120.0, 20.0, -SPEED - 0.9, 0.0), (80.0, -60.0, -1.0, 0.5))  # a port and a starboard threat
    s = shield(stop=10 * SAFE)  # nothing can pass that wide
    cpa = s.cpa(obs)
    assert np.all(cpa < s.stop)
    np.testing.assert_array_equal(np.flatnonzero(s.keep(obs, np.ones(5, bool))), [np.argmax(cpa)])
    allowed = np.array([False, False, True, True, False])  # the land shield left these two
    assert np.flatnonzero(s.keep(obs, allowed)) == [2 + np.argmax(cpa[2:4])]


def test_the_cpa_matches_sailing_it_out_in_the_world_frame_current_included(grid):
    """The shield reads the real observation; it must agree with a brute-force sail-out in world coordinates."""
    rng = np.random.default_rng(5)
    current = np.array([0.4, -0.3])  # in our ground velocity and so in the observed relative velocity
    position = np.array(grid.default_start, float)
    for _ in range(20):
        heading = rng.uniform(-np.pi, np.pi)
        others = position + rng.uniform(-300.0, 300.0, (3, 2))
        other_vel = 0.9 * np.column_stack((np.cos(a := rng.uniform(-np.pi, np.pi, 3)), np.sin(a)))
        ground = SPEED * np.array([np.cos(heading), np.sin(heading)]) + current
        obs, _ = observe(grid, position, heading, ground, position + 1000.0, np.empty((0, 2)), others, other_vel,
                         RANGE, VSCALE)
        t = np.linspace(0.0, 60.0, 6001)[:, None, None]
        for action, turn in enumerate(ACTION_TURNS * STEP):
            new = SPEED * np.array([np.cos(heading + turn), np.sin(heading + turn)]) + current
            gaps = np.hypot(*((others + other_vel * t) - (position + new * t)).transpose(2, 0, 1))
            assert shield().cpa(obs)[action] == pytest.approx(gaps.min(), abs=0.05)


def test_the_fusion_steers_round_a_head_on_vessel_only_with_the_vessel_shield():
    obs = traffic_obs((200.0, 0.0, -SPEED - 0.9, 0.0))  # the route says straight on, into the vessel
    indifferent = [10.0, 10.1, 10.2, 10.1, 10.0]
    plain = RouteFusion(lambda o: np.asarray(indifferent), STEP, RANGE, 0.5, 60.0)
    shielded = RouteFusion(lambda o: np.asarray(indifferent), STEP, RANGE, 0.5, 60.0, shield(stop=100.0))
    assert plain(obs) == 2
    assert shielded(obs) in (0, 4)


def test_from_agent_shields_with_the_env_s_own_numbers(env):
    class FakeAgent:
        def q_values(self, obs):
            return np.zeros(5)

        def __call__(self, obs):
            return 0

    off = HybridNavigator.from_agent(FakeAgent(), env=env, config=NavigatorConfig(vessel_stop_radii=0.0))
    on = HybridNavigator.from_agent(FakeAgent(), env=env, config=NavigatorConfig(vessel_stop_radii=2.0,
                                                                                 vessel_horizon_s=45.0))
    assert off.policy.vessel is None
    assert on.policy.vessel.stop == 2.0 * env.config.world.safe_radius_m and on.policy.vessel.horizon == 45.0
    assert (on.policy.vessel.sensor_range, on.policy.vessel.velocity_scale) == (env.config.sensing.sensor_range_m,
                                                                                 env.velocity_scale)
    with pytest.raises(RivernavError, match="vessel shield"):
        VesselShield(SPEED, STEP, RANGE, VSCALE, -1.0, 60.0)


# ----- bad input to the navigator: one clear error each --------------------------------------------
def test_a_start_on_land_is_reported_as_on_land_not_as_no_route(grid, env):
    with pytest.raises(RivernavError, match="start .* on land"):
        navigator(env).navigate(grid, (10.0, 10.0), grid.default_goal)
    with pytest.raises(RivernavError, match="goal .* within clearance"):
        on_water_near_bank = next(p for p in grid.sample_free(400, np.random.default_rng(0))
                                  if grid.clearance(p[None])[0] < env.config.episode.clearance_m)
        navigator(env).navigate(grid, grid.default_start, on_water_near_bank)


def test_navigate_takes_a_map_name_and_refuses_an_unknown_one(grid, env):
    by_name = navigator(env).navigate("river_bend", grid.default_start, grid.default_goal, seed=3)
    by_grid = navigator(env).navigate(grid, grid.default_start, grid.default_goal, seed=3)
    np.testing.assert_array_equal(by_name.trajectory, by_grid.trajectory)
    with pytest.raises(RivernavError, match="unknown map 'nowhere'"):
        navigator(env).navigate("nowhere", grid.default_start, grid.default_goal)


def test_traffic_without_velocities_is_a_clear_error(grid, env):
    with pytest.raises(RivernavError, match="'velocities'"):
        navigator(env).navigate(grid, grid.default_start, grid.default_goal,
                                traffic={"positions": [grid.default_goal]})


def test_the_navigator_reads_the_observation_through_its_named_views(env):
    obs, _ = env.reset(seed=1, options={"traffic": {"positions": [env.grid.default_goal], "velocities": [[0.9, 0.0]]}})
    view = env.decode(obs)
    fusion = RouteFusion(lambda o: np.zeros(5), env.config.world.heading_step_rad, env.config.sensing.sensor_range_m,
                         0.5, 60.0)
    straight = fusion.land_range(obs)[2]  # action 2 keeps the heading: the front ray alone
    assert straight == pytest.approx(view.rays[0]) and view.rays[0] == pytest.approx(env.last_parts["rays"][0], abs=0.1)


@pytest.mark.parametrize("field, value, phrase", [
    ("plan_batches", 0, "plan_batches must be a whole number >= 1"),
    ("replan_batches", 2.5, "replan_batches must be a whole number"),
    ("max_replans", -1, "max_replans must be a whole number >= 0"),
    ("plan_cap_s", float("inf"), "plan_cap_s must be a finite number > 0"),
    ("q_margin", float("nan"), "q_margin must be a finite number >= 0"),
    ("route_check_m", "600", "route_check_m must be a finite number > 0"),
    ("energy_cost", "yes", "energy_cost must be True or False"),
    ("route_when_clear", 1, "route_when_clear must be True or False"),
    ("clear_cpa_radii", -1.0, "clear_cpa_radii must be a finite number >= 0"),
])
def test_navigator_config_refuses_values_it_cannot_use(field, value, phrase):
    with pytest.raises(RivernavError, match=phrase):
        NavigatorConfig(**{field: value})


def test_a_policy_that_is_not_callable_is_refused(env):
    with pytest.raises(RivernavError, match="policy must be callable"):
        HybridNavigator("greedy", env=env)


def test_from_agent_refuses_a_network_for_another_env(env):
    from rivernav.dqn import DQNAgent

    with pytest.raises(RivernavError, match="network for 30 observation values and 5 actions"):
        HybridNavigator.from_agent(DQNAgent(30, 5), env=env)
    HybridNavigator.from_agent(DQNAgent(36, 5), env=env, fuse=False)  # one that fits is taken as it is
