"""Statistics that can say "no": two navigators' success per cell, with a two-proportion test and its power.

A lead counts only when it is significant: "better" or "worse" at level `alpha` of a two-sided
two-proportion z-test (pooled), else "tied". Each rate carries its 95 % Wilson interval
(`rivernav.experiments.wilson_interval`), and each comparison the smallest difference its episodes
resolve (`resolvable_difference`), so a tie reads either "no gap of that size" or "too few episodes".
"""

from __future__ import annotations

import math
from statistics import NormalDist

import pandas as pd

from rivernav.errors import RivernavError, is_count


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


def _check_level(name: str, value: float) -> None:
    if not 0 < value < 1:
        raise RivernavError(f"{name} must lie strictly between 0 and 1, got {value!r}")


def resolvable_difference(rate: float, n_a: int, n_b: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The smallest true difference of success rates that the two-sided pooled z-test at level `alpha`
    detects with probability `power`, with n_a and n_b episodes, both arms near success rate `rate`:

        delta = (z_{1 - alpha/2} + z_{power}) * sqrt(rate (1 - rate) (1/n_a + 1/n_b)),

    z_q the standard normal quantile (1.960 and 0.842 at the defaults). A rate of 0 or 1 has no spread
    (the formula would claim that every difference is resolved): a RivernavError; give counts to
    `pair_resolvable_difference`, which handles that case.
    """
    if not (is_count(n_a, least=1) and is_count(n_b, least=1)):
        raise RivernavError(f"a resolvable difference needs episodes on both sides, got n_a={n_a!r}, n_b={n_b!r}")
    if not 0 < rate < 1:
        raise RivernavError(f"rate must lie strictly between 0 and 1 (at 0 or 1 there is no spread), got {rate!r}; "
                            f"from success counts use pair_resolvable_difference")
    _check_level("alpha", alpha)
    _check_level("power", power)
    z = NormalDist().inv_cdf(1 - alpha / 2) + NormalDist().inv_cdf(power)
    return z * math.sqrt(rate * (1 - rate) * (1 / n_a + 1 / n_b))


def pair_resolvable_difference(wins_a: int, n_a: int, wins_b: int, n_b: int, alpha: float = 0.05,
                               power: float = 0.8) -> float:
    """`resolvable_difference` at the pair's pooled rate (wins_a + wins_b) / (n_a + n_b).

    With no failure (or no success) on either side the pooled rate is 1 (or 0) and has no spread; it is
    then taken as (wins + 1) / (episodes + 2), Laplace's rule of succession (as if one more success and one
    more failure had been seen), so 20/20 against 20/20 resolves about what 39/40 would, not everything.
    """
    if not (is_count(n_a, least=1) and is_count(n_b, least=1)):
        raise RivernavError(f"a resolvable difference needs episodes on both sides, got n_a={n_a!r}, n_b={n_b!r}")
    if not (0 <= wins_a <= n_a and 0 <= wins_b <= n_b):
        raise RivernavError(f"successes must lie between 0 and the episodes, got {wins_a}/{n_a} and {wins_b}/{n_b}")
    wins, total = wins_a + wins_b, n_a + n_b
    rate = wins / total if 0 < wins < total else (wins + 1) / (total + 2)
    return resolvable_difference(rate, n_a, n_b, alpha, power)


def episodes_per_arm(rate: float, difference: float, alpha: float = 0.05, power: float = 0.8) -> int:
    """Episodes per arm (equal arms) for `resolvable_difference` to reach `difference`: the formula solved
    for n, n = 2 rate (1 - rate) (z_{1 - alpha/2} + z_{power})^2 / difference^2, rounded up."""
    if not 0 < difference < 1:
        raise RivernavError(f"difference must lie strictly between 0 and 1 (a fraction, 0.05 = 5 points), "
                            f"got {difference!r}")
    one = resolvable_difference(rate, 1, 1, alpha, power)  # sqrt(2) z sqrt(rate (1 - rate)): n = (one / d)^2
    return math.ceil((one / difference) ** 2 - 1e-9)


def compare_navigators(table: pd.DataFrame, by: list[str], a: str = "hybrid", b: str = "planner-only",
                       alpha: float = 0.05) -> pd.DataFrame:
    """One row per cell of `by` (the other settings): a's and b's success with intervals, the difference,
    the p-value, the verdict ("better", "tied", "worse": a against b) and `resolvable`, the smallest
    difference the cell's episodes resolve at 80 % power (`pair_resolvable_difference`, at `alpha`)."""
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
        resolvable = pair_resolvable_difference(wins[a], n[a], wins[b], n[b], alpha)
        rows.append({**row, "difference": diff, "p_value": p, "verdict": verdict, "resolvable": resolvable})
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
