"""Notebook 10's tables, figure and sentence pieces: the Imazu rates side by side, the DQN's starboard duty,
and the paper's agent against the COLREG-trained one. The runs themselves are `rivernav.colregs_runs`'."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd


def imazu_rates(table: pd.DataFrame, test: str) -> pd.DataFrame:
    """Per navigator: episodes, passed, closest approach, encounters, compliant and the compliance share,
    indexed by (test, navigator) so two tests stack side by side."""
    g = table.groupby("navigator", sort=False)
    out = g.agg(episodes=("case", "size"), passed=("success", "sum"), min_separation_m=("min_distance", "min"),
                encounters=("encounters", "sum"), compliant=("compliant", "sum"), mean_path_m=("path_length", "mean"))
    out["compliance"] = out.compliant / out.encounters
    return out.assign(test=test).reset_index().set_index(["test", "navigator"])


def duty_summary(duty: pd.DataFrame) -> pd.DataFrame:
    """Per agent: episodes, success, steps, steps under a starboard duty, breaches and the breach share."""
    table = duty.groupby("agent", sort=False).agg(episodes=("seed", "size"),
                                                  success=("outcome", lambda o: (o == "success").mean()),
                                                  steps=("steps", "sum"), duty_steps=("duty_steps", "sum"),
                                                  breaches=("breaches", "sum"))
    table["breach_share"] = table.breaches / table.duty_steps
    return table


def training_summary(shipped: dict) -> str:
    """'label: 90% success over 100 evaluation episodes, ...' for each agent's `<checkpoint>.eval.json`."""
    return "; ".join(f"{label}: {s['policies']['dqn']['success_rate']:.0%} success over "
                     f"{s['policies']['dqn']['episodes']} evaluation episodes, {s['steps']:,} steps, best "
                     f"validation at step {s['best_step']:,}, {s['train_minutes']:.0f} min"
                     for label, s in shipped.items())


def agent_cell(table: pd.DataFrame, agent: str, navigator: str) -> str:
    """'90% success, 80% compliant, 5123 m' of one agent in one navigator (`table` indexed by both)."""
    r = table.loc[(agent, navigator)]
    return f"{r.success:.0%} success, {r.compliance:.0%} compliant, {r.path_length:.0f} m"


def agents_line(agents_table: pd.DataFrame, test: str, paper_label: str) -> str:
    """One test's sentence: both agents in the hybrid and in the rule-aware hybrid; empty if the test is absent."""
    t = agents_table[agents_table.test == test].set_index(["agent", "navigator"])
    if not len(t):
        return ""
    return (f"**{test}** ({int(t.episodes.iloc[0])} per navigator): in the hybrid, the paper's agent "
            f"{agent_cell(t, paper_label, 'hybrid')}, the colregs agent {agent_cell(t, 'colregs', 'hybrid')}; in the "
            f"rule-aware hybrid {agent_cell(t, paper_label, 'rule-aware hybrid')} and "
            f"{agent_cell(t, 'colregs', 'rule-aware hybrid')}.")


def draw_agents_comparison(agents_table: pd.DataFrame) -> plt.Figure:
    """Success and compliance bars of every agent and navigator, one panel per test."""
    tests = list(dict.fromkeys(agents_table.test))
    fig, axes = plt.subplots(1, len(tests), figsize=(5.2 * len(tests), 3.6), squeeze=False)
    for ax, test in zip(axes[0], tests):
        rows = agents_table[agents_table.test == test]
        x = np.arange(len(rows))
        ax.bar(x - 0.2, rows.success, 0.4, label="success", color="tab:blue")
        ax.bar(x + 0.2, rows.compliance, 0.4, label="compliance", color="tab:green")
        ax.set_xticks(x, [f"{a}\n{n}" for a, n in zip(rows.agent, rows.navigator)], fontsize=8)
        ax.set_ylim(0, 1.25)  # room for the legend above the bars
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_ylabel("share")
        ax.set_title(f"{test}: {int(rows.episodes.iloc[0])} episode(s) per navigator", fontsize=10)
        ax.legend(fontsize=8, loc="upper center", ncol=2)
    fig.suptitle("The paper's agent and the COLREG-trained agent", fontsize=10)
    fig.tight_layout()
    return fig
