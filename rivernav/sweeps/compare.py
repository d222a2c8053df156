"""Statistics that can say "no": two navigators' success per cell, with a two-proportion test and its power.

A lead counts only when it is significant: "better" or "worse" at level `alpha` of a two-sided
two-proportion z-test (pooled), else "tied". Each rate carries its 95 % Wilson interval
(`rivernav.experiments.wilson_interval`), and each comparison the smallest difference its episodes
resolve (`resolvable_difference`), so a tie reads either "no gap of that size" or "too few episodes".

Where both navigators sail the same seeds, `compare_paired` reads the pairs instead: McNemar's exact test on
the seeds where only one succeeded, Newcombe's interval of the paired difference and what the pairs
resolve at their discordance (`paired_resolvable_difference`, Connor 1987). It decides no verdict.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import pandas as pd
from scipy.optimize import brentq
from scipy.stats import binomtest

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



# ----- paired: both navigators on the same seeds ------------------------------------------------------
def mcnemar_exact(a_only: int, b_only: int) -> float:
    """Two-sided p of McNemar's exact test: under "no difference" each of the d = a_only + b_only discordant
    pairs (one navigator succeeds, the other fails) goes either way with probability 1/2, so

        p = min(1, 2 P(X <= min(a_only, b_only))),  X ~ Binomial(d, 1/2)

    (`scipy.stats.binomtest`). Pairs where both succeed or both fail say nothing. p = 1 with d = 0."""
    if not (is_count(a_only) and is_count(b_only)):
        raise RivernavError(f"discordant counts must be whole numbers >= 0, got {a_only!r} and {b_only!r}")
    if a_only + b_only == 0:
        return 1.0
    return float(binomtest(a_only, a_only + b_only, 0.5).pvalue)


def paired_interval(both: int, a_only: int, b_only: int, neither: int, z: float = 1.96) -> tuple[float, float]:
    """95 % interval of the paired difference (a_only - b_only) / n by Newcombe's method 10 (Newcombe 1998,
    Stat. Med. 17:2635; as in Fagerland, Lydersen & Laake 2014, Stat. Med. 33:2850): the Wilson intervals
    (l_1, u_1) of p_1 = (both + a_only) / n and (l_2, u_2) of p_2 = (both + b_only) / n, squared and added
    with their correlation phi,

        lower = D - sqrt((p_1 - l_1)^2 + (u_2 - p_2)^2 - 2 phi (p_1 - l_1)(u_2 - p_2)),
        upper = D + sqrt((p_2 - l_2)^2 + (u_1 - p_1)^2 - 2 phi (p_2 - l_2)(u_1 - p_1)),

    phi = C / sqrt(product of the four margins), C = A - n/2 if A > n/2, 0 if 0 <= A <= n/2, else A, where
    A = both * neither - a_only * b_only (phi = 0 when a margin is 0). It stays inside [-1, 1] and keeps
    a width at 0 discordant pairs and at 0 % or 100 %."""
    from rivernav.experiments import wilson_interval

    counts = (both, a_only, b_only, neither)
    if not all(is_count(k) for k in counts) or sum(counts) == 0:
        raise RivernavError(f"a paired interval needs whole counts >= 0 and at least one pair, got {counts}")
    n = sum(counts)
    p1, p2 = (both + a_only) / n, (both + b_only) / n
    (l1, u1), (l2, u2) = wilson_interval(both + a_only, n, z), wilson_interval(both + b_only, n, z)
    margins = (both + a_only) * (b_only + neither) * (both + b_only) * (a_only + neither)
    cross = both * neither - a_only * b_only
    corrected = cross - n / 2 if cross > n / 2 else (0 if cross >= 0 else cross)
    phi = corrected / math.sqrt(margins) if margins else 0.0
    diff = p1 - p2
    lower = diff - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2))
    upper = diff + math.sqrt((p2 - l2) ** 2 + (u1 - p1) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1))
    return float(lower), float(upper)


def connor_pairs(difference: float, discordance: float, alpha: float = 0.05, power: float = 0.8) -> float:
    """Pairs McNemar's test needs to find a true paired difference delta with probability `power` at level
    `alpha` when a share psi of the pairs is discordant (Connor 1987, Biometrics 43:207):

        n = (z_{1 - alpha/2} sqrt(psi) + z_{power} sqrt(psi - delta^2))^2 / delta^2,

    with psi = max(discordance, delta): a difference delta needs at least a share delta of discordant
    pairs (all of them won by one side), so a lower observed discordance cannot make it cheaper."""
    if not 0 < difference <= 1:
        raise RivernavError(f"difference must lie in (0, 1] (a fraction, 0.05 = 5 points), got {difference!r}")
    if not 0 <= discordance <= 1:
        raise RivernavError(f"discordance must be a share of the pairs in [0, 1], got {discordance!r}")
    _check_level("alpha", alpha)
    _check_level("power", power)
    psi = max(discordance, difference)
    z_a, z_b = NormalDist().inv_cdf(1 - alpha / 2), NormalDist().inv_cdf(power)
    return (z_a * math.sqrt(psi) + z_b * math.sqrt(psi - difference**2)) ** 2 / difference**2


def paired_resolvable_difference(discordant: int, n: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The smallest paired difference delta that n pairs with `discordant` of them discordant resolve:
    `connor_pairs`(delta, discordant / n) = n solved for delta (its pairs fall as delta grows). Where the
    answer is at most psi = discordant / n, that is Connor's formula solved in closed form,

        delta = sqrt(psi) (z_a sqrt(n) + z_b sqrt(n - z_a^2 + z_b^2)) / (n + z_b^2),

    z_a = z_{1 - alpha/2}, z_b = z_{power}; else (few discordant pairs, none at all included) psi = delta.
    Fewer pairs than McNemar's exact test needs to reach `alpha` at all (k with 2 / 2^k < alpha: 6 at 5 %)
    resolve no difference: inf."""
    if not (is_count(n, least=1) and is_count(discordant) and discordant <= n):
        raise RivernavError(f"need n >= 1 pairs and 0 <= discordant <= n, got discordant={discordant!r}, n={n!r}")
    _check_level("alpha", alpha)
    if n <= math.log2(2 / alpha):  # even n pairs all won by one side give p = 2 / 2^n >= alpha
        return math.inf
    psi = discordant / n

    def excess(delta):
        return connor_pairs(delta, psi, alpha, power) - n

    return float(brentq(excess, 1e-9, 1.0, xtol=1e-12))


def paired_episodes(discordance: float, difference: float, alpha: float = 0.05, power: float = 0.8) -> int:
    """Pairs (episodes per navigator, on shared seeds) for `paired_resolvable_difference` to reach
    `difference` at a discordant share `discordance`: `connor_pairs`, rounded up."""
    return math.ceil(connor_pairs(difference, discordance, alpha, power) - 1e-9)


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
