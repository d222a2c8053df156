"""Who should avoid the traffic (issue 23 item 3): the `comparison` sweep read by the rule written before it
ran (data/sweeps/comparison.rule.md), and the sim-to-sim gap of the shipped DQN on the dynamics ladder.

- `comparison_verdicts(table)`: per regime and dynamics rung, the hybrid against every other navigator by
  the kit's two-proportion test (`rivernav.study.compare.compare_navigators`).
- `winners(table)`: per regime and rung, the navigator significantly better than every other one there, or
  none ("no winner resolved"), with the leaders (highest success) named beside it.
- `sim_to_sim(table)`: a navigator's success on `nomoto` and `mmg` against its own on `kinematic`.
- `dqn_dynamics_gap(episodes)`: the shipped DQN alone (greedy, no route, no shield) on the held-out
  evaluation episodes of the paper world on each rung, by the same test.

A table is the sweep engine's (one row per episode: `regime`, `dynamics`, `navigator`, `success`, ...),
live or read back from data/sweeps/comparison.csv (`rivernav.study.shipped.load_shipped`).
"""

from __future__ import annotations

import itertools

import pandas as pd

from rivernav.errors import RivernavError
from rivernav.stats import proportion_verdict, two_proportion_test
from rivernav.study.compare import compare_navigators

BY = ["regime", "dynamics"]  # the cells of the comparison: a regime of traffic on one rung of the ladder
RUNGS = ("kinematic", "nomoto", "mmg")
ALPHA = 0.05  # the kit's two-sided level (rivernav.stats), as every sweep verdict uses
DQN_ALONE = "DQN alone"  # the label of the greedy DQN's rows in the sim-to-sim table (not a registry navigator)
GAP_WORDS = {"better": "higher", "worse": "lower", "tied": "no resolved gap"}


def _check(table: pd.DataFrame) -> None:
    need = {*BY, "navigator", "success"}
    if not need <= set(table):
        raise RivernavError(f"a comparison table needs the columns {sorted(need)}, got {sorted(table)}; read it "
                            f"with rivernav.study.shipped.load_shipped('comparison')")


def comparison_verdicts(table: pd.DataFrame, a: str = "hybrid", alpha: float = ALPHA) -> pd.DataFrame:
    """`compare_navigators(a, b)` per regime and rung for every other navigator b, stacked (`other` names b)."""
    _check(table)
    others = [n for n in dict.fromkeys(table.navigator) if n != a]
    parts = [compare_navigators(table, BY, a, b, alpha).rename(columns={b: "other_success", f"{b}_n": "other_n",
                                                                       f"{b}_lo": "other_lo", f"{b}_hi": "other_hi"})
             .assign(other=b) for b in others]
    if not parts:  # a partial sweep with one navigator so far: no pair to compare
        return pd.DataFrame(columns=[*BY, "other", "difference", "p_value", "verdict", "resolvable"])
    return pd.concat(parts, ignore_index=True)


def success_table(table: pd.DataFrame) -> pd.DataFrame:
    """Success rate per regime x rung (rows) and navigator (columns), in the sweep's order."""
    _check(table)
    rates = table.groupby([*BY, "navigator"], sort=False).success.mean().unstack("navigator")
    return rates[list(dict.fromkeys(table.navigator))]


def winners(table: pd.DataFrame, alpha: float = ALPHA) -> pd.DataFrame:
    """Per regime and rung: `winner` (significantly better than every other navigator there, else None), the
    `leaders` (the highest success, ties included) and their rate, and `episodes` per navigator."""
    _check(table)
    rows = []
    for key, cell in table.groupby(BY, sort=False):
        wins = cell.groupby("navigator", sort=False).success.agg(["sum", "size"])
        rates = wins["sum"] / wins["size"]
        beats = {name: 0 for name in wins.index}
        for x, y in itertools.permutations(wins.index, 2):
            diff, p = two_proportion_test(int(wins.at[x, "sum"]), int(wins.at[x, "size"]), int(wins.at[y, "sum"]),
                                          int(wins.at[y, "size"]))
            beats[x] += proportion_verdict(diff, p, alpha) == "better"
        winner = [n for n, k in beats.items() if k == len(wins) - 1] if len(wins) > 1 else []  # alone: no contest
        top = rates.max()
        rows.append({**dict(zip(BY, key)), "winner": winner[0] if winner else None,
                     "leaders": ", ".join(rates.index[rates == top]), "top_success": float(top),
                     "episodes": int(wins["size"].min())})
    return pd.DataFrame(rows)


