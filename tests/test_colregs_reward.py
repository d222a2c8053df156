"""The COLREG compliance reward term (rivernav.colregs.reward, RewardConfig.colregs_breach): a port turn or
holding course in a head-on or crossing give-way is penalised, a starboard turn is not, and the term is
absent (the paper's reward unchanged) when it is off."""

from __future__ import annotations

import numpy as np
import pytest

from rivernav.colregs.reward import breaches_duty, starboard_duty
from rivernav.env import ACTION_TURNS, EnvConfig, RewardConfig, RiverEnv, TrafficConfig, WorldConfig
from rivernav.errors import RivernavError
from rivernav.scenarios import open_water

PORT, AHEAD, STARBOARD = (int(np.flatnonzero(ACTION_TURNS == t)[0]) for t in (1, 0, -1))
EAST = np.array([3.0, 0.0])
RISK = 150.0


def test_head_on_port_turn_breaches_starboard_turn_does_not():
    duty = starboard_duty((0, 0), 0.0, EAST, [(400, 0)], [(-3, 0)], RISK)
    assert duty.tolist() == [True]
    assert breaches_duty(duty, +1) and breaches_duty(duty, 0)  # port turn; holding course into the risk
    assert not breaches_duty(duty, -1)  # starboard turn


@pytest.mark.parametrize("target, velocity, expected", [
    ((300, -300), (0, 3), True),  # crossing from starboard: we give way
    ((300, 300), (0, -3), False),  # crossing from port: we stand on, no duty to turn
    ((200, 0), (1, 0), False),  # we overtake: Rule 13 allows either side
    ((400, 400), (-3, 0), False),  # head-on courses, but passing 400 m apart: no risk of collision
    ((-400, 0), (-3, 0), False),  # astern and opening: TCPA <= 0
    ((400, 0), (0, 0), False),  # stopped: no course to read an aspect from
])
def test_duty_only_for_head_on_and_give_way_on_a_collision_risk(target, velocity, expected):
    assert starboard_duty((0, 0), 0.0, EAST, [target], [velocity], RISK).tolist() == [expected]


def test_no_targets_no_duty():
    duty = starboard_duty((0, 0), 0.0, EAST, np.empty((0, 2)), np.empty((0, 2)), RISK)
    assert duty.shape == (0,) and not breaches_duty(duty, 0)


def head_on_env(colregs_reward: float) -> RiverEnv:
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name=open_water(3000.0, 25.0)),
                             traffic=TrafficConfig(n_obstacles=0), reward=RewardConfig(colregs_breach=colregs_reward)))
    env.reset(seed=0, options={"start": (500.0, 1500.0), "goal": (2500.0, 1500.0), "heading": 0.0,
                               "traffic": {"positions": [(900.0, 1500.0)], "velocities": [(-1.5, 0.0)],
                                           "redraw": False}})
    return env


@pytest.mark.parametrize("action, penalised", [(PORT, True), (AHEAD, True), (STARBOARD, False)])
def test_env_pays_the_term_for_a_port_turn_in_a_head_on(action, penalised):
    env = head_on_env(-1.0)
    _, reward, _, _, info = env.step(action)
    assert info["reward_terms"]["colregs"] == (-1.0 if penalised else 0.0)
    assert reward == pytest.approx(sum(info["reward_terms"].values()))


def test_term_is_absent_when_off_and_rewards_are_otherwise_equal():
    on, off = head_on_env(-1.0), head_on_env(0.0)
    _, r_on, _, _, i_on = on.step(PORT)
    _, r_off, _, _, i_off = off.step(PORT)
    assert "colregs" not in i_off["reward_terms"]
    assert r_on == pytest.approx(r_off - 1.0)


@pytest.mark.parametrize("value", [0.5, float("nan")])
def test_a_positive_or_nan_term_is_refused(value):
    with pytest.raises(RivernavError, match="colregs_breach"):
        EnvConfig(reward=RewardConfig(colregs_breach=value))
