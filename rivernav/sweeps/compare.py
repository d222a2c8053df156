"""Statistics that can say "no": two navigators' success per cell, with a two-proportion test.

A lead counts only when it is significant: "better" or "worse" at level `alpha` of a two-sided
two-proportion z-test (pooled), else "tied". Each rate carries its 95 % Wilson interval
(`rivernav.experiments.wilson_interval`).
"""

from __future__ import annotations

import math

import pandas as pd

from rivernav.errors import RivernavError


def two_proportion_test(wins_a: int, n_a: int, wins_b: int, n_b: int) -> tuple[float, float]:
    """(rate_a - rate_b, two-sided p-value) of the pooled two-proportion z-test.

    p = 1 when both rates are 0 % or 100 % (no spread, no evidence of a difference)."""
    if n_a < 1 or n_b < 1:
        raise RivernavError(f"a two-proportion test needs episodes on both sides, got n_a={n_a}, n_b={n_b}")
    diff = wins_a / n_a - wins_b / n_b
    pooled = (wins_a + wins_b) / (n_a + n_b)
    se = math.sqrt(pooled * (1 - pooled) * (1 / n_a + 1 / n_b))
    if se == 0:
        return diff, 1.0
    return diff, math.erfc(abs(diff / se) / math.sqrt(2))


def compare_navigators(table: pd.DataFrame, by: list[str], a: str = "hybrid", b: str = "planner-only",
                       alpha: float = 0.05) -> pd.DataFrame:
    """One row per cell of `by` (the other settings): a's and b's success with intervals, the difference,
    the p-value and the verdict ("better", "tied", "worse": a against b)."""
    from rivernav.experiments import wilson_interval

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
        verdict = "tied" if p >= alpha else ("better" if diff > 0 else "worse")
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        for name in (a, b):
            lo, hi = wilson_interval(wins[name], n[name])
            row.update({f"{name}": wins[name] / n[name], f"{name}_lo": lo, f"{name}_hi": hi, f"{name}_n": n[name]})
        rows.append({**row, "difference": diff, "p_value": p, "verdict": verdict})
    return pd.DataFrame(rows)


VERDICT_CODES = {"worse": -1, "tied": 0, "better": 1}


def verdict_grid(comparison: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The verdicts of `compare_navigators` as a y-by-x grid of codes (-1 worse, 0 tied, 1 better; NaN: no cell)."""
    for name in (x, y):
        if name not in comparison:
            raise RivernavError(f"{name!r} is not a column of the comparison; compare over it first (by=[...])")
    codes = comparison.assign(code=comparison.verdict.map(VERDICT_CODES))
    return codes.pivot_table(index=y, columns=x, values="code", aggfunc="first")


def draw_verdicts(comparison: pd.DataFrame, x: str, y: str, a: str = "hybrid", b: str = "planner-only", ax=None,
                  title: str | None = None):
    """A heat map of where `a` is significantly better than `b` (green), tied (grey) or worse (red) over two
    settings, each cell labelled with the difference in points; returns the axes. With `compare_against`'s
    table, y="versus" gives one row per navigator pair (then pass a `title`)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    grid = verdict_grid(comparison, x, y)
    diff = comparison.pivot_table(index=y, columns=x, values="difference", aggfunc="first")
    diff = diff.loc[grid.index, grid.columns]
    ax = ax or plt.subplots(figsize=(1.2 * len(grid.columns) + 2, 0.8 * len(grid.index) + 1.5))[1]
    ax.imshow(grid.to_numpy(float), cmap=ListedColormap(["#d62728", "#bbbbbb", "#2ca02c"]), vmin=-1.5, vmax=1.5,
              origin="lower", aspect="auto")
    for (i, j), value in pd.DataFrame(diff.to_numpy()).stack().items():
        ax.text(j, i, f"{100 * value:+.0f}", ha="center", va="center", fontsize=9)
    ax.set_xticks(range(len(grid.columns)), [f"{v:g}" if isinstance(v, float) else v for v in grid.columns])
    ax.set_yticks(range(len(grid.index)), [f"{v:g}" if isinstance(v, float) else v for v in grid.index])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"{title or f'{a} vs {b}'}: success difference, points\ngreen significantly better, grey tied, "
                 f"red worse", fontsize=10)
    return ax
