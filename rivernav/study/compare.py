"""Two navigators' success per cell of a sweep table, by statistics that can say "no" (`rivernav.stats`).

A lead counts only when it is significant: "better" or "worse" at level `alpha` of a two-sided
two-proportion z-test (pooled), else "tied" (`rivernav.stats.proportion_verdict`). Each rate carries its
95 % Wilson interval, and each comparison the smallest difference its episodes resolve
(`pair_resolvable_difference`), so a tie reads either "no gap of that size" or "too few episodes".

Where both navigators sail the same seeds, `compare_paired` reads the pairs instead: McNemar's exact test on
the seeds where only one succeeded, Newcombe's interval of the paired difference and what the pairs
resolve at their discordance (`paired_resolvable_difference`, Connor 1987). It decides no verdict.
`verdict_grid` and `draw_verdicts` show `compare_navigators`' verdicts as a heat map. The statistics'
names (`two_proportion_test`, `resolvable_difference`, `mcnemar_exact`, ...) are importable from here too.
"""

from __future__ import annotations

import pandas as pd

from rivernav.errors import RivernavError
from rivernav.stats import (  # noqa: F401  (the statistics live in rivernav.stats; these names stay importable here)
    connor_pairs,
    episodes_per_arm,
    mcnemar_exact,
    pair_resolvable_difference,
    paired_episodes,
    paired_interval,
    paired_resolvable_difference,
    proportion_verdict,
    resolvable_difference,
    two_proportion_test,
    wilson_interval,
)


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
