"""Navigators' success in a sweep table, by statistics that can say "no" (`rivernav.stats`).

`success_rates`: per group of episodes, the success rate with its 95 % Wilson interval and the outcomes by kind.

A lead counts only when it is significant: "better" or "worse" at level `alpha` of a two-sided
two-proportion z-test (pooled), else "tied" (`rivernav.stats.proportion_verdict`). Each rate carries its
95 % Wilson interval, and each comparison the smallest difference its episodes resolve
(`pair_resolvable_difference`), so a tie reads either "no gap of that size" or "too few episodes".
`compare_navigators` sets two navigators side by side per cell; `compare_against` one against every other
(one heat-map row per pair); `compare_combined` reads several sweeps of the same regimes, each (regime,
pair) decided by the table with the most episodes (claim 3's evidence, `rivernav.study.claims`).

Where both navigators sail the same seeds, `compare_paired` (and `paired_against`) reads the pairs instead:
McNemar's exact test on the seeds where only one succeeded, Newcombe's interval of the paired difference and
what the pairs resolve at their discordance (`paired_resolvable_difference`, Connor 1987). It decides no
verdict. `failures` counts how episodes ended; `verdict_grid` and `draw_verdicts` show
`compare_navigators`' verdicts as a heat map.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np
import pandas as pd

from rivernav.env.episode import LAND, TIMEOUT, VESSEL
from rivernav.errors import RivernavError
from rivernav.navigation import navigator_entry
from rivernav.stats import (
    mcnemar_exact,
    pair_resolvable_difference,
    paired_interval,
    paired_resolvable_difference,
    proportion_verdict,
    two_proportion_test,
    wilson_interval,
)

SWEEP_NAMES = ("claims", "claims-large", "claims-5pt")  # claim 3's sweeps, smallest first: `compare_combined`'s names


def success_rates(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Success rate with its 95 % interval, and outcomes by kind, per group of episodes."""
    rows = []
    for key, group in table.groupby(by, sort=False):
        n, wins = len(group), int(group.success.sum())
        lo, hi = wilson_interval(wins, n)
        outcome = group.outcome.value_counts()
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "episodes": n,
                     "success": wins / n, "success_lo": lo, "success_hi": hi,
                     **{f"{k}": int(outcome.get(k, 0)) for k in (LAND, VESSEL, TIMEOUT)}})
    return pd.DataFrame(rows)


def compare_navigators(table: pd.DataFrame, by: list[str], a: str = "hybrid", b: str = "planner-only",
                       alpha: float = 0.05) -> pd.DataFrame:
    """One row per cell of `by` (the other settings): a's and b's success with intervals, the difference,
    the p-value, the verdict ("better", "tied", "worse": a against b) and `resolvable`, the smallest
    difference the cell's episodes resolve at 80 % power (`pair_resolvable_difference`, at `alpha`)."""
    for name in (a, b):
        if name not in set(table.navigator):
            raise RivernavError(f"navigator {name!r} is not in the table; it has {sorted(set(table.navigator))}")
    rows = []
    for key, group in table[table.navigator.isin([a, b])].groupby(by, sort=False):
        side = {name: group[group.navigator == name].success for name in (a, b)}
        if any(s.empty for s in side.values()):
            continue
        wins = {name: int(s.sum()) for name, s in side.items()}
        n = {name: len(s) for name, s in side.items()}
        diff, p = two_proportion_test(wins[a], n[a], wins[b], n[b])
        verdict = proportion_verdict(diff, p, alpha)
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        for name in (a, b):
            lo, hi = wilson_interval(wins[name], n[name])
            row.update({f"{name}": wins[name] / n[name], f"{name}_lo": lo, f"{name}_hi": hi, f"{name}_n": n[name]})
        resolvable = pair_resolvable_difference(wins[a], n[a], wins[b], n[b], alpha)
        rows.append({**row, "difference": diff, "p_value": p, "verdict": verdict, "resolvable": resolvable})
    return pd.DataFrame(rows)



