"""The classical avoiders' decisions on hand-made encounters (own ship heading north at 3 m/s on open water)."""


import numpy as np
import pytest

from rivernav.avoiders import (
    SBMPCAvoider,
    SBMPCParams,
    VelocityObstacleAvoider,
    sbmpc_navigator,
    velocity_obstacle_navigator,
)
from rivernav.avoiders.common import ActionSet, own_ship
from rivernav.avoiders.velocity_obstacle import closest_approach_within
from rivernav.env import EnvConfig, RiverEnv, TrafficConfig
from rivernav.errors import RivernavError
from rivernav.hybrid import HybridNavigator
from rivernav.scenarios import open_water

OWN = np.array([4000.0, 3000.0])
STRAIGHT, STARBOARD_30, PORT_30 = 2, 0, 4  # action indices: turns -30, -15, 0, +15, +30 deg


def encounter(positions=(), velocities=(), goal=(4000.0, 5000.0)):
    """(env, obs): own ship at OWN heading north along a straight route, the targets at `positions`
    (relative to own ship, m) with `velocities` (m/s), holding them."""
    env = RiverEnv(EnvConfig(traffic=TrafficConfig(obstacle_noise_m=0.0)))
    positions = np.asarray(positions, float).reshape(-1, 2) + OWN
    traffic = {"positions": positions, "velocities": np.asarray(velocities, float).reshape(-1, 2), "redraw": False}
    obs, _ = env.reset(seed=0, options={"map": open_water(), "path": [OWN, np.asarray(goal)], "traffic": traffic,
                                        "heading": np.pi / 2})
    assert abs(env.heading - np.pi / 2) < 1e-9 and abs(env.speed - 3.0) < 0.2
    return env, obs


HEAD_ON = ((0.0, 400.0), (0.0, -3.0))
CROSSING = ((300.0, 300.0), (-3.0, 0.0))  # from starboard, heading west: on a collision course


# ----- velocity obstacles -------------------------------------------------------------------------
def test_the_velocity_obstacle_of_a_head_on_target_is_the_cone_drawn_by_hand():
    env, obs = encounter(*HEAD_ON)
    avoider = VelocityObstacleAvoider(env)
    a = avoider.assess(obs)
    speed = env.speed
    radius = avoider.radius
    assert radius == pytest.approx(85.0)  # 50 m safe radius x (1 + 0.7)
    # Straight on: relative velocity (0, 2 x speed) along the line of sight: closest approach 0, R inside.
    assert a.penetration[STRAIGHT, 0] == pytest.approx(radius)
    # A turn of t to starboard: w = speed (sin t, cos t + 1); the miss is |r x w| / |w|, r = (0, 400).
    for action, turn in ((0, 30.0), (1, 15.0)):
        w = speed * np.array([np.sin(np.deg2rad(turn)), np.cos(np.deg2rad(turn)) + 1.0])
        miss = 400.0 * w[0] / np.hypot(*w)
        assert a.penetration[action, 0] == pytest.approx(max(radius - miss, 0.0), abs=1e-6)
    assert a.penetration[1, 0] > 0 and a.penetration[0, 0] == 0  # -15 deg is in the cone, -30 deg outside


def test_the_cone_is_truncated_at_the_time_horizon():
    env, obs = encounter(*HEAD_ON)  # the straight course meets the target after 400 / 6 = 67 s
    assert VelocityObstacleAvoider(env, horizon=120.0).assess(obs).penetration[STRAIGHT, 0] > 0
    assert VelocityObstacleAvoider(env, horizon=30.0).assess(obs).penetration[STRAIGHT, 0] == 0
    distance, t = closest_approach_within(np.array([[0.0, 400.0]]), np.array([[[0.0, 6.0]]]), 30.0)
    assert t[0, 0] == 30.0 and distance[0, 0] == pytest.approx(220.0)


def test_head_on_turns_to_starboard_because_port_is_the_wrong_side():
    env, obs = encounter(*HEAD_ON)
    a = VelocityObstacleAvoider(env).assess(obs)
    assert a.forbidden[PORT_30] and not a.forbidden[STARBOARD_30]  # both leave the cone; port passes it to starboard
    assert (a.penetration[PORT_30] == 0).all() and (a.penetration[STARBOARD_30] == 0).all()
    assert a.action == STARBOARD_30 and a.tier == "free"


