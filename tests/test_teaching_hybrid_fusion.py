"""Notebook 08's teaching aids: a fusion decision taken apart, the recording navigator, the replay callback."""

import matplotlib

matplotlib.use("Agg")  # headless here; the notebooks draw inline

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rivernav import RivernavError, load_map
from rivernav.env import EnvConfig, EpisodeConfig, RiverEnv, TrafficConfig, WorldConfig
from rivernav.hybrid import HybridNavigator, NavigatorConfig, RouteFusion, VesselShield
from rivernav.planning import AStar
from rivernav.scenarios import encounter_traffic
from rivernav.teaching.hybrid_fusion import (
    FusionReplay,
    RecordingNavigator,
    draw_cpa,
    draw_decision,
    explain,
    pick_decision,
)

STEP, RANGE, SPEED, VSCALE = np.deg2rad(15.0), 500.0, 3.0, 6.0


def obs_with(bearing_deg=0.0, rays=None, vessel=None) -> np.ndarray:
    """Waypoint at `bearing_deg`, tentacle ranges in metres, one vessel (fwd, left, v fwd, v left) relative to us."""
    obs = np.zeros(36, dtype=np.float32)
    b = np.deg2rad(bearing_deg)
    obs[6:8] = 0.2 * np.cos(b), 0.2 * np.sin(b)
    obs[28:36] = 1.0 if rays is None else 2 * np.asarray(rays) / RANGE - 1
    if vessel is not None:
        fwd, left, vf, vl = vessel
        obs[16:20] = fwd / RANGE, left / RANGE, vf / VSCALE, vl / VSCALE
    return obs


def fusion(q, margin=0.5, land_stop=60.0, stop=100.0):
    shield = VesselShield(SPEED, STEP, RANGE, VSCALE, stop, 60.0) if stop else None
    return RouteFusion(lambda obs: np.asarray(q, float), STEP, RANGE, margin, land_stop, shield)


def test_a_head_on_vessel_is_shielded_and_the_route_picks_among_the_rest():
    obs = obs_with(0.0, vessel=(200.0, 0.0, -SPEED - 0.9, 0.0))  # dead ahead, closing
    cpa = VesselShield(SPEED, STEP, RANGE, VSCALE, 0.0, 60.0).cpa(obs)
    stop = (cpa[0] + cpa[1]) / 2  # the hard turns pass wide enough, the small ones do not
    d = explain(fusion([10.0, 10.1, 10.2, 10.1, 10.0], stop=stop), obs)
    assert d.land_kept.all()
    np.testing.assert_array_equal(d.shield_kept, [True, False, False, False, True])
    np.testing.assert_allclose(d.vessel_cpa, cpa)
    assert not d.shield_kept[2] and d.reason(2) == "vessel shield"
    assert d.chosen in (0, 4) and d.reason(d.chosen) == "chosen"
    assert d.greedy == 2  # the plain DQN would sail straight into it
    assert d.route_bearing_deg == pytest.approx(0.0, abs=1e-6)


def test_land_shield_and_margin_reasons():
    land_ahead = obs_with(-20.0, rays=[50.0, 30.0, 200.0, 500.0, 500.0, 500.0, 500.0, 500.0])
    d = explain(fusion([10.0, 20.0, 20.0, 9.0, 15.0], stop=0.0), land_ahead)
    assert [d.reason(a) for a in range(3)] == ["land shield"] * 3
    assert d.threshold == pytest.approx(14.5)  # max over the land-safe headings (15) - margin
    assert d.reason(3) == "outside margin" and d.chosen == 4
    assert np.all(np.isinf(d.vessel_cpa)) and d.vessel_stop == 0.0


def test_explain_agrees_with_the_fusion_on_random_states():
    rng = np.random.default_rng(11)
    for _ in range(100):
        vessel = (*rng.uniform(-300, 300, 2), *rng.uniform(-5, 5, 2))
        obs = obs_with(rng.uniform(-90, 90), rays=rng.uniform(10, 500, 8), vessel=vessel)
        f = fusion(rng.normal(10, 1, 5), margin=rng.uniform(0, 2), stop=rng.choice([0.0, 75.0, 150.0]))
        d = explain(f, obs)
        assert d.chosen == f(obs) and d.allowed[d.chosen]
        assert not (d.allowed & ~d.shield_kept).any() and not (d.shield_kept & ~d.land_kept).any()


def test_explain_refuses_a_policy_that_is_not_a_fusion():
    with pytest.raises(RivernavError, match="RouteFusion"):
        explain(lambda obs: 0, obs_with())


def test_the_decision_figure_draws_the_q_values_and_the_cut():
    obs = obs_with(0.0, vessel=(200.0, 0.0, -SPEED - 0.9, 0.0))
    f = fusion([10.0, 10.1, 10.2, 10.1, 10.0])
    d = explain(f, obs)
    fig, (ax, ax2) = plt.subplots(1, 2)
    draw_decision(ax, d)
    draw_cpa(ax2, f, obs, d)
    tops = sorted(p.get_y() + p.get_height() for p in ax.patches if p.get_height() > 0)
    np.testing.assert_allclose(tops, sorted(d.q))
    assert any(np.allclose(line.get_ydata(), d.threshold) for line in ax.get_lines())
    plt.close(fig)


class IndifferentAgent:
    """Equal Q everywhere: the fusion leaves every choice to the route (and the shields)."""

    def q_values(self, obs):
        return np.zeros(5)

    def __call__(self, obs):
        return 2


