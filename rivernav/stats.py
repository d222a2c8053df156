"""Statistics of success rates, in one place: intervals, tests, verdicts and what a number of episodes resolves.

A top-level module (not inside a study package) because the layers below the studies use it too: the
COLREG runs' compliance summary and the teaching figures give Wilson intervals, while the studies import
the navigators, which import the COLREG runs; statistics inside a study package would close that loop
into an import cycle (`tests/test_architecture.py` forbids one). It reads counts, never tables
(`rivernav.study.compare` applies it to sweep tables). Every test of counts in the package is here, but for
`rivernav.colregs.independent`'s own Wilson interval (a checker written apart from everything it grades);
the rliable readings of scores over training runs (IQM, bootstrap intervals) are `rivernav.study.seed_stats`.

Two arms (navigators) with their own episodes: each rate has its 95 % Wilson interval (`wilson_interval`,
Wilson 1927), the difference a two-sided pooled two-proportion z-test (`two_proportion_test`) and a verdict
that can say "no" (`proportion_verdict`: "better" or "worse" only when significant at `alpha`, else
"tied"), and the smallest difference the episodes resolve at 80 % power (`resolvable_difference`,
`pair_resolvable_difference`; `episodes_per_arm` the inverse), so a tie reads either "no gap of that
size" or "too few episodes".

Paired outcomes (MEO-BIT*'s route against BIT*'s on one start-goal pair): the sign test (`sign_test`). Both
arms on the same seeds: McNemar's exact test, the sign test on the discordant pairs (`mcnemar_exact`), Newcombe's
interval of the paired difference (`paired_interval`) and what the pairs resolve at their discordance
(`paired_resolvable_difference`, Connor 1987; `connor_pairs` and `paired_episodes` the inverse).
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
from scipy.optimize import brentq
from scipy.stats import binomtest

from rivernav.errors import RivernavError, is_count


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate: honest at 0 %, 100 % and small n."""
    if n == 0:
        return (np.nan, np.nan)
    p = successes / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    # Clamped to contain p: at 0 % and 100 % the exact bound is p itself, which rounding can miss by 1 ulp.
    return (min(max(0.0, centre - half), p), max(min(1.0, centre + half), p))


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


def proportion_verdict(difference: float, p_value: float, alpha: float = 0.05) -> str:
    """"better" or "worse" (a against b, by the sign of `difference`) when `p_value` < `alpha`, else "tied":
    a lead counts only when it is significant."""
    _check_level("alpha", alpha)
    return "tied" if p_value >= alpha else ("better" if difference > 0 else "worse")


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


# ----- paired: both arms on the same seeds (episodes paired by seed) ----------------------------------
def sign_test(wins: int, losses: int) -> float:
    """Two-sided p of the sign test: under "no difference" each of the d = wins + losses pairs that differ goes
    either way with probability 1/2, so

        p = min(1, 2 P(X <= min(wins, losses))),  X ~ Binomial(d, 1/2)

    (`scipy.stats.binomtest`). Pairs that do not differ (ties) are left out before; p = 1 with d = 0."""
    if not (is_count(wins) and is_count(losses)):
        raise RivernavError(f"a sign test counts pairs: whole numbers >= 0, got {wins!r} and {losses!r}")
    if wins + losses == 0:
        return 1.0
    return float(binomtest(wins, wins + losses, 0.5).pvalue)


def mcnemar_exact(a_only: int, b_only: int) -> float:
    """Two-sided p of McNemar's exact test: the sign test (`sign_test`) on the discordant pairs (one navigator
    succeeds, the other fails); pairs where both succeed or both fail say nothing. p = 1 with none."""
    if not (is_count(a_only) and is_count(b_only)):
        raise RivernavError(f"discordant counts must be whole numbers >= 0, got {a_only!r} and {b_only!r}")
    return sign_test(a_only, b_only)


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
