"""Speed as a manoeuvre: `WorldConfig.speed_levels` and the heading x speed action encoding.

The default (one level) must reproduce, bit for bit, the observation and reward sequence recorded from
the env before speed levels existed (`tests/fixtures/env_default_run.npz`, made by `record_run` below
on river_bend: the paper's traffic, seed 3, and vessel-like traffic, seed 0).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv, TrafficConfig, WaypointFollower, WorldConfig, action_index
from rivernav.env.actions import N_ACTIONS, decode_action
from rivernav.env.vessel_traffic import FairwayTraffic
from rivernav.errors import RivernavError

FIXTURE = Path(__file__).parent / "fixtures" / "env_default_run.npz"
RECORDED = (("paper", {}, 3), ("vessel", {"traffic": FairwayTraffic()}, 0))
LEVELS = (1.0, 0.5, 0.0)
STILL = dict(map_name="river_bend", mean_current=0.0, n_obstacles=0)
# A 200 m leg due north in mid-channel of river_bend (as tests/test_env.py's LEG).
LEG = np.array([(1200.0, 500.0), (1200.0, 700.0)])


def record_run(config: EnvConfig, seed: int, n_steps: int = 400, rng_seed: int = 1):
    """(observations, rewards, energies, positions) of a waypoint follower with 10 % random heading actions."""
    env = RiverEnv(config)
    obs, _ = env.reset(seed=seed)
    rng, follow = np.random.default_rng(rng_seed), WaypointFollower(config.world.heading_step_rad)
    obs_seq, rewards, energy, positions = [obs], [], [], [env.position.copy()]
    for _ in range(n_steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(0, 5)) if rng.random() < 0.1 else follow(obs))
        obs_seq.append(obs)
        rewards.append(r)
        energy.append(info["energy_used"])
        positions.append(env.position.copy())
        if term or trunc:
            break
    return np.array(obs_seq), np.array(rewards), np.array(energy), np.array(positions)


@pytest.mark.parametrize("levels", [None, LEVELS])
@pytest.mark.parametrize(("name", "extra", "seed"), RECORDED)
def test_full_speed_actions_reproduce_the_recorded_default_run(levels, name, extra, seed):
    """Default config, and a three-level config driven by actions 0-4: the recorded run, bit for bit."""
    config = EnvConfig.from_settings(map_name="river_bend", **extra,
                                     **({} if levels is None else {"speed_levels": levels}))
    recorded = np.load(FIXTURE)
    for key, value in zip(("obs", "rewards", "energy", "positions"), record_run(config, seed), strict=True):
        np.testing.assert_array_equal(value, recorded[f"{name}_{key}"], err_msg=f"{name} {key}")


def test_action_space_size():
    assert RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"))).action_space.n == 5
    assert RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", speed_levels=LEVELS))).action_space.n == 15
    assert RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", speed_levels=(1.0, 0.25)))).action_space.n == 10


def test_action_encoding():
    assert [action_index(t) for t in (-2, -1, 0, 1, 2)] == [0, 1, 2, 3, 4]  # the paper's actions
    assert action_index(0, 1) == 7 and action_index(-2, 2) == 10 and action_index(2, 2) == 14
    for a in range(15):
        turn, level = decode_action(a, 3)
        assert action_index(turn, level) == a
    env = RiverEnv(EnvConfig.from_settings(**STILL, speed_levels=LEVELS))
    assert env.action_for(0, 0.5) == 7 and env.action_for(1, 0.0) == 13 and env.action_for(-1) == 1
    with pytest.raises(RivernavError, match="not one of this env's"):
        env.action_for(0, 0.3)
    for bad in (3, -3, 0.5, None):
        with pytest.raises(RivernavError, match="turn must be"):
            action_index(bad)
    with pytest.raises(RivernavError, match="speed_index"):
        action_index(0, -1)


def test_out_of_range_actions_refused():
    default = RiverEnv(EnvConfig.from_settings(**STILL))
    default.reset(seed=0)
    with pytest.raises(RivernavError, match=r"0\.\.4"):
        default.step(5)
    env = RiverEnv(EnvConfig.from_settings(**STILL, speed_levels=LEVELS))
    env.reset(seed=0)
    env.step(14)
    for bad in (15, -1, 2.5, "1"):
        with pytest.raises(RivernavError, match=r"0\.\.14"):
            env.step(bad)


def _sail(levels, speed_level, n_steps=4):
    """Distance (m) and energy (J) after n straight steps at `speed_level` on the still-water leg."""
    env = RiverEnv(EnvConfig.from_settings(**STILL, speed_levels=levels))
    env.reset(options={"path": LEG})
    start = env.position.copy()
    for _ in range(n_steps):
        env.step(env.action_for(0, speed_level))
    assert env.speed_level == speed_level
    assert env.speed_through_water == speed_level * env.speed
    return math.hypot(*(env.position - start)), env.energy_used, env


def test_slowing_to_half_speed_halves_the_distance_sailed():
    full, _, env = _sail(LEVELS, 1.0)
    half, energy, _ = _sail(LEVELS, 0.5)
    assert full == pytest.approx(4 * env.speed * env.config.world.step_s, rel=1e-12)
    assert half == pytest.approx(full / 2, rel=1e-12)
    # Energy per step follows the speed: the VesselModel's power at 1.5 m/s for dt, four times.
    assert energy == pytest.approx(4 * float(env.vessel.power(0.5 * env.speed)) * env.config.world.step_s, rel=1e-12)
    assert energy < 0.25 * 4 * float(env.vessel.power(env.speed)) * env.config.world.step_s  # power: faster than V^2


def test_stop_holds_position_in_still_water_and_still_turns():
    env = RiverEnv(EnvConfig.from_settings(**STILL, speed_levels=LEVELS))
    env.reset(options={"path": LEG})
    start, heading = env.position.copy(), env.heading
    for _ in range(3):
        _, _, term, trunc, info = env.step(env.action_for(1, 0.0))
        assert not (term or trunc)
    np.testing.assert_array_equal(env.position, start)
    assert info["energy_used"] == 0.0
    assert env.heading == pytest.approx(heading + 3 * env.config.world.heading_step_rad)
    env.step(env.action_for(0, 1.0))  # full speed again at once (no surge lag in the kinematic model)
    assert math.hypot(*(env.position - start)) == pytest.approx(env.speed * env.config.world.step_s)


def test_a_stopped_vessel_drifts_with_the_current():
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", speed_levels=LEVELS),
                             traffic=TrafficConfig(n_obstacles=0)))
    env.reset(options={"path": LEG})
    before = env.position.copy()
    env.step(env.action_for(0, 0.0))
    drift = (env.position - before) / env.config.world.step_s
    np.testing.assert_allclose(drift, env.current_at(*before), rtol=1e-12)
    assert np.hypot(*drift) > 0.1


def test_reset_restores_full_speed():
    env = RiverEnv(EnvConfig.from_settings(**STILL, speed_levels=LEVELS))
    env.reset(options={"path": LEG})
    env.step(env.action_for(0, 0.5))
    env.reset(options={"path": LEG})
    assert env.speed_level == 1.0
    assert env.energy_per_step == float(env.vessel.power(env.speed)) * env.config.world.step_s


@pytest.mark.parametrize("bad", [(), [], (0.5, 1.0), (1.0, 1.2), (1.0, -0.1), (1.0, math.nan), (1.0, 1.0),
                                 (True,), (1.0, "0.5"), 1.0, "1.0", None])
def test_bad_speed_levels_refused(bad):
    with pytest.raises(RivernavError, match="speed_levels"):
        EnvConfig(world=WorldConfig(speed_levels=bad))


def test_speed_levels_from_a_list_are_the_same_levels():
    """A sweep's JSON settings give a list: the config keeps the same levels as a tuple (and stays hashable)."""
    config = EnvConfig(world=WorldConfig(map_name="river_bend", speed_levels=[1.0, 0.5, 0]))
    same = EnvConfig(world=WorldConfig(map_name="river_bend", speed_levels=(1.0, 0.5, 0.0)))
    assert config.world.speed_levels == (1.0, 0.5, 0.0) and hash(config) == hash(same)


def test_n_actions_is_the_paper_count():
    assert N_ACTIONS == 5