def test_head_on_with_the_route_bending_to_port_still_turns_to_starboard():
    env, obs = encounter(*HEAD_ON, goal=(3000.0, 5000.0))  # the route's desired velocity leans to port
    assert VelocityObstacleAvoider(env, colregs=False)(obs) == PORT_30  # nearest the route, rules aside
    assert VelocityObstacleAvoider(env)(obs) == STARBOARD_30


def test_crossing_from_starboard_turns_to_starboard_to_pass_astern():
    env, obs = encounter(*CROSSING)
    a = VelocityObstacleAvoider(env).assess(obs)
    assert a.penetration[STRAIGHT, 0] > 0
    assert a.forbidden[3:].all()  # port turns would cross ahead of the give-way target's bow
    assert a.action in (0, 1)  # a starboard turn


def test_a_diverging_target_leaves_the_route_in_charge():
    env, obs = encounter((150.0, 100.0), (3.0, 0.0))  # ahead to starboard, sailing away east
    a = VelocityObstacleAvoider(env).assess(obs)
    assert (a.penetration == 0).all() and not a.forbidden.any()
    assert a.action == STRAIGHT and a.tier == "free"


def test_with_every_velocity_in_a_cone_the_least_penetration_wins():
    env, obs = encounter((0.0, 120.0), (0.0, -3.0))  # head-on and close: no turn leaves the 85 m cone
    a = VelocityObstacleAvoider(env).assess(obs)
    assert (a.penetration.max(axis=1) > 0).all() and a.tier == "least penetration"
    assert a.action == STARBOARD_30  # deepest turn away, on the right side


# ----- SB-MPC -----------------------------------------------------------------------------------
def test_sbmpc_keeps_the_nominal_course_when_clear():
    env, obs = encounter()
    avoider = SBMPCAvoider(env)
    assert avoider(obs) == STRAIGHT
    costs = avoider.last
    assert costs.offsets[costs.best] == 0.0 and not costs.collision.any() and not costs.colregs.any()


def test_sbmpc_head_on_picks_a_starboard_offset():
    env, obs = encounter(*HEAD_ON)
    avoider = SBMPCAvoider(env)
    action = avoider(obs)
    assert avoider.offset < 0 and action in (0, 1)


def test_sbmpc_crossing_from_starboard_picks_a_starboard_offset():
    env, obs = encounter(*CROSSING)
    avoider = SBMPCAvoider(env)
    avoider(obs)
    assert avoider.offset < 0


def costs_for(env, obs, avoider=None, nominal=np.pi / 2):
    avoider = avoider or SBMPCAvoider(env)
    positions, velocities = env.sensed_traffic()
    return avoider.scenario_costs(obs, own_ship(env), positions, velocities, nominal)


def offset_index(costs, deg):
    return int(np.flatnonzero(np.isclose(costs.offsets, np.deg2rad(deg)))[0])


def test_sbmpc_collision_risk_is_zero_for_a_wide_pass_and_grows_when_sooner():
    env, obs = encounter(*HEAD_ON)
    costs = costs_for(env, obs)
    assert costs.collision[offset_index(costs, 0)] > 0 and costs.collision[offset_index(costs, -90)] == 0
    far_env, far_obs = encounter((0.0, 480.0), (0.0, -3.0))  # the same collision, 13 s later
    later = costs_for(far_env, far_obs)
    assert later.collision[offset_index(later, 0)] < costs.collision[offset_index(costs, 0)]
    # R = (d_safe / d)^q / t^p, C = k_coll |v_rel|^2: a collision course pays the floor distance at 1 m.
    p = SBMPCParams()
    assert costs.collision[offset_index(costs, 0)] <= p.k_coll * 36.5 * (100.0 / p.min_distance) ** p.q / 5.0


