import numpy as np
import pytest

from rivernav.colregs import fairway_offsets
from rivernav.env import EnvConfig, RiverEnv, SensingConfig, TrafficConfig
from rivernav.env.fairway import fairway_centreline
from rivernav.env.sensing import Sensing
from rivernav.env.traffic import PaperTraffic, Traffic, traffic_model_from
from rivernav.env.vessel_traffic import FAIRWAY, FERRY, FairwayTraffic, VesselTraffic
from rivernav.errors import RivernavError
from rivernav.maps import load_map
from rivernav.scenarios import open_water


@pytest.fixture(scope="module")
def achao():
    return load_map("achao")


def spawned(grid, model, n=10, seed=0):
    traffic = VesselTraffic(grid, n, 3.0, model)
    rng = np.random.default_rng(seed)
    traffic.spawn(rng, lambda p: np.zeros(len(p)), 800.0, np.array(grid.default_start), 400.0)
    return traffic, rng


def test_default_config_keeps_the_papers_traffic(achao):
    env = RiverEnv(EnvConfig())
    assert type(env.traffic) is Traffic
    positions, velocities = env.sensor.sense(env.traffic.positions, env.traffic.velocities)
    assert positions is env.traffic.positions and velocities is env.traffic.velocities  # nothing drawn


def test_centreline_runs_from_the_default_start_to_the_goal_on_water(achao):
    line = fairway_centreline(achao, 50.0)
    assert np.hypot(*(line[0] - achao.default_start)) < 100 and np.hypot(*(line[-1] - achao.default_goal)) < 100
    assert achao.is_free(line, 50.0).mean() > 0.99
    with pytest.raises(RivernavError, match="no fairway"):
        fairway_centreline(open_water(), 50.0)


def test_fairway_vessels_keep_their_starboard_lane_at_their_own_speeds(achao):
    model = FairwayTraffic(non_yielding_share=0.0)
    traffic, rng = spawned(achao, model)
    assert set(traffic.direction) == {-1.0, 1.0}  # both ways
    lo, hi = model.speed_ratio_range
    assert ((traffic.speed >= lo * 3.0) & (traffic.speed <= hi * 3.0)).all()
    track = [traffic.positions.copy()]
    for _ in range(120):
        traffic.step(5.0, rng)  # no own ship: nobody gives way
        track.append(traffic.positions.copy())
    track = np.array(track)
    assert achao.is_free(track.reshape(-1, 2)).all()
    centreline = fairway_centreline(achao, 50.0)
    for k in np.flatnonzero(traffic.mode == FAIRWAY):
        starboard = (fairway_offsets(track[20:, k], centreline) > 0).mean()
        assert starboard > 0.8, (k, starboard)


def test_ferries_cross_the_channel(achao):
    traffic, rng = spawned(achao, FairwayTraffic(ferries=2))
    assert (traffic.mode[:2] == FERRY).all()
    ends = traffic.ferry_ends[0]
    width = np.hypot(*(ends[1] - ends[0]))
    assert width > 100
    start = traffic.positions[0].copy()
    for _ in range(int(2 * width / (traffic.speed[0] * 5.0)) + 5):
        traffic.step(5.0, rng)
    assert np.hypot(*(traffic.positions[0] - start)) < width  # it turned back at a bank


def placed(model, start, velocity):
    """One scripted vessel on Achao's open water: `place` needs no fairway, but the class builds one."""
    traffic = VesselTraffic(load_map("achao"), 1, 3.0, model)
    traffic.place([start], [velocity])
    return traffic


OPEN = np.array([16000.0, 11000.0])  # the open bay of Achao: 1 km of water every way


def heading_deg(v):
    return np.rad2deg(np.arctan2(v[1], v[0]))


def test_a_give_way_vessel_alters_to_starboard_and_a_non_yielding_one_holds_on():
    # Own ship 900 m south of OPEN heading north; the vessel comes from our port side heading east, so it
    # has us on its starboard side: it is the give-way vessel (Rule 15).
    own = (OPEN + [0.0, -900.0], np.array([0.0, 3.0]))
    rng = np.random.default_rng(0)
    for share, expected_turn in ((0.0, -30.0), (1.0, 0.0)):
        model = FairwayTraffic(non_yielding_share=share)
        traffic = placed(model, OPEN + [-900.0, 0.0], [3.0, 0.0])
        traffic.yields[:] = share == 0.0
        own_now = (own[0] + own[1] * 200.0, own[1])  # 100 s before both reach OPEN: 424 m apart
        traffic.positions = traffic.positions + traffic.velocities * 200.0
        traffic.step(5.0, rng, own=own_now)
        assert heading_deg(traffic.velocities[0]) == pytest.approx(expected_turn, abs=1e-6)