def _paired_outcomes(group: pd.DataFrame, a: str, b: str, where: str) -> pd.DataFrame:
    """Per seed, a's and b's success (columns a, b), from one group's rows; one RivernavError if the
    navigators did not sail the same seeds once each."""
    sides = {name: group[group.navigator == name] for name in (a, b)}
    for name, rows in sides.items():
        repeated = sorted(set(rows.seed[rows.seed.duplicated()]))
        if repeated:
            raise RivernavError(f"navigator {name!r} sails seed(s) {repeated[:5]} more than once{where}; add the "
                                f"setting that tells those episodes apart to `by`")
    seeds = [set(rows.seed) for rows in sides.values()]
    if seeds[0] != seeds[1]:
        odd = sorted(seeds[0] ^ seeds[1])
        raise RivernavError(f"{a!r} and {b!r} did not sail the same seeds{where} ({len(odd)} seed(s) only one has, "
                            f"e.g. {odd[:5]}); pair navigators from one sweep (same episodes), or compare them "
                            f"unpaired with compare_navigators")
    return pd.DataFrame({name: rows.set_index("seed").success.astype(bool) for name, rows in sides.items()})


def compare_paired(table: pd.DataFrame, by: list[str], a: str = "hybrid", b: str = "planner-only",
                   alpha: float = 0.05, power: float = 0.8) -> pd.DataFrame:
    """One row per cell of `by`, a against b on the seeds both sailed (rows paired by `seed`): both success
    rates, `pairs`, `a_only` and `b_only` (seeds only a, or only b, succeeded on), the difference
    (a_only - b_only) / pairs, McNemar's exact `p_value`, its 95 % interval `diff_lo`, `diff_hi`
    (`paired_interval`) and `resolvable`, the smallest difference these pairs resolve at their
    discordance (`paired_resolvable_difference`, at `alpha` and `power`). Decides no verdict."""
    for column in ("navigator", "seed", "success", *by):
        if column not in table:
            raise RivernavError(f"a paired comparison needs a {column!r} column; give a sweep table (run_sweep)")
    for name in (a, b):
        if name not in set(table.navigator):
            raise RivernavError(f"navigator {name!r} is not in the table; it has {sorted(set(table.navigator))}")
    rows = []
    for key, group in table[table.navigator.isin([a, b])].groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        if group.navigator.nunique() < 2:
            continue
        where = " in " + ", ".join(f"{k}={v!r}" for k, v in zip(by, key))
        pairs = _paired_outcomes(group, a, b, where)
        wins_a, wins_b = pairs[a], pairs[b]
        both, a_only = int((wins_a & wins_b).sum()), int((wins_a & ~wins_b).sum())
        b_only, neither = int((~wins_a & wins_b).sum()), int((~wins_a & ~wins_b).sum())
        n = len(pairs)
        lo, hi = paired_interval(both, a_only, b_only, neither)
        rows.append({**dict(zip(by, key)), a: wins_a.mean(), b: wins_b.mean(), "pairs": n, "a_only": a_only,
                     "b_only": b_only, "difference": (a_only - b_only) / n, "p_value": mcnemar_exact(a_only, b_only),
                     "diff_lo": lo, "diff_hi": hi,
                     "resolvable": paired_resolvable_difference(a_only + b_only, n, alpha, power)})
    return pd.DataFrame(rows)


def _pair(table: pd.DataFrame, a: str, others) -> list[str]:
    """The navigators to set against `a` (default: every other one in the table), each a registry name."""
    others = [n for n in (others or table.navigator.unique()) if n != a]
    for name in (a, *others):
        navigator_entry(name)  # an unknown name: a RivernavError listing the known ones
    return others


def compare_against(table: pd.DataFrame, by: list[str], a: str = "hybrid", others=None,
                    alpha: float = 0.05) -> pd.DataFrame:
    """`compare_navigators(a, b)` for every other navigator b in the table, stacked, with a `versus` column
    ("a vs b") that `draw_verdicts` can take as its y axis: one heat-map row per navigator pair."""
    others = _pair(table, a, others)
    parts = [compare_navigators(table, by, a, b, alpha).assign(versus=f"{a} vs {b}", other=b) for b in others]
    return pd.concat(parts, ignore_index=True)


