"""The env's configs by concern, the flat settings that sweeps and profiles use, and the traffic-model protocol."""

import json
import re
from dataclasses import fields
from pathlib import Path

import pandas as pd
import pytest

from rivernav.env import EnvConfig, RiverEnv, SensingConfig, TrafficConfig, WorldConfig
from rivernav.env.config import CONCERNS, FLAT_SETTINGS
from rivernav.env.observation import N_OBSERVED_OBSTACLES, N_WAYPOINTS, OBS_DIM, SLICES
from rivernav.env.traffic import PaperTraffic, traffic_model_from, traffic_models
from rivernav.env.vessel_traffic import FairwayTraffic
from rivernav.errors import RivernavError
from rivernav.maps import load_map

ROOT = Path(__file__).resolve().parents[1]


def test_every_concern_field_has_exactly_one_flat_setting():
    """Each setting of the world, traffic, sensing and episode has one flat key (the reward constants of Eqs. 6-8
    are RewardConfig's alone, as before: only its caution radius and COLREG term are env settings)."""
    targets = sorted(FLAT_SETTINGS.values())
    assert len(targets) == len(set(targets))
    reachable = {(concern, f.name) for concern, kind in CONCERNS.items() for f in fields(kind)
                 if concern != "reward" or f.name in ("caution_radius_m", "colregs_breach")}
    assert set(targets) == reachable


def test_flat_settings_land_in_their_concern():
    config = EnvConfig.from_settings(map_name="river_bend", mean_current=1.0, n_obstacles=40, sensor_range=400.0,
                                     colregs_reward=-1.0, clearance=20.0, dt=4.0)
    assert config.world == WorldConfig(map_name="river_bend", mean_current_m_s=1.0, step_s=4.0)
    assert config.traffic == TrafficConfig(n_obstacles=40)
    assert config.sensing == SensingConfig(sensor_range_m=400.0)
    assert config.reward.colregs_breach == -1.0 and config.episode.clearance_m == 20.0
    assert config.with_settings(n_obstacles=3).traffic.n_obstacles == 3 and config.traffic.n_obstacles == 40


def test_a_flat_traffic_dict_sets_the_model_and_its_sensing_keys_set_the_sensing():
    noisy = EnvConfig.from_settings(traffic={"kind": "paper", "observation_noise": 0.1, "tracking": True})
    assert noisy == EnvConfig(sensing=SensingConfig(observation_noise=0.1, tracking=True))
    fairway = EnvConfig.from_settings(traffic={"kind": "fairway", "ferries": 2})
    assert fairway.traffic.model == FairwayTraffic(ferries=2) and fairway.sensing == SensingConfig()
    assert EnvConfig.from_settings(traffic={}).traffic.model == FairwayTraffic()  # a dict without kind: fairway


def test_unknown_or_misplaced_settings_are_one_clear_error():
    with pytest.raises(RivernavError, match=r"unknown env setting\(s\) \['vessels'\]"):
        EnvConfig.from_settings(vessels=3)
    with pytest.raises(RivernavError, match="EnvConfig.world must be a WorldConfig"):
        EnvConfig(world={"map_name": "achao"})
    with pytest.raises(RivernavError, match="unknown traffic kind 'ships'"):
        traffic_model_from({"kind": "ships"})
    with pytest.raises(RivernavError, match="caution_radius_m must be >= WorldConfig.safe_radius_m"):
        EnvConfig.from_settings(caution_radius=40.0)


def test_every_shipped_sweep_condition_still_builds_its_configs():
    from rivernav.study.episode_sweeps import SETTINGS, split_settings

    seen = 0
    for table in sorted((ROOT / "data" / "sweeps").glob("*.csv")):
        frame = pd.read_csv(table)
        keys = [c for c in frame.columns if c in SETTINGS]
        for row in frame[keys].drop_duplicates().to_dict("records"):
            condition = {k: (json.loads(v) if k == "traffic" else v) for k, v in row.items() if not pd.isna(v)}
            name, env, _ = split_settings(condition)
            seen += 1
            assert env.traffic.n_obstacles == condition.get("n_obstacles", 10), table.name
            if "traffic" in condition:
                assert env.traffic.model.kind == condition["traffic"]["kind"]
                assert env.sensing.observation_noise == condition["traffic"].get("observation_noise", 0.0)
    assert seen >= 10


def test_the_paper_fixed_counts_are_constants_of_the_observation():
    assert 2 * N_WAYPOINTS == SLICES["waypoints"].stop - SLICES["waypoints"].start
    assert 4 * N_OBSERVED_OBSTACLES == SLICES["obstacles"].stop - SLICES["obstacles"].start
    assert OBS_DIM == 36 and not {"n_waypoints", "n_observed_obstacles"} & set(FLAT_SETTINGS)


@pytest.mark.parametrize("kind", sorted(traffic_models()))
def test_every_traffic_model_builds_traffic_with_the_protocol(kind):
    model = traffic_models()[kind]()
    assert model.kind == kind and isinstance(model.keeps_to_fairway, bool) and hash(model) == hash(type(model)())
    traffic = model.build(load_map("river_bend"), TrafficConfig(n_obstacles=3), 3.0, 50.0)
    for name in ("spawn", "place", "step", "roles", "state"):
        assert callable(getattr(traffic, name)), (kind, name)
    assert (traffic.fairway is not None) == model.keeps_to_fairway


def test_the_env_builds_its_traffic_from_the_model_and_senses_through_the_sensing_config():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(model=FairwayTraffic()),
                             sensing=SensingConfig(observation_noise=0.2)))
    assert type(env.traffic).__name__ == "VesselTraffic" and env.sensor.sensing.sigma == 0.2
    assert type(RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"))).traffic).__name__ == "Traffic"
    assert PaperTraffic().kind == "paper"


def test_no_package_outside_env_switches_on_the_traffic_model():
    switch = re.compile(r"isinstance\([^)]*Traffic|\.kind\s*==\s*[\"'](paper|fairway)")
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "rivernav").rglob("*.py")
                 if p.parent.name != "env" and switch.search(p.read_text())]
    assert offenders == []
