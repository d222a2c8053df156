"""Two DQN agents side by side under the COLREG checks: the paper's (dqn_achao.pt) and the one trained with
the compliance reward term (profile "colregs", dqn_colregs.pt), each inside the plain hybrid and the
rule-aware hybrid, on the Imazu set and among fairway traffic; success, compliance and path length.
"""

from __future__ import annotations

import pandas as pd

from rivernav.errors import lookup

#: The ways an agent is sailed (`navigator_kinds`): the paper's hybrid fusion, or the rule-aware one.
KINDS = ("hybrid", "rule-aware hybrid")
SUMMARY_COLUMNS = ["test", "agent", "navigator", "episodes", "success", "encounters", "compliance", "min_distance",
                   "path_length"]


def agent_navigators(agents: dict, env, kinds=KINDS) -> dict:
    """'<agent> / <kind>' -> HybridNavigator on `env`, for every agent (label -> DQNAgent) and kind in `kinds`."""
    from rivernav.colregs_runs.navigation import rule_aware_navigator
    from rivernav.hybrid import HybridNavigator

    build = {"hybrid": lambda a: HybridNavigator.from_agent(a, env=env),
             "rule-aware hybrid": lambda a: rule_aware_navigator(a, env=env)}
    makers = [lookup(build, kind, "navigator kind") for kind in kinds]
    return {f"{label} / {kind}": make(agent) for label, agent in agents.items() for kind, make in zip(kinds, makers)}


def split_name(table: pd.DataFrame) -> pd.DataFrame:
    """`table` with its 'navigator' column ('<agent> / <kind>') split into 'agent' and 'navigator'."""
    parts = table.navigator.str.split(" / ", n=1, expand=True)
    return table.assign(agent=parts[0], navigator=parts[1])


def imazu_summary(summary: pd.DataFrame) -> pd.DataFrame:
    """Per navigator, from `run_imazu`'s first table: cases, success rate, encounters, compliance rate, closest
    approach and mean path length (every case, passed or not)."""
    rows = []
    for name, g in summary.groupby("navigator", sort=False):
        enc = int(g.encounters.sum())
        rows.append({"navigator": name, "episodes": len(g), "success": float(g.success.mean()), "encounters": enc,
                     "compliance": g.compliant.sum() / enc if enc else float("nan"),
                     "min_distance": float(g.min_distance.min()), "path_length": float(g.path_length.mean())})
    return pd.DataFrame(rows)


def duty_breaches(policy, env, seeds, options=None) -> pd.DataFrame:
    """`policy` (obs -> action) alone on `env`, one row per seeded episode: outcome, steps, the steps on which it
    was under a duty to turn to starboard (`RiverEnv.colregs_duty`: head-on or crossing give-way on a collision
    risk) and the breaches, those of them it did not turn to starboard on: the colregs profile's reward term
    counted, whatever `env.config.reward.colregs_breach` is."""
    from rivernav.colregs.reward import breaches_duty
    from rivernav.env import ACTION_TURNS

    rows = []
    for seed in seeds:
        obs, info = env.reset(seed=int(seed), options=options)
        duty_steps = breaches = 0
        done = False
        while not done:
            duty, action = env.colregs_duty(), policy(obs)
            duty_steps += bool(duty.any())
            breaches += breaches_duty(duty, int(ACTION_TURNS[action]))
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        rows.append({"seed": int(seed), "outcome": info["outcome"], "steps": info["steps"],
                     "duty_steps": duty_steps, "breaches": breaches})
    return pd.DataFrame(rows)


def labelled(table: pd.DataFrame, agent: str, kinds=KINDS) -> pd.DataFrame:
    """The rows of a run table (`run_imazu`'s or `run_fairway_traffic`'s) whose navigator is one of `kinds`,
    named '<agent> / <kind>' as `agent_navigators` names them: a run made without the agent's label joins
    `summary_table` beside one made with it."""
    rows = table[table.navigator.isin(kinds)]
    return rows.assign(navigator=agent + " / " + rows.navigator)


def summary_table(imazu: pd.DataFrame | None = None, fairway: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per test, agent and navigator (`SUMMARY_COLUMNS`) from the run tables (navigators named
    '<agent> / <kind>'): `run_imazu`'s first table and `run_fairway_traffic`'s episodes; either may be None."""
    from rivernav.colregs_runs.traffic_runs import compliance_summary

    parts = []
    if imazu is not None and len(imazu):
        parts.append(imazu_summary(imazu).assign(test="Imazu"))
    if fairway is not None and len(fairway):
        parts.append(compliance_summary(fairway).assign(test="fairway traffic"))
    if not parts:
        return pd.DataFrame(columns=SUMMARY_COLUMNS)
    return split_name(pd.concat(parts, ignore_index=True))[SUMMARY_COLUMNS]


def compare_agents(agents: dict, imazu_cases, fairway_episodes: int, traffic_model=None, kinds=KINDS,
                   progress: bool = False) -> tuple[pd.DataFrame, dict]:
    """Every agent in every kind of navigator on the Imazu `imazu_cases` and `fairway_episodes` fairway-traffic
    episodes (held-out evaluation seeds; `traffic_model` default FairwayTraffic(ferries=2, non_yielding_share=0.2)).

    Returns (`summary_table` of the runs; the raw tables by name: "imazu", "imazu_encounters", "fairway",
    "fairway_encounters"). Either test is skipped when its size is 0.
    """
    from rivernav.colregs_runs.imazu import imazu_env, run_imazu
    from rivernav.colregs_runs.traffic_runs import fairway_env, run_fairway_traffic
    from rivernav.env.vessel_traffic import FairwayTraffic

    tables = {}
    if imazu_cases:
        navs = agent_navigators(agents, imazu_env(), kinds)
        tables["imazu"], tables["imazu_encounters"], _ = run_imazu(navs, list(imazu_cases), progress=progress)
    if fairway_episodes:
        model = traffic_model or FairwayTraffic(ferries=2, non_yielding_share=0.2)
        navs = agent_navigators(agents, fairway_env(model), kinds)
        tables["fairway"], tables["fairway_encounters"] = run_fairway_traffic(navs, fairway_episodes,
                                                                              progress=progress)
    return summary_table(tables.get("imazu"), tables.get("fairway")), tables