def paired_against(table: pd.DataFrame, by: list[str], a: str = "hybrid", others=None) -> pd.DataFrame:
    """`compare_paired(a, b)` for every other navigator b in the table, stacked, with `versus` ("a vs b")
    and `other` (b) columns, b's success rate in `other_success`: the paired look beside `compare_against`.
    It decides no verdict (the rules read `compare_against`'s two-proportion tests)."""
    others = _pair(table, a, others)
    parts = [compare_paired(table, by, a, b).rename(columns={b: "other_success"}).assign(versus=f"{a} vs {b}", other=b)
             for b in others]
    return pd.concat(parts, ignore_index=True)


def compare_combined(small: pd.DataFrame, *larger: pd.DataFrame | None, by: str = "regime", a: str = "hybrid",
                     names: tuple[str, ...] | None = None, alpha: float = 0.05) -> pd.DataFrame:
    """`compare_against` on every sweep table, each (`by`, pair) decided by the table that holds both of its
    navigators with the most episodes in the smaller arm (a tie: the later table): the rule for claim 3 on
    `claims`, `claims-large` and `claims-5pt` (benchmarks/results/claims_sweep.md). Episodes of different
    tables are not pooled.

    `names` name the tables in order (default `SWEEP_NAMES`); a table given as None is left out. Two more
    columns: `decided_by` (the deciding table's name) and `episodes_per_arm` (its episodes in the row's smaller
    arm). Rows come in the first table's order, then any row only a later table has. A `by` value in two tables
    must have the same settings in both (else a RivernavError: they would not be the same regime).
    """
    names = tuple(names or SWEEP_NAMES)
    if len(names) < 1 + len(larger):
        raise RivernavError(f"{1 + len(larger)} tables but only the names {names}; name every table")
    tables = [(name, table) for name, table in zip(names, (small, *larger)) if table is not None]
    for name, table in tables:
        if by not in table or a not in set(table.navigator):
            raise RivernavError(f"sweep table {name!r} needs a {by!r} column and navigator {a!r} in it; give the "
                                f"table of `python -m rivernav sweep {name}`")
    for k, (name, table) in enumerate(tables[1:], 1):
        for other_name, other in tables[:k]:
            _check_same_regimes(other, table, by, (other_name, name))
    parts = [_with_arms(compare_against(table, [by], a, alpha=alpha), a).assign(decided_by=name)
             for name, table in tables]
    rows = pd.concat(parts, ignore_index=True)
    keys = list(zip(rows[by], rows.other))
    order = {key: i for i, key in enumerate(dict.fromkeys(keys))}  # first seen, first shown
    deciding: dict = {}
    for i, key in enumerate(keys):  # later tables come later, so `>=` lets a tie go to the later one
        if key not in deciding or rows.episodes_per_arm[i] >= rows.episodes_per_arm[deciding[key]]:
            deciding[key] = i
    chosen = sorted(deciding.values(), key=lambda i: order[keys[i]])
    return rows.iloc[chosen].reset_index(drop=True)


def _with_arms(comparison: pd.DataFrame, a: str) -> pd.DataFrame:
    """The comparison with `episodes_per_arm`: the episodes of each row's smaller arm."""
    arms = [int(min(r[f"{a}_n"], r[f"{r.other}_n"])) for _, r in comparison.iterrows()]
    return comparison.assign(episodes_per_arm=arms)


def _setting(value) -> str:
    """A setting as text that a live table and its CSV round trip agree on (40 = 40.0, None = NaN = "")."""
    if value is None or (isinstance(value, Real) and math.isnan(value)):
        return ""
    if isinstance(value, Real) and not isinstance(value, (bool, np.bool_)):
        return f"{float(value):g}"
    return str(value)


def _check_same_regimes(small: pd.DataFrame, large: pd.DataFrame, by: str, names: tuple[str, str]) -> None:
    """Each `by` value in both tables sets the same settings (the settings columns both tables have)."""
    from rivernav.study.episode_sweeps import SETTINGS

    shared = sorted((set(small) & set(large) & SETTINGS) - {"navigator", by})
    for value in set(small[by]) & set(large[by]):
        seen = [table.loc[table[by] == value, shared].map(_setting).drop_duplicates() for table in (small, large)]
        if len(seen[0]) != 1 or not seen[0].reset_index(drop=True).equals(seen[1].reset_index(drop=True)):
            raise RivernavError(f"{by} {value!r} has different settings in {names[0]!r} and {names[1]!r} "
                                f"({seen[0].to_dict('records')} vs {seen[1].to_dict('records')}); combine tables "
                                f"of the same regimes")


