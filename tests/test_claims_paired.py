"""The paired look: two navigators on the same seeds, McNemar's exact test, Newcombe's interval of the paired
difference and what the pairs resolve (Connor 1987), against hand computations and a textbook example."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.stats import (
    connor_pairs,
    mcnemar_exact,
    pair_resolvable_difference,
    paired_episodes,
    paired_interval,
    paired_resolvable_difference,
)
from rivernav.study.compare import compare_against, compare_paired, paired_against

Z_A, Z_B = 1.959964, 0.841621  # z_0.975, z_0.80


def test_mcnemar_exact_matches_the_binomial_sum_by_hand():
    # 6 against 16 discordant pairs: 2 * (C(22,0) + ... + C(22,6)) / 2^22
    # = 2 * (1 + 22 + 231 + 1540 + 7315 + 26334 + 74613) / 4194304 = 220112 / 4194304
    assert mcnemar_exact(6, 16) == pytest.approx(220112 / 4194304, rel=1e-9)
    assert mcnemar_exact(16, 6) == mcnemar_exact(6, 16)  # two-sided: which side wins does not matter
    assert mcnemar_exact(0, 3) == pytest.approx(2 / 8)  # 3 discordant pairs, all one way: p = 2 * (1/2)^3
    assert mcnemar_exact(6, 0) == pytest.approx(2 / 64)  # the fewest one-way pairs that reach p < 0.05
    assert mcnemar_exact(5, 0) == pytest.approx(2 / 32)
    assert mcnemar_exact(4, 4) == 1.0
    assert mcnemar_exact(0, 0) == 1.0  # no discordant pair: no evidence either way


def test_newcombe_interval_reproduces_the_textbook_example():
    # Complete response before and after consolidation therapy (Cavo et al. 2012), the paired example of
    # Fagerland, Lydersen & Laake, Statistical Analysis of Contingency Tables (2017), ch. 8: 59 both,
    # 6 and 16 discordant, 80 neither; Newcombe's square-and-add interval -0.1186 to -0.0046 (as its R
    # package contingencytables prints it, Newcombe_square_and_add_CI_paired_2x2).
    lo, hi = paired_interval(59, 6, 16, 80)
    assert (lo, hi) == (pytest.approx(-0.1186, abs=5e-5), pytest.approx(-0.0046, abs=5e-5))
    assert lo < (6 - 16) / 161 < hi
    assert paired_interval(59, 16, 6, 80) == (pytest.approx(-hi), pytest.approx(-lo))  # a and b swapped


@pytest.mark.parametrize("counts", [(100, 0, 0, 0), (97, 0, 3, 0), (0, 0, 0, 20), (0, 20, 0, 0), (10, 3, 3, 4)])
def test_the_interval_holds_the_difference_and_keeps_a_width_at_the_edges(counts):
    both, a_only, b_only, neither = counts
    n = sum(counts)
    lo, hi = paired_interval(*counts)
    assert -1 <= lo <= (a_only - b_only) / n <= hi <= 1
    assert hi - lo > 0.02  # no collapse to a point at 0 discordant pairs or at 0 % / 100 %
    if a_only == b_only == 0:
        assert lo < 0 < hi


def test_the_resolvable_difference_is_connors_formula_solved_for_delta():
    # 13 of 100 pairs discordant: delta = sqrt(psi) (z_a sqrt(n) + z_b sqrt(n - z_a^2 + z_b^2)) / (n + z_b^2)
    # = 0.36056 * (19.59964 + 0.841621 * 9.8342) / 100.70833 = 0.09983
    closed = math.sqrt(0.13) * (Z_A * 10 + Z_B * math.sqrt(100 - Z_A**2 + Z_B**2)) / (100 + Z_B**2)
    assert paired_resolvable_difference(13, 100) == pytest.approx(closed, rel=1e-6)
    assert closed == pytest.approx(0.0998, abs=5e-4)
    for d, n in ((13, 100), (41, 100), (3, 100), (0, 100), (7, 20), (60, 60)):
        delta = paired_resolvable_difference(d, n)
        assert connor_pairs(delta, d / n) == pytest.approx(n, rel=1e-6)  # plugged back: exactly n pairs
    # 5 points at 13 % discordance: (1.959964 * 0.36056 + 0.841621 * sqrt(0.13 - 0.0025))^2 / 0.0025 = 405.8
    assert paired_episodes(0.13, 0.05) == 406
    assert paired_episodes(0.13, paired_resolvable_difference(13, 100)) == 100


def test_few_discordant_pairs_resolve_more_but_never_a_gap_wider_than_their_share():
    resolved = [paired_resolvable_difference(d, 100) for d in range(0, 101)]
    assert all(x <= y + 1e-12 for x, y in zip(resolved, resolved[1:]))  # shrinks with the discordance
    assert resolved[40] < pair_resolvable_difference(60, 100, 60, 100)  # pairing helps below 2 p (1 - p) = 48 %
    # a gap delta needs a share delta of discordant pairs, so 0-3 discordant pairs of 100 resolve what
    # pairs all won by one side would: sqrt(n delta) = z_a + z_b sqrt(1 - delta), about 7.7 points
    assert resolved[0] == pytest.approx(resolved[3], rel=1e-9) and resolved[0] == pytest.approx(0.0767, abs=5e-4)
    assert math.sqrt(100 * resolved[0]) == pytest.approx(Z_A + Z_B * math.sqrt(1 - resolved[0]), rel=1e-6)
    assert resolved[3] > 0.05  # not Connor's plug-in at psi = 3 % (4.8 points: a gap 3 % of pairs cannot hold)
    assert paired_episodes(0.03, 0.05) == paired_episodes(0.0, 0.05) == 155  # the share 5 points need, not 3 %
    assert paired_resolvable_difference(5, 5) == math.inf  # 5 of 5 one way: p = 2 / 32, never below 5 %
    assert paired_resolvable_difference(6, 6) < 1  # 6 of 6: p = 2 / 64 < 5 %
    assert paired_resolvable_difference(6, 6, alpha=0.03) == math.inf  # but not < 3 %
    assert paired_resolvable_difference(13, 100, alpha=0.01, power=0.9) > resolved[13]


def seeds_table(outcomes: dict[str, str], seeds=None, **settings) -> pd.DataFrame:
    """One row per (navigator, seed): outcomes maps a navigator to a string of 1s and 0s, one per seed."""
    seeds = seeds or range(100, 100 + len(next(iter(outcomes.values()))))
    return pd.DataFrame([{**settings, "navigator": nav, "seed": seed, "success": flag == "1"}
                         for nav, flags in outcomes.items() for seed, flag in zip(seeds, flags)])


def test_compare_paired_pairs_rows_by_seed_not_by_position():
    # 40 seeds: hybrid wins 0-29, planner-only 8-35; so 8 hybrid-only, 6 planner-only, 22 both, 4 neither
    dense = seeds_table({"hybrid": "1" * 30 + "0" * 10, "planner-only": "0" * 8 + "1" * 28 + "0" * 4}, regime="dense")
    paper = seeds_table({"hybrid": "11111", "planner-only": "11111"}, regime="paper")
    same = seeds_table({"hybrid": "1111100000", "planner-only": "1111100000"}, regime="same")
    same = pd.concat([same[same.navigator == "hybrid"], same[same.navigator != "hybrid"][::-1]])  # listed backwards
    table = pd.concat([dense.sample(frac=1, random_state=3), paper, same])  # rows shuffled: seeds pair them
    rows = compare_paired(table, ["regime"]).set_index("regime")
    d = rows.loc["dense"]
    assert (d.pairs, d.a_only, d.b_only) == (40, 8, 6)
    assert (d.hybrid, d["planner-only"], d.difference) == (0.75, 0.7, pytest.approx(0.05))
    assert d.p_value == pytest.approx(mcnemar_exact(8, 6))
    assert (d.diff_lo, d.diff_hi) == paired_interval(22, 8, 6, 4)
    assert d.resolvable == pytest.approx(paired_resolvable_difference(14, 40))  # all 14 discordant pairs
    assert d.resolvable > paired_resolvable_difference(8, 40) + 0.05  # 35 % discordant, not the 20 % one side won
    assert (rows.loc["same"].a_only, rows.loc["same"].b_only) == (0, 0)  # by position they would be 5 and 5
    p = rows.loc["paper"]
    assert (p.a_only, p.b_only, p.p_value, p.resolvable) == (0, 0, 1.0, math.inf)  # 5 pairs resolve nothing


def test_seeds_that_do_not_match_are_one_clear_error():
    hybrid = seeds_table({"hybrid": "1101"}, regime="dense")
    other = seeds_table({"planner-only": "1101"}, seeds=[100, 101, 102, 999], regime="dense")
    with pytest.raises(RivernavError, match=r"did not sail the same seeds in regime='dense' \(2 seed.*"
                                            r"one sweep.*compare_navigators"):
        compare_paired(pd.concat([hybrid, other]), ["regime"])
    twice = pd.concat([hybrid, hybrid.assign(navigator="planner-only")] * 2)
    with pytest.raises(RivernavError, match="sails seed.*more than once in regime='dense'.*to `by`"):
        compare_paired(twice, ["regime"])
    with pytest.raises(RivernavError, match="needs a 'seed' column"):
        compare_paired(hybrid.drop(columns="seed"), ["regime"])
    with pytest.raises(RivernavError, match="navigator 'planner-only' is not in the table"):
        compare_paired(hybrid, ["regime"])


@pytest.mark.parametrize("call, message", [
    (lambda: mcnemar_exact(-1, 3), "whole numbers >= 0"),
    (lambda: paired_interval(0, 0, 0, 0), "at least one pair"),
    (lambda: paired_resolvable_difference(11, 10), "0 <= discordant <= n"),
    (lambda: paired_episodes(0.1, 5), "a fraction, 0.05 = 5 points"),
    (lambda: paired_episodes(1.5, 0.05), "discordance must be a share"),
    (lambda: connor_pairs(0.05, 0.1, power=80), "power must lie strictly between 0 and 1"),
])
def test_bad_input_is_one_clear_error(call, message):
    with pytest.raises(RivernavError, match=message):
        call()


def test_the_shipped_large_sweep_read_as_pairs():
    from rivernav.study.shipped import load_shipped

    try:
        large, _ = load_shipped("claims-large")
    except RivernavError:
        pytest.skip("no shipped claims-large table")
    paired = paired_against(large, ["regime"]).set_index(["regime", "other"])
    shielded = paired.loc[("dense", "planner-shielded")]
    assert (shielded.a_only, shielded.b_only, shielded.p_value) == (0, 3, 0.25)  # 95 vs 98: 3 seeds disagree
    unpaired = compare_against(large, ["regime"]).set_index(["regime", "other"])
    assert paired.difference.to_numpy() == pytest.approx(unpaired.loc[paired.index].difference.to_numpy())
    others = set(paired.index.get_level_values("other"))
    assert (paired.pairs == 100).all() and set(paired.versus) == {f"hybrid vs {o}" for o in others} and len(others) == 3
