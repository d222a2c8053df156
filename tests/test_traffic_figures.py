"""Notebook 06's traffic figures (rivernav.teaching.traffic_figures), headless: the data each one draws,
and that each draws."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv, WorldConfig
from rivernav.env.vessel_traffic import DOWNBOUND, FairwayTraffic
from rivernav.errors import RivernavError
from rivernav.teaching import traffic_figures as tf


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_paper_traffic_run_moves_every_obstacle_at_the_papers_speed():
    run = tf.sail_traffic(EnvConfig(world=WorldConfig(map_name="river_bend")), seed=9, steps=24)
    assert run.positions.shape == (25, 10, 2) and run.arcs is None
    assert set(run.roles) == {"obstacle"} and np.allclose(run.speed_ratio, 0.3)
    assert run.env.grid.is_free(run.positions.reshape(-1, 2)).all()
    fig, ax = plt.subplots()
    tf.draw_traffic(ax, run)
    assert len(ax.lines) >= 3 * 10  # track, dots and end ring per obstacle
    with pytest.raises(RivernavError, match="fairway traffic"):
        tf.draw_time_distance(ax, run)


def test_fairway_run_sails_both_ways_and_counts_overtakes():
    run = tf.sail_traffic(EnvConfig.from_settings(map_name="river_bend", traffic=FairwayTraffic(ferries=2)), seed=9,
                          steps=60)
    assert {"downbound", "upbound", "ferry"} <= set(run.roles) and run.roles[:2] == ["ferry", "ferry"]
    assert (run.speed_ratio[2:] >= 0.3).all() and (run.speed_ratio[2:] <= 1.2).all()
    assert (run.speed_ratio > 1.0).any()  # some vessels are faster than us: they can overtake us
    first = [role for role in run.roles if role != "ferry"]
    assert first == ["downbound" if d == DOWNBOUND else "upbound" for d in run.directions[0, 2:]]
    assert tf.overtakes(run) >= 1
    fig, (a, b) = plt.subplots(1, 2)
    tf.draw_traffic(a, run, highlight="ferry")
    tf.draw_time_distance(b, run)
    assert {t.get_text() for t in b.get_legend().get_texts()} >= {"downbound", "upbound"}


def test_overtakes_counts_a_swap_of_order_between_same_way_vessels_only():
    run = tf.sail_traffic(EnvConfig.from_settings(map_name="river_bend", traffic=FairwayTraffic()), seed=9, steps=2)
    run.roles = ["downbound", "downbound", "upbound"]
    run.arcs = np.array([[0.0, 50.0, 100.0], [60.0, 55.0, 40.0], [120.0, 60.0, -10.0]])  # 0 passes 1; 2 passes both
    run.directions = np.array([[1.0, 1.0, -1.0]] * 3)
    assert tf.overtakes(run) == 1  # the upbound vessel meets them head-on: not an overtake


def test_give_way_encounter_a_yielding_vessel_keeps_clear_the_other_does_not():
    for kind in ("crossing", "head-on"):
        encounter = tf.give_way_encounter(kind)
        yields, holds = encounter["yields"], encounter["holds on"]
        assert yields["giving_way"].any() and not holds["giving_way"].any()
        assert holds["closest"] < 10.0  # both would reach the meeting point together
        assert yields["closest"] > 2 * 50.0  # the alteration passes well clear of the safe radius
        moves = np.diff(yields["track"], axis=0)  # moves[t - 1] ends at step t
        first = int(np.argmax(yields["giving_way"]))  # the first step sailed giving way
        (bx, by), (ax_, ay) = moves[first - 2], moves[first - 1]
        assert bx * ay - by * ax_ < 0  # the alteration is clockwise: to starboard
    fig, ax = plt.subplots()
    tf.draw_give_way(ax, encounter)
    with pytest.raises(RivernavError, match="kind"):
        tf.give_way_encounter("overtaking")


def test_sensing_snapshots_share_the_truth_and_blur_it_by_sigma():
    snaps = tf.sensing_snapshots(EnvConfig(world=WorldConfig(map_name="river_bend")), seed=9)
    assert [s["sigma"] for s in snaps] == [0.0, 0.1, 0.3]
    for s in snaps[1:]:  # the same moment at every sigma: the truth is not moved by the noise
        np.testing.assert_array_equal(s["true_positions"], snaps[0]["true_positions"])
        np.testing.assert_array_equal(s["position"], snaps[0]["position"])
    np.testing.assert_array_equal(snaps[0]["sensed_positions"], snaps[0]["true_positions"])
    errors = [np.hypot(*(s["sensed_positions"] - s["true_positions"]).T).mean() for s in snaps]
    assert errors[0] == 0 < errors[1] < errors[2]
    fig, axes = plt.subplots(1, 3)
    tf.draw_sensing(axes, snaps)
    assert "σ = 0.3" in axes[2].get_title()


def test_bad_arguments_are_one_clear_error():
    with pytest.raises(RivernavError, match="seed"):
        tf.sail_traffic(EnvConfig(world=WorldConfig(map_name="river_bend")), seed=-1)
    with pytest.raises(RivernavError, match="steps"):
        tf.sail_traffic(EnvConfig(world=WorldConfig(map_name="river_bend")), seed=0, steps=0)


class SteadyAgent:
    """A stand-in for a DQNAgent: every action worth the same, so the fusion follows the route."""

    def q_values(self, obs):
        return np.zeros(5)

    def __call__(self, obs):
        return 2


def test_noise_runs_sail_the_same_episodes_at_every_sigma():
    import pandas as pd

    from rivernav.maps import load_map
    from rivernav.study.navigation_runs import episode_routes, navigators

    runs = tf.noise_runs(SteadyAgent(), "river_bend", [1000], sigmas=(0.0, 0.3))
    assert list(runs.sigma) == [0.0, 0.3] and list(runs.seed) == [1000, 1000]
    # sigma 0 is the paper's env exactly: the same episode as a navigator on EnvConfig's default traffic
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend")))
    nav = navigators(SteadyAgent(), env=env)["hybrid"]
    (seed, start, goal), = episode_routes(load_map("river_bend"), [1000], env)
    plain = nav.navigate("river_bend", start, goal, seed=seed).summary()
    assert runs.iloc[0].steps == plain["steps"] and runs.iloc[0].outcome == plain["outcome"]
    assert runs.iloc[0].path_length == pytest.approx(plain["path_length"], abs=1e-9)
    summary = tf.noise_summary(runs)
    assert list(summary.sigma) == [0.0, 0.3] and (summary.episodes == 1).all()
    fake = pd.DataFrame({"sigma": [0.0, 0.1, 0.3], "success_lo": [0.8, 0.7, 0.1], "success_hi": [1.0, 0.9, 0.5]})
    assert tf.noise_verdicts(fake) == {0.1: "no measurable difference", 0.3: "lower"}
    with pytest.raises(RivernavError, match="seeds"):
        tf.noise_runs(SteadyAgent(), "river_bend", [])


def test_narrows_encounter_the_upbound_vessel_waits_only_with_the_rule():
    encounter = tf.narrows_encounter()
    top, bottom = encounter["narrows"]
    on, off = encounter["rule on"], encounter["rule off"]
    assert on["waiting"].any() and not off["waiting"].any()
    assert (on["run"].arcs[on["waiting"], 0] > bottom).all()  # it waits below the narrows
    speeds = np.hypot(*on["run"].velocities[1:, 0].T)
    assert (speeds[on["waiting"][1:]] == 0).all()
    fig, axes = plt.subplots(1, 2)
    tf.draw_narrows(axes, encounter)
    assert "upbound vessel waits" in {t.get_text() for t in axes[0].get_legend().get_texts()}
    channel = tf.pinched_channel()
    assert channel.is_free(np.array([[1500.0, 300.0], [1000.0, 150.0]])).all()  # the narrows' middle; wide water
    assert not channel.is_free(np.array([[1500.0, 150.0]])).any()  # the pinch's bank
