"""The dynamics ladder (`rivernav.env.dynamics`, `mmg`, `manoeuvres`): standard manoeuvres, autopilot, env hook.

References (see the module docstrings for the sources):
- MMG KVLCC2 at the free-running tests' propeller setting: every published manoeuvre of the same
  coefficients (`mmg.PUBLISHED["mmg"]`, Yasukawa & Yoshimura 2015: +-35 degree turns, +-10/10 and +-20/20
  zig-zags) within `PUBLISHED_TOLERANCE`; IMO MSC.137(76)'s criteria hold. At the env's propeller setting
  (thrust balancing the hull at the commanded speed) the values are pinned (`ENV_PINNED`, regression).
- Nomoto rung: its K', T' and neutral rudder angle are fitted to the published +35 degree turn and +10/10
  zig-zag (scripts/fit_nomoto.py): those within `PUBLISHED_TOLERANCE`; of the unfitted manoeuvres the -35
  degree turn and the -10/10 second overshoot are within it too (the -10/10 first is 16 % high), and the
  20/20 zig-zag's overshoots are a linear yaw model's known excess (asserted as such).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rivernav.env import EnvConfig, RiverEnv, WorldConfig, dynamics, manoeuvres, mmg
from rivernav.errors import RivernavError

FINE_S = 0.05  # s, manoeuvre sub-step at 45.5 m (converged: advance within 0.05 % of a 0.02 s run)
PUBLISHED_TOLERANCE = 0.10  # relative: issue 23's "within 10 % of the published figures"
PIN_TOLERANCE = 0.01  # relative: a regression pin of the env-setting manoeuvres
ENV_SUBSTEP_TOLERANCE = 0.03  # relative: the env's 1 s sub-steps against FINE_S (turning indices)
ENV_PINNED = {"advance": 3.079, "tactical_diameter": 3.118, "os10": (4.948, 13.59), "os20": (10.51, 15.66)}
# IMO MSC.137(76) sec. 5: advance <= 4.5 L, tactical diameter <= 5 L; 10/10 overshoots for L/V >= 30 s
# (the KVLCC2: 320 m at 15.5 kn, L/V = 40 s): first <= 20 deg, second <= 40 deg; 20/20 first <= 25 deg.
IMO = {"advance": 4.5, "tactical_diameter": 5.0, "os10": (20.0, 40.0), "os20_first": 25.0}


@pytest.fixture(scope="module")
def ships():
    ships = {name: dynamics.make_dynamics(name, 3.0) for name in ("mmg", "nomoto")}
    ships["test"] = dynamics.MMGShip(ships["mmg"].ship, propeller="test")
    return ships


@pytest.fixture(scope="module")
def mmg_turn(ships):
    return manoeuvres.turning_indices(manoeuvres.turning_circle(ships["mmg"], step=FINE_S))


def _indices(model, manoeuvre: str) -> tuple[float, float]:
    """(advance, tactical diameter) of "turn+35"/"turn-35", (first, second overshoot) of "zigzag+10" etc."""
    kind, angle = manoeuvre[:-3], float(manoeuvre[-3:])
    if kind == "turn":
        got = manoeuvres.turning_indices(manoeuvres.turning_circle(model, math.radians(angle), step=FINE_S))
        return got["advance"], got["tactical_diameter"]
    return manoeuvres.overshoots(manoeuvres.zigzag(model, angle, step=FINE_S), angle)


def test_froude_scaled_length_and_steady_run():
    assert mmg.froude_length(3.0) == pytest.approx(45.51, abs=0.01)  # 3 m/s at Fn 0.142
    ship = mmg.Ship(mmg.froude_length(3.0))
    assert ship.service_speed == pytest.approx(3.0)
    n = ship.propeller_rps(3.0)
    du, dv, dr = ship.accelerations(3.0, 0.0, 0.0, 0.0, n)  # the propeller balances the hull at service speed
    assert abs(du) < 1e-12 and dv == 0.0 and dr == 0.0
    assert ship.propeller_rps(1.5) == pytest.approx(n / 2)
    assert ship.accelerations(3.0, 0.0, 0.0, 0.0, 0.0)[0] < 0  # no thrust: the hull slows
    model = mmg.Ship(7.0)  # the KVLCC2 model's self-propulsion point at 1.18 m/s, ~11.8 rps
    assert model.propeller_rps(model.service_speed) == pytest.approx(11.83, abs=0.01)


@pytest.mark.parametrize("manoeuvre", sorted(mmg.PUBLISHED["mmg"]))
def test_mmg_matches_the_published_kvlcc2_manoeuvres(ships, manoeuvre):
    got = _indices(ships["test"], manoeuvre)
    np.testing.assert_allclose(got, mmg.PUBLISHED["mmg"][manoeuvre], rtol=PUBLISHED_TOLERANCE)
    if manoeuvre.startswith("turn"):
        assert got[0] <= IMO["advance"] and got[1] <= IMO["tactical_diameter"]
    elif manoeuvre.endswith("10"):
        assert got[0] <= IMO["os10"][0] and got[1] <= IMO["os10"][1]
    else:
        assert got[0] <= IMO["os20_first"]


def test_mmg_at_the_env_propeller_setting(ships, mmg_turn):
    """The env's propeller holds the speed (18 % more revolutions than the tests'): a tighter, pinned turn."""
    for key in ("advance", "tactical_diameter"):
        assert mmg_turn[key] == pytest.approx(ENV_PINNED[key], rel=PIN_TOLERANCE)
    np.testing.assert_allclose(_indices(ships["mmg"], "zigzag+10"), ENV_PINNED["os10"], rtol=PIN_TOLERANCE)
    np.testing.assert_allclose(_indices(ships["mmg"], "zigzag+20"), ENV_PINNED["os20"], rtol=PIN_TOLERANCE)
    assert ships["test"].rps_per_speed == pytest.approx(0.844 * ships["mmg"].rps_per_speed, rel=1e-3)


def test_manoeuvres_do_not_depend_on_ship_length(mmg_turn):
    """Froude scaling: the 7 m model and the 45.5 m ship turn alike in ship lengths."""
    model = dynamics.MMGShip(mmg.Ship(mmg.MODEL_LENGTH))
    step = FINE_S * math.sqrt(mmg.MODEL_LENGTH / mmg.froude_length(3.0))
    got = manoeuvres.turning_indices(manoeuvres.turning_circle(model, step=step))
    for key, value in mmg_turn.items():
        assert got[key] == pytest.approx(value, rel=1e-9)


def test_env_substeps_keep_the_turning_circle(ships, mmg_turn):
    coarse = manoeuvres.turning_indices(manoeuvres.turning_circle(ships["mmg"]))  # the env's sub-step
    for key in ("advance", "tactical_diameter"):
        assert coarse[key] == pytest.approx(mmg_turn[key], rel=ENV_SUBSTEP_TOLERANCE)


def test_nomoto_matches_the_published_kvlcc2_where_a_first_order_model_can(ships):
    published = mmg.PUBLISHED["mmg"]
    for fitted in ("turn+35", "zigzag+10"):  # the fit's targets, both overshoots among them
        np.testing.assert_allclose(_indices(ships["nomoto"], fitted), published[fitted], rtol=PUBLISHED_TOLERANCE)
    # Not fitted: the port turn (the neutral rudder angle makes it the tighter one, as published) and the
    # port-first zig-zag's second overshoot (its first is 16 % high: the model's port swing is the larger).
    port = _indices(ships["nomoto"], "turn-35")
    np.testing.assert_allclose(port, published["turn-35"], rtol=PUBLISHED_TOLERANCE)
    assert port[1] < _indices(ships["nomoto"], "turn+35")[1]
    assert _indices(ships["nomoto"], "zigzag-10")[1] == pytest.approx(published["zigzag-10"][1],
                                                                     rel=PUBLISHED_TOLERANCE)
    # The shortfall: a linear yaw model overshoots the tanker's 20/20 zig-zag (its yaw rate grows with the
    # rudder angle; the tanker's nonlinear damping limits it).
    assert _indices(ships["nomoto"], "zigzag+20")[1] > 1.3 * published["zigzag+20"][1]


@pytest.mark.parametrize("name", ["mmg", "nomoto"])
def test_autopilot_takes_a_new_heading_within_the_rudder_limits(ships, name):
    ship = ships[name]
    ship.reset(math.pi / 2, 3.0)
    target, headings, rudders = 15.0, [], []
    for _ in range(120):
        heading, *_ = ship.advance(math.radians(90.0 - target), 3.0, 1.0)
        headings.append(90.0 - math.degrees(heading))
        rudders.append(ship.delta)
    headings, rudders = np.array(headings), np.array(rudders)
    assert headings.max() < target + 1.0  # overshoot under a degree
    settled = np.flatnonzero(np.abs(headings - target) > 1.0).max() + 1  # s until within a degree for good
    assert settled * 3.0 / ship.length < 5.0  # within five ship lengths of travel
    assert np.abs(rudders).max() <= dynamics.MAX_RUDDER + 1e-12
    assert np.abs(np.diff(rudders)).max() <= ship.rudder_rate * 1.0 + 1e-12  # rate-limited, per second
    assert ship.rudder_rate == pytest.approx(math.radians(2.32) * math.sqrt(320.0 / ship.length))


@pytest.mark.parametrize("name", ["mmg", "nomoto"])
def test_surge_lag_to_half_speed(ships, name):
    ship = ships[name]
    ship.reset(math.pi / 2, 3.0)
    speeds = []
    for _ in range(1000):
        ship.advance(math.pi / 2, 1.5, 1.0)
        speeds.append(ship.speed)
    speeds = np.array(speeds)
    reached = (np.argmax(speeds <= 3.0 - 0.632 * 1.5) + 1) * 3.0 / ship.length  # the 63 % time, in L / U
    assert reached == pytest.approx(dynamics.NOMOTO_SURGE_T, rel=0.05)  # the Nomoto lag is the MMG's
    assert speeds[-1] == pytest.approx(1.5, rel=0.02)


def test_env_on_each_rung_turns_slower_than_kinematic_and_stop_coasts():
    still = dict(map_name="river_bend", mean_current=0.0, n_obstacles=0, speed_levels=(1.0, 0.0))
    leg = {"path": np.array([(1200.0, 500.0), (1200.0, 700.0)])}
    turned = {}
    for name in dynamics.DYNAMICS:
        env = RiverEnv(EnvConfig.from_settings(**still, dynamics=name))
        env.reset(options=leg)
        start_heading = env.heading
        env.step(env.action_for(2))
        turned[name] = math.degrees(env.heading - start_heading)
        env.reset(options=leg)
        start = env.position.copy()
        for _ in range(3):
            _, _, _, _, info = env.step(env.action_for(0, 0.0))
        coasted = math.hypot(*(env.position - start))
        assert env.speed_level == 0.0
        assert info["energy_used"] == 0.0  # the engine is stopped on every rung
        if name == "kinematic":
            assert coasted == 0.0
        else:  # the hull's inertia carries it on, slowing
            assert 0.3 * 15 * 3 < coasted < 15 * 3 and 0.0 < env.speed_through_water < 3.0
    assert turned["kinematic"] == pytest.approx(30.0)
    assert 0.2 < turned["mmg"] < 10.0 and 0.2 < turned["nomoto"] < 10.0  # the ship's yaw lag


def test_env_episode_runs_on_each_rung_and_kinematic_is_built_without_a_model():
    assert RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"))).dynamics is None
    for name in ("nomoto", "mmg"):
        env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend", dynamics=name)))
        obs, _ = env.reset(seed=3)
        for _ in range(20):
            obs, reward, term, trunc, info = env.step(2)
            assert np.isfinite(obs).all() and np.isfinite(reward)
            if term or trunc:
                break
        assert info["energy_used"] > 0


@pytest.mark.parametrize("bad", ["MMG", "fossen", "", None, 1])
def test_bad_dynamics_refused(bad):
    with pytest.raises(RivernavError, match="WorldConfig.dynamics"):
        EnvConfig(world=WorldConfig(dynamics=bad))