def test_sbmpc_colregs_term_penalises_the_wrong_side_only():
    env, obs = encounter(*HEAD_ON)
    costs = costs_for(env, obs)
    assert costs.colregs[offset_index(costs, 45)] == SBMPCParams().kappa  # port: passes with it to starboard
    assert costs.colregs[offset_index(costs, -45)] == 0
    cross_env, cross_obs = encounter(*CROSSING)
    crossing = costs_for(cross_env, cross_obs)
    assert crossing.colregs[offset_index(crossing, 30)] > 0  # crossing ahead of the give-way target's bow
    assert crossing.colregs[offset_index(crossing, -60)] == 0


def test_sbmpc_deviation_and_change_terms_follow_their_formulas():
    env, obs = encounter()
    avoider = SBMPCAvoider(env)
    p = avoider.params
    costs = costs_for(env, obs, avoider)
    chi = np.deg2rad(-45.0)
    assert costs.deviation[offset_index(costs, -45)] == pytest.approx(p.k_chi * chi**2)
    assert costs.change[offset_index(costs, -45)] == pytest.approx(p.k_dchi_starboard * chi**2)
    assert costs.change[offset_index(costs, 45)] == pytest.approx(p.k_dchi_port * chi**2)  # port dearer
    avoider.offset = chi  # held from the last decision: staying costs no change, returning to 0 does
    held = costs_for(env, obs, avoider)
    assert held.change[offset_index(held, -45)] == 0
    assert held.change[offset_index(held, 0)] == pytest.approx(p.k_dchi_port * chi**2)


def test_sbmpc_land_term_rules_out_courses_toward_a_near_bank():
    env, obs = encounter()
    obs = obs.copy()
    obs[28 + 2] = obs[28 + 1] = -0.8  # right and front-right tentacles: land 50 m off
    costs = costs_for(env, obs)
    assert costs.land[offset_index(costs, -90)] == SBMPCParams().k_land and costs.land[offset_index(costs, 0)] == 0


def test_sbmpc_holds_its_offset_between_decisions():
    env, obs = encounter(*HEAD_ON)
    avoider = SBMPCAvoider(env, decision_steps=3)
    avoider(obs)
    first = avoider.last
    avoider(obs)
    assert avoider.last is first  # the second step steers by the held offset, no new decision


# ----- the shared parts and the factories ----------------------------------------------------------
def test_speed_levels_multiply_the_actions_in_level_major_order():
    actions = ActionSet(np.deg2rad(15.0), (0.5, 1.0), n_actions=10)
    assert actions.factor.tolist() == [0.5] * 5 + [1.0] * 5
    np.testing.assert_allclose(np.rad2deg(actions.turn[5:]), [-30, -15, 0, 15, 30])
    with pytest.raises(RivernavError, match="speed levels"):
        ActionSet(np.deg2rad(15.0), (0.5, 1.0), n_actions=5)


@pytest.mark.parametrize("factory, kind", [(velocity_obstacle_navigator, VelocityObstacleAvoider),
                                           (sbmpc_navigator, SBMPCAvoider)])
def test_factories_put_the_avoider_behind_the_route(factory, kind):
    env = RiverEnv()
    nav = factory(None, env=env)
    assert isinstance(nav, HybridNavigator) and isinstance(nav.policy, kind)
    assert nav.env is env and nav.policy.env is env and nav.use_path and nav.replan


@pytest.mark.parametrize("factory", [velocity_obstacle_navigator, sbmpc_navigator])
def test_imazu_head_on_passes_clear_to_starboard(factory):
    from rivernav.colregs_runs.imazu import imazu_env, run_imazu_case

    run = run_imazu_case(factory(None, env=imazu_env()), 1)
    assert run.record.success and run.record.min_clearance_vessel >= 100.0
    assert run.record.trajectory[:, 0].max() > run.record.trajectory[0, 0] + 50.0  # moved east: starboard
    assert all(a.compliant for a in run.encounters)


def test_teaching_figures_are_written(tmp_path):
    from rivernav.teaching.avoider_figures import handmade_encounter, save_figures

    env, obs = handmade_encounter()
    assert len(env.sensed_traffic()[0]) == 2  # both teaching targets are within sensor range
    paths = save_figures(tmp_path)
    assert [p.name for p in paths] == ["avoider_vo_cone.png", "avoider_sbmpc_costs.png"]
    assert all(p.stat().st_size > 20_000 for p in paths)