def test_a_stand_on_vessel_holds_its_course():
    # From our starboard side heading west: it sees us to port, so it stands on.
    traffic = placed(FairwayTraffic(non_yielding_share=0.0), OPEN + [300.0, 0.0], [-3.0, 0.0])
    traffic.step(5.0, np.random.default_rng(0), own=(OPEN + [0.0, -300.0], np.array([0.0, 3.0])))
    assert heading_deg(traffic.velocities[0]) == pytest.approx(180.0)


def test_observation_noise_is_sigma_of_the_observation_scale():
    sensing = Sensing(0.1, position_scale=500.0, velocity_scale=6.0)
    rng = np.random.default_rng(1)
    positions, velocities = np.zeros((20000, 2)), np.zeros((20000, 2))
    sensed_p, sensed_v = sensing.apply(positions, velocities, rng)
    assert sensed_p.std() == pytest.approx(50.0, rel=0.03)
    assert sensed_v.std() == pytest.approx(0.6, rel=0.03)
    with pytest.raises(RivernavError, match="sigma"):
        Sensing(-0.1)


def test_env_sails_among_fairway_traffic_with_noisy_sensing():
    env = RiverEnv(EnvConfig(traffic=TrafficConfig(model=FairwayTraffic(ferries=2)),
                             sensing=SensingConfig(observation_noise=0.3)))
    assert isinstance(env.traffic, VesselTraffic)
    obs, _ = env.reset(seed=3)
    truth = env.traffic.positions.copy()
    obs2 = env.unwrapped._observe()[0]
    np.testing.assert_array_equal(env.traffic.positions, truth)  # sensing never moves the vessels
    assert not np.array_equal(obs, obs2) or not len(env.nearest_obstacles())  # a fresh noisy look differs
    for _ in range(10):
        obs, _, terminated, truncated, _ = env.step(2)
        if terminated or truncated:
            break
    assert np.isfinite(obs).all()


def test_flat_paper_traffic_with_noise_sets_the_model_and_the_sensing():
    cfg = EnvConfig.from_settings(traffic={"kind": "paper", "observation_noise": 0.1})
    traffic = cfg.traffic.model.build(load_map("achao"), cfg.traffic, 3.0, cfg.episode.clearance_m)
    assert type(traffic) is Traffic and cfg.sensing.observation_noise == 0.1 and cfg == EnvConfig(
        sensing=SensingConfig(observation_noise=0.1))


def test_bad_model_is_one_clear_error():
    with pytest.raises(RivernavError, match="unknown traffic kind 'random'; the traffic models are paper, fairway"):
        traffic_model_from({"kind": "random"})
    with pytest.raises(RivernavError, match="speed_ratio_range"):
        FairwayTraffic(speed_ratio_range=(1.2, 0.3))


def test_fairway_routes_run_along_the_centreline(achao):
    from rivernav.colregs_runs.traffic_runs import fairway_routes

    routes = fairway_routes(achao, [1, 2, 3], route_length=3000.0)
    assert [seed for seed, _, _ in routes] == [1, 2, 3]
    centreline = fairway_centreline(achao, 50.0)
    for _, start, goal in routes:
        assert np.abs(fairway_offsets(np.array([start, goal]), centreline)).max() < 1e-6  # on the line
        assert 2000.0 < np.hypot(*(goal - start)) <= 3000.0 + 1e-6  # bends make it shorter than the arc
    again = fairway_routes(achao, [1, 2, 3], route_length=3000.0)  # same seeds, same episodes
    assert all(np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2]) for a, b in zip(routes, again))


def test_compliance_summary_pools_encounters_per_navigator():
    import pandas as pd

    from rivernav.colregs_runs.traffic_runs import compliance_summary

    episodes = pd.DataFrame({"navigator": ["a", "a", "b"], "success": [True, False, True],
                             "encounters": [3, 1, 0], "compliant": [3, 0, 0], "min_distance": [80.0, 40.0, 90.0],
                             "path_length": [1.0, 3.0, 2.0], "rule9": [True, False, True]})
    table = compliance_summary(episodes).set_index("navigator")
    assert table.loc["a", "success"] == 0.5 and table.loc["a", "compliance"] == 0.75
    assert table.loc["a", "success_lo"] < 0.5 < table.loc["a", "success_hi"]
    assert np.isnan(table.loc["b", "compliance"])  # no encounters: no rate
    assert table.loc["a", "min_distance"] == 40.0 and table.loc["a", "rule9"] == 0.5


def test_a_traffic_model_read_back_as_a_dict_still_works():
    from dataclasses import asdict

    model = traffic_model_from({"kind": "fairway", **asdict(FairwayTraffic(ferries=1))})
    cfg = EnvConfig(traffic=TrafficConfig(model=model))
    traffic = cfg.traffic.model.build(load_map("achao"), cfg.traffic, 3.0, cfg.episode.clearance_m)
    assert isinstance(traffic, VesselTraffic) and traffic.model == FairwayTraffic(ferries=1)
    assert traffic_model_from(None) == PaperTraffic()
    with pytest.raises(RivernavError, match="TrafficConfig.model must be a traffic model"):
        TrafficConfig(model="fairway")