def sim_to_sim(table: pd.DataFrame, navigator: str = "hybrid", alpha: float = ALPHA,
               base: str = "kinematic") -> pd.DataFrame:
    """Per regime and every other rung: `navigator`'s success there against its own on `base` (the rung it was
    trained on; the column named `base` holds that rate), the difference, p-value and gap
    ("lower", "higher", "no resolved gap")."""
    _check(table)
    if base not in RUNGS:
        raise RivernavError(f"base rung {base!r} is not one of {RUNGS}")
    mine = table[table.navigator == navigator]
    if mine.empty:
        raise RivernavError(f"navigator {navigator!r} is not in the table; it has {sorted(set(table.navigator))}")
    rows = []
    for regime, group in mine.groupby("regime", sort=False):
        own = group[group.dynamics == base].success
        if own.empty:
            continue
        for rung in (r for r in RUNGS if r != base):
            other = group[group.dynamics == rung].success
            if other.empty:
                continue
            diff, p = two_proportion_test(int(other.sum()), len(other), int(own.sum()), len(own))
            rows.append({"regime": regime, "dynamics": rung, "navigator": navigator, base: float(own.mean()),
                         "success": float(other.mean()), "episodes": len(other), "difference": diff, "p_value": p,
                         "gap": GAP_WORDS[proportion_verdict(diff, p, alpha)]})
    return pd.DataFrame(rows)


def dqn_dynamics_episodes(agent, episodes: int = 100) -> pd.DataFrame:
    """The DQN alone (greedy) on the first `episodes` held-out evaluation episodes of the paper world
    (`RiverEnv()` defaults but for the dynamics) on each rung: one row per episode (`dynamics`, `seed`,
    `success`, `outcome`, `steps`)."""
    from rivernav.dqn import evaluate, evaluation_seeds
    from rivernav.env import EnvConfig, RiverEnv, WorldConfig

    parts = [evaluate(RiverEnv(EnvConfig(world=WorldConfig(dynamics=rung))), agent,
                      evaluation_seeds(episodes)).assign(dynamics=rung)
             for rung in RUNGS]
    return pd.concat(parts, ignore_index=True)[["dynamics", "seed", "success", "outcome", "steps"]]


def dqn_dynamics_gap(episodes: pd.DataFrame, alpha: float = ALPHA, trained_on: str = "kinematic") -> pd.DataFrame:
    """`dqn_dynamics_episodes`' table read as the sim-to-sim gap: each other rung against the one the DQN was
    trained on (the column of that name holds the success there)."""
    table = episodes.assign(regime="held-out (paper world)", navigator=DQN_ALONE)
    return sim_to_sim(table, DQN_ALONE, alpha, base=trained_on)


def trained_on_table(by_training: dict[str, pd.DataFrame], alpha: float = ALPHA) -> pd.DataFrame:
    """DQNs trained on different rungs, side by side: per rung (rows) each DQN's held-out success (one column per
    `by_training` key, the rung it was trained on; values `dqn_dynamics_episodes` tables), and, for two DQNs,
    the second's difference from the first with the kit's two-proportion test (`verdict`: better, worse, tied)."""
    if not 1 <= len(by_training) <= 2:
        raise RivernavError(f"trained_on_table compares one or two DQNs, got {len(by_training)}")
    names = list(by_training)
    rows = []
    for rung in RUNGS:
        cells = {name: by_training[name][by_training[name].dynamics == rung].success for name in names}
        row = {"dynamics": rung, **{f"trained {name}": float(c.mean()) for name, c in cells.items()},
               "episodes": min(len(c) for c in cells.values())}
        if len(names) == 2:
            b, a = (cells[n] for n in names)
            diff, p = two_proportion_test(int(a.sum()), len(a), int(b.sum()), len(b))
            row.update(difference=diff, p_value=p, verdict=proportion_verdict(diff, p, alpha))
        rows.append(row)
    return pd.DataFrame(rows)
