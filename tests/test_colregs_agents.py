"""Two agents side by side under the COLREG checks (rivernav.colregs_runs.agents): the navigators' names and
fusions, the summaries' rates (pooled over encounters, not averaged over cases), and one real Imazu run."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rivernav.colregs_runs.agents import (
    SUMMARY_COLUMNS,
    agent_navigators,
    compare_agents,
    duty_breaches,
    imazu_summary,
    labelled,
    split_name,
    summary_table,
)
from rivernav.colregs_runs.imazu import imazu_env
from rivernav.colregs_runs.navigation import RuleAwareFusion
from rivernav.dqn import DQNAgent
from rivernav.env import ACTION_TURNS, N_ACTIONS, OBS_DIM, EnvConfig, RiverEnv, TrafficConfig, WorldConfig
from rivernav.errors import RivernavError
from rivernav.scenarios import open_water
from rivernav.study.profiles import shipped_agent_path


@pytest.fixture(scope="module")
def env():
    return imazu_env()


def test_every_agent_gets_every_kind_of_navigator(env):
    agents = {"a": DQNAgent(OBS_DIM, N_ACTIONS, seed=0), "b": DQNAgent(OBS_DIM, N_ACTIONS, seed=1)}
    navs = agent_navigators(agents, env)
    assert list(navs) == ["a / hybrid", "a / rule-aware hybrid", "b / hybrid", "b / rule-aware hybrid"]
    assert isinstance(navs["b / rule-aware hybrid"].policy, RuleAwareFusion)
    assert not isinstance(navs["b / hybrid"].policy, RuleAwareFusion)
    assert all(nav.env is env for nav in navs.values())


def test_an_unknown_kind_is_refused_with_the_choices(env):
    with pytest.raises(RivernavError, match="rule-aware hybrid"):
        agent_navigators({"a": DQNAgent(OBS_DIM, N_ACTIONS)}, env, kinds=("DQN-only",))


def test_imazu_summary_pools_encounters_over_cases():
    summary = pd.DataFrame({"navigator": ["x / hybrid"] * 2, "case": [1, 2], "success": [True, False],
                            "min_distance": [80.0, 20.0], "encounters": [1, 3], "compliant": [1, 0],
                            "path_length": [100.0, 300.0]})
    (row,) = imazu_summary(summary).to_dict("records")
    assert row["episodes"] == 2 and row["success"] == 0.5 and row["encounters"] == 4
    assert row["compliance"] == 0.25  # 1 of 4 encounters, not the mean of the cases' 100 % and 0 %
    assert row["min_distance"] == 20.0 and row["path_length"] == 200.0


def test_split_name_separates_agent_and_navigator():
    table = split_name(pd.DataFrame({"navigator": ["colregs / rule-aware hybrid", "paper / hybrid"]}))
    assert table.agent.tolist() == ["colregs", "paper"]
    assert table.navigator.tolist() == ["rule-aware hybrid", "hybrid"]


def test_labelled_keeps_the_kinds_and_names_them_for_the_agent():
    table = labelled(pd.DataFrame({"navigator": ["hybrid", "DQN-only", "rule-aware hybrid"], "seed": [0, 0, 0]}),
                     "paper")
    assert table.navigator.tolist() == ["paper / hybrid", "paper / rule-aware hybrid"]


def test_summary_table_puts_imazu_and_fairway_side_by_side():
    imazu = pd.DataFrame({"navigator": ["p / hybrid"], "case": [1], "success": [True], "min_distance": [80.0],
                          "encounters": [2], "compliant": [1], "path_length": [100.0]})
    fairway = pd.DataFrame({"navigator": ["p / hybrid"] * 2, "seed": [0, 1], "success": [True, True],
                            "min_distance": [70.0, 90.0], "encounters": [1, 1], "compliant": [1, 1],
                            "path_length": [3000.0, 3100.0]})
    table = summary_table(imazu, fairway)
    assert table.test.tolist() == ["Imazu", "fairway traffic"] and list(table.columns) == SUMMARY_COLUMNS
    assert table.compliance.tolist() == [0.5, 1.0] and table.path_length.tolist() == [100.0, 3050.0]


def test_nothing_to_run_gives_an_empty_table():
    table, raw = compare_agents({"a": DQNAgent(OBS_DIM, N_ACTIONS)}, [], 0)
    assert list(table.columns) == SUMMARY_COLUMNS and len(table) == 0 and raw == {}


def test_one_imazu_case_with_the_shipped_agent():
    table, raw = compare_agents({"paper": DQNAgent.load(shipped_agent_path())}, [1], 0, kinds=("hybrid",))
    (row,) = table.to_dict("records")
    assert (row["test"], row["agent"], row["navigator"], row["episodes"]) == ("Imazu", "paper", "hybrid", 1)
    (case,) = raw["imazu"].to_dict("records")
    assert row["success"] == float(case["success"]) and row["encounters"] == case["encounters"]
    assert np.isclose(row["path_length"], case["path_length"])


HEAD_ON = {"start": (500.0, 1500.0), "goal": (2500.0, 1500.0), "heading": 0.0,
           "traffic": {"positions": [(1100.0, 1500.0)], "velocities": [(-1.5, 0.0)], "redraw": False}}


@pytest.mark.parametrize("turn, all_breach", [(1, True), (-1, False)])
def test_duty_breaches_counts_the_steps_that_do_not_turn_to_starboard(turn, all_breach):
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name=open_water(3000.0, 25.0)),
                             traffic=TrafficConfig(n_obstacles=0)))
    action = int(np.flatnonzero(ACTION_TURNS == turn)[0])
    (row,) = duty_breaches(lambda obs: action, env, [0], options=HEAD_ON).to_dict("records")
    assert row["duty_steps"] >= 1  # the head-on is a duty from the first step
    assert row["breaches"] == (row["duty_steps"] if all_breach else 0)