@pytest.fixture(scope="module")
def small():
    config = EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0),
                       episode=EpisodeConfig(route_distance_m=(900.0, 1400.0), clearance_m=20.0))
    env, grid = RiverEnv(config), load_map("river_bend")
    nav_config = NavigatorConfig(energy_cost=False)
    nav = RecordingNavigator.from_agent(IndifferentAgent(), planner_factory=AStar, env=env, config=nav_config)
    route = nav.plan(grid, grid.default_start, grid.default_goal, cap_s=5.0)
    traffic = encounter_traffic("head_on", route, grid, env.speed, 0.9)
    return env, grid, nav, route, traffic


def test_the_recording_navigator_keeps_every_state_and_sails_as_the_plain_one(small):
    env, grid, nav, route, traffic = small
    record = nav.navigate(grid, grid.default_start, grid.default_goal, traffic=traffic, seed=3, route=route)
    assert len(nav.recorder.observations) == record.steps == len(nav.recorder.actions)
    plain = HybridNavigator.from_agent(IndifferentAgent(), planner_factory=AStar, env=env, config=nav.config)
    again = plain.navigate(grid, grid.default_start, grid.default_goal, traffic=traffic, seed=3, route=route)
    np.testing.assert_array_equal(record.trajectory, again.trajectory)  # recording changes nothing
    assert record.replans == sum(r.new_route is not None for r in nav.replans)
    for r in nav.replans:
        assert r.old_route is not None and r.blocked.shape == grid.shape
    assert 0 <= pick_decision(nav) < record.steps


def test_the_replay_callback_caches_each_setting_and_the_shields_matter(small):
    env, grid, nav, route, traffic = small
    replay = FusionReplay(IndifferentAgent(), grid, grid.default_start, grid.default_goal, 3, route, traffic=traffic,
                          env=env, config=nav.config, planner_factory=AStar)
    first = replay.record(0.5, True, True)
    assert replay.record(0.5, True, True) is first and replay.cached == 1
    fig = replay.show(0.5, False, False)
    assert replay.cached == 2
    assert "shields: none" in fig.axes[0].get_title()
    plt.close(fig)
    with pytest.raises(RivernavError, match="q_margin"):
        replay.record(-1.0)



def test_the_step_slider_callback_draws_any_recorded_step_and_refuses_others(small):
    from rivernav.teaching.hybrid_fusion import decision_figure

    env, grid, nav, route, traffic = small
    record = nav.navigate(grid, grid.default_start, grid.default_goal, traffic=traffic, seed=3, route=route)
    fig = decision_figure(nav, record.steps - 1)
    assert len(fig.axes) == 2 and f"step {record.steps - 1}" in fig.axes[0].get_title()
    plt.close(fig)
    with pytest.raises(RivernavError, match="step must be in"):
        decision_figure(nav, record.steps)


def test_replays_share_their_plans_and_sail_exactly_as_a_plain_navigator(small):
    from rivernav.teaching.hybrid_fusion_live import ReplayExplorer

    env, grid, nav, route, traffic = small
    replay = FusionReplay(IndifferentAgent(), grid, grid.default_start, grid.default_goal, 3, route, traffic=traffic,
                          env=env, config=nav.config, planner_factory=AStar)
    explorer = ReplayExplorer(replay, reference=(0.5, True, True), margins=(0.0, 100.0))
    assert replay.sailed == replay.cached == 2 * 4 + 1  # every setting and the reference, sailed up front
    plain = HybridNavigator.from_agent(IndifferentAgent(), planner_factory=AStar, env=env,
                                       config=replay.config(0.0, False, True))
    again = plain.navigate(grid, grid.default_start, grid.default_goal, traffic=traffic, seed=3, route=route)
    np.testing.assert_array_equal(replay.record(0.0, False, True).trajectory, again.trajectory)  # shared plans
    from rivernav.teaching.live_frames import shown_frame

    box = explorer.widget(0.0, False, False)
    land, vessel, margin = box.children[0].children
    assert replay.sailed == 9 and explorer.frames.drawn == 8  # every setting drawn up front, nothing sailed again
    first = shown_frame(box)
    assert first == explorer.png(0.0, False, False)
    land.value, vessel.value, margin.value = True, True, 100.0
    assert shown_frame(box) == explorer.png(100.0, True, True)
    assert replay.sailed == 9 and explorer.frames.drawn == 8
    explorer.update(100.0, True, True)
    np.testing.assert_allclose(explorer.track.get_xydata(), replay.record(100.0, True, True).trajectory / 1e3)


def test_the_step_slider_draws_each_step_on_axes_fixed_over_the_episode(small):
    from rivernav.teaching.hybrid_fusion_live import LiveDecisions

    env, grid, nav, route, traffic = small
    record = nav.navigate(grid, grid.default_start, grid.default_goal, traffic=traffic, seed=3, route=route)
    live = LiveDecisions(nav, "test, ")
    assert len(live) == record.steps
    ax_q, ax_cpa = live.live.figure.axes
    limits = [(ax.get_xlim(), ax.get_ylim()) for ax in (ax_q, ax_cpa)]
    for step in (0, record.steps - 1):
        live.png(step)
        d = live.decisions[step]
        gaps = d.q - d.q[d.shield_kept].max()  # below the best shielded action: the cut is at -margin
        np.testing.assert_allclose([b.get_y() + b.get_height() for b in live.bars], np.maximum(gaps, live.bottom))
        assert f"step {step}:" in live.q_title.get_text()
        assert [t.get_text().split("\n")[1] for t in live.values] == [d.reason(a) for a in range(len(d.q))]
    assert [(ax.get_xlim(), ax.get_ylim()) for ax in (ax_q, ax_cpa)] == limits
    assert live.bottom <= -live.decisions[0].margin  # the cut is always in view
    box = live.widget(1)
    assert bytes(box.children[-1].value) == live.png(1)  # the first frame, at once
    with pytest.raises(RivernavError, match="step must be in"):
        live.png(record.steps)
