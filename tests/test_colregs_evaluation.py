"""The held-out COLREG evaluation's runner: the env it sails in, one graded episode, the summaries."""

import numpy as np
import pandas as pd
import pytest

from rivernav.colregs_runs.evaluation import (
    EVALUATION_SPEED_LEVELS,
    compliance_summary,
    evaluation_env,
    evaluation_navigators,
    rule_rates,
    run_episode,
)
from rivernav.encounters import load_set


@pytest.fixture(scope="module")
def navigators():
    from rivernav.dqn.agent import DQNAgent
    from rivernav.study.profiles import shipped_agent_path

    return evaluation_navigators(DQNAgent.load(shipped_agent_path()), 0.0)


def canonical(number: int):
    """Imazu case `number` as the evaluation set ships it (the canonical cases are its first 22)."""
    return next(s for s in load_set("evaluation") if s.family == "imazu" and s.id.endswith(f"{number - 1:03d}"))


def test_the_env_tracks_senses_with_noise_and_offers_speed_levels():
    env = evaluation_env(0.1)
    assert env.config.world.speed_levels == EVALUATION_SPEED_LEVELS and env.action_space.n == 15
    assert env.config.traffic.obstacle_noise_m == 0.0  # the encounter's traffic moves exactly as scripted
    assert env.config.sensing.tracking and env.config.sensing.observation_noise == 0.1


def test_a_head_on_is_sailed_and_graded_by_both_checkers(navigators):
    row, encounters = run_episode("rule-aware hybrid", navigators["rule-aware hybrid"], canonical(1), 0.0)
    assert row["success"] and row["min_distance"] >= 50.0
    assert row["encounters"] == 1 and row["kit_encounters"] == 1
    (head_on,) = encounters
    assert head_on["encounter"] == "head-on" and head_on["rule14"] is True and head_on["compliant"] is True


def test_the_plain_hybrid_is_graded_by_the_same_rules(navigators):
    row, encounters = run_episode("hybrid", navigators["hybrid"], canonical(1), 0.0)
    assert row["navigator"] == "hybrid" and row["id"] == canonical(1).id
    assert {e["encounter"] for e in encounters} == {"head-on"}
    assert row["compliant"] == sum(e["compliant"] is True for e in encounters)


def test_summaries_count_rates_and_intervals():
    episodes = pd.DataFrame({"navigator": ["a", "a", "b"], "sigma": [0.0, 0.0, 0.0], "success": [True, False, True],
                             "min_distance": [80.0, 20.0, 60.0], "encounters": [2, 1, 1], "compliant": [2, 0, 1],
                             "kit_encounters": [2, 1, 1], "kit_compliant": [2, 1, 1]})
    table = compliance_summary(episodes).set_index("navigator")
    assert table.loc["a", "success"] == 0.5 and table.loc["a", "compliance"] == pytest.approx(2 / 3)
    assert table.loc["a", "min_distance"] == 20.0 and table.loc["a", "kit_compliance"] == 1.0
    assert table.loc["a", "compliance_lo"] < 2 / 3 < table.loc["a", "compliance_hi"]
    encounters = pd.DataFrame({"navigator": ["a", "a"], "sigma": [0.0, 0.0], "encounter": ["head-on"] * 2,
                               "rule14": [True, False], "compliant": [True, False]})
    rates = rule_rates(encounters).set_index("rule")
    assert rates.loc["rule14", "applies"] == 2 and rates.loc["rule14", "pass_rate"] == 0.5
    assert np.isnan(rates.loc["rule15", "pass_rate"])  # never applied