def failures(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Episodes and outcomes per group and navigator: successes, land and vessel contacts, time-outs, no plan."""
    counts = table.groupby([*by, "navigator"], sort=False).outcome.value_counts().unstack(fill_value=0)
    for kind in ("success", "land", "vessel", "timeout"):
        if kind not in counts:
            counts[kind] = 0
    counts.insert(0, "episodes", counts.sum(axis=1))
    return counts.reset_index()


VERDICT_CODES = {"worse": -1, "tied": 0, "better": 1}


def verdict_grid(comparison: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The verdicts of `compare_navigators` as a y-by-x grid of codes (-1 worse, 0 tied, 1 better; NaN: no cell),
    rows and columns in the order they first appear in the comparison."""
    for name in (x, y):
        if name not in comparison:
            raise RivernavError(f"{name!r} is not a column of the comparison; compare over it first (by=[...])")
    codes = comparison.assign(code=comparison.verdict.map(VERDICT_CODES))
    grid = codes.pivot_table(index=y, columns=x, values="code", aggfunc="first")
    return grid.reindex(index=list(dict.fromkeys(comparison[y])), columns=list(dict.fromkeys(comparison[x])))


def draw_verdicts(comparison: pd.DataFrame, x: str, y: str, a: str = "hybrid", b: str = "planner-only", ax=None,
                  title: str | None = None, mark: str | None = None, mark_label: str = "hatched: marked"):
    """A heat map of where `a` is significantly better than `b` (green), tied (grey) or worse (red) over two
    settings, each cell labelled with the difference in points and, below it, the smallest difference its
    episodes resolve ("res 25": `resolvable`, when the comparison has it); returns the axes. With
    `compare_against`'s table, y="versus" gives one row per navigator pair (then pass a `title`). mark: a
    boolean column of the comparison; its true cells are hatched, and `mark_label` says what that means."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Rectangle

    grid = verdict_grid(comparison, x, y)

    def cells(column):
        return comparison.pivot_table(index=y, columns=x, values=column, aggfunc="first").reindex(
            index=grid.index, columns=grid.columns)

    ax = ax or plt.subplots(figsize=(1.2 * len(grid.columns) + 2, 0.8 * len(grid.index) + 1.5))[1]
    ax.imshow(grid.to_numpy(float), cmap=ListedColormap(["#d62728", "#bbbbbb", "#2ca02c"]), vmin=-1.5, vmax=1.5,
              origin="lower", aspect="auto")
    resolvable = "resolvable" in comparison
    for (i, j), value in pd.DataFrame(cells("difference").to_numpy()).stack().items():
        ax.text(j, i + (0.12 if resolvable else 0), f"{100 * value:+.0f}", ha="center", va="center", fontsize=9)
    if resolvable:
        for (i, j), value in pd.DataFrame(cells("resolvable").to_numpy()).stack().items():
            ax.text(j, i - 0.2, f"res {100 * value:.0f}", ha="center", va="center", fontsize=8, color="#333333")
    if mark is not None:
        if mark not in comparison:
            raise RivernavError(f"mark={mark!r} is not a column of the comparison; add a boolean column first")
        marked = cells(mark).astype(float).to_numpy()
        for i, j in zip(*(marked == 1).nonzero()):
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", edgecolor=(1, 1, 1, 0.7), lw=0))
    ax.set_xticks(range(len(grid.columns)), [f"{v:g}" if isinstance(v, float) else v for v in grid.columns])
    ax.set_yticks(range(len(grid.index)), [f"{v:g}" if isinstance(v, float) else v for v in grid.index])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    notes = [note for note, shown in (("res: the smallest difference resolved (80 % power)", resolvable),
                                      (mark_label, mark is not None)) if shown]
    ax.set_title(f"{title or f'{a} vs {b}'}: success difference, points\ngreen significantly better, grey tied, "
                 f"red worse" + "".join(f"\n{note}" for note in notes), fontsize=10)
    return ax
