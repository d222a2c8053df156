"""The navigator registry: every entry builds a `Navigator` with the settings it is given, the DQN only where
one steers, and a new entry is sweepable with no other change."""

from __future__ import annotations

import pytest

from rivernav.errors import RivernavError
from rivernav.hybrid import HybridNavigator, NavigatorConfig, RouteFusion
from rivernav.navigation import (
    COMPARED,
    NAVIGATORS,
    Navigator,
    NavigatorEntry,
    describe,
    in_registry_order,
    make_navigator,
    names,
    navigator_entry,
)


@pytest.fixture(scope="module")
def agent():
    from rivernav.dqn import DQNAgent
    from rivernav.study.profiles import shipped_agent_path

    return DQNAgent.load(shipped_agent_path())


@pytest.fixture(scope="module")
def env():
    from rivernav.env import RiverEnv

    return RiverEnv()


def test_every_entry_builds_a_navigator_on_the_env_with_the_config_given(agent, env):
    config = NavigatorConfig(plan_batches=7, vessel_stop_radii=2.0)
    for name in names():
        nav = make_navigator(name, agent, env, config=config)
        assert isinstance(nav, Navigator) and nav.env is env, name
        changed = {"vessel_stop_radii": 0.0, "land_stop_m": 0.0} if name == "hybrid-unshielded" else {}
        assert nav.config == NavigatorConfig(plan_batches=7, vessel_stop_radii=changed.get("vessel_stop_radii", 2.0),
                                             land_stop_m=changed.get("land_stop_m", 60.0)), name
    assert isinstance(make_navigator("hybrid", agent, env).policy, RouteFusion)
    assert not make_navigator("DQN-only", agent, env).use_path and make_navigator("DQN-route", agent, env).use_path
    rule = make_navigator("rule-aware hybrid", agent, env)  # the shown name works as the key does
    assert type(rule.policy).__name__ == "RuleAwareFusion" and isinstance(rule.policy.base, RouteFusion)


def test_the_planner_halves_need_no_agent_the_dqn_ones_refuse_none(env):
    for name in names():
        if navigator_entry(name).uses_agent:
            with pytest.raises(RivernavError, match=f"navigator {name!r} steers with a DQN"):
                make_navigator(name, None, env)
        else:
            assert isinstance(make_navigator(name, None, env), HybridNavigator)


def test_names_descriptions_and_order():
    assert names()[:3] == ["hybrid", "planner-only", "DQN-only"] and set(COMPARED) < set(names())
    assert all(describe()[n] and "\n" not in describe()[n] for n in names())
    assert navigator_entry("rule-aware").name == "rule-aware hybrid" and navigator_entry("hybrid").name == "hybrid"
    assert in_registry_order(["DQN-only", "hybrid", "DQN-only"]) == ["hybrid", "DQN-only"]


def test_the_experiments_build_the_names_asked_for_in_registry_order(agent, env):
    from rivernav.study.navigation_runs import navigators

    assert list(navigators(agent, env=env)) == ["hybrid", "planner-only", "DQN-only"]
    assert list(navigators(agent, env=env, names=["rule-aware", "planner-only"])) == ["planner-only", "rule-aware"]


def test_a_sweep_worker_plans_on_one_thread_with_any_navigator(env):
    from rivernav.study.episode_sweeps import _navigator
    from rivernav.study.profiles import shipped_agent_path

    for name in ("planner-only", "rule-aware"):
        planner = _navigator(name, str(shipped_agent_path()), env, NavigatorConfig()).planner(seed=3)
        assert type(planner).__name__ == "MEOBITStar" and planner.workers == 1 and planner.seed == 3
    assert make_navigator("planner-only", None, env).planner(seed=3).workers == 2  # outside a sweep: two threads


def test_a_new_entry_is_one_line_and_every_entry_point_knows_it(monkeypatch, env):
    from rivernav.study.episode_sweeps import EpisodeSweep, split_settings

    def slow_follower(agent, env, **settings):
        return make_navigator("planner-only", agent, env, **settings)

    monkeypatch.setitem(NAVIGATORS, "slow", NavigatorEntry("slow", "a test's navigator", slow_follower,
                                                           uses_agent=False))
    assert split_settings({"navigator": "slow"})[0] == "slow"
    assert EpisodeSweep("new", grid={"navigator": ["hybrid", "slow"]}, episodes=1).size == 2
    assert isinstance(make_navigator("slow", None, env), HybridNavigator)
