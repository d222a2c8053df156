"""The smallest difference a comparison's episodes resolve: hand-computed values, edges and bad input."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.stats import episodes_per_arm, pair_resolvable_difference, resolvable_difference
from rivernav.study.compare import compare_navigators

Z = 1.959964 + 0.841621  # z_0.975 + z_0.80: two-sided 5 %, 80 % power


def test_resolvable_difference_matches_hand_computed_values():
    # n = 100 per arm at 95 %: 2.8016 * sqrt(0.95 * 0.05 * 0.02) = 2.8016 * 0.030822 = 0.0864
    assert resolvable_difference(0.95, 100, 100) == pytest.approx(0.0864, abs=5e-4)
    # n = 20 per arm at 70 %: 2.8016 * sqrt(0.7 * 0.3 * 0.1) = 2.8016 * 0.14491 = 0.406
    assert resolvable_difference(0.7, 20, 20) == pytest.approx(0.406, abs=5e-4)
    # unequal arms: 1/100 + 1/20 = 0.06; at 50 %: 2.8016 * sqrt(0.25 * 0.06) = 0.3431
    assert resolvable_difference(0.5, 100, 20) == pytest.approx(Z * math.sqrt(0.25 * 0.06), rel=1e-5)
    # stricter tests need more: alpha 1 %, 90 % power: (2.5758 + 1.2816) * 0.030822
    assert resolvable_difference(0.95, 100, 100, alpha=0.01, power=0.9) == pytest.approx(0.1189, abs=5e-4)
    assert resolvable_difference(0.3, 40, 40) == pytest.approx(resolvable_difference(0.7, 40, 40))  # symmetric


def test_episodes_per_arm_inverts_the_formula():
    assert episodes_per_arm(0.7, 0.05) == 1319  # 2 * 0.21 * 2.8016^2 / 0.05^2 = 1318.4 -> up
    assert episodes_per_arm(0.95, 0.0864) == 100
    n = episodes_per_arm(0.9, 0.05)
    assert resolvable_difference(0.9, n, n) <= 0.05 < resolvable_difference(0.9, n - 1, n - 1)
    with pytest.raises(RivernavError, match="difference must lie strictly between 0 and 1"):
        episodes_per_arm(0.9, 5)  # points, not a fraction


def test_pair_resolution_at_the_pooled_rate_and_at_the_edges():
    assert pair_resolvable_difference(14, 20, 14, 20) == pytest.approx(resolvable_difference(0.7, 20, 20))
    assert pair_resolvable_difference(19, 20, 13, 20) == pytest.approx(resolvable_difference(0.8, 20, 20))
    # no failure on either side: the rule of succession, (40 + 1) / (40 + 2), not a spread of zero
    everything = pair_resolvable_difference(20, 20, 20, 20)
    assert everything == pytest.approx(Z * math.sqrt(41 / 42 * 1 / 42 * 0.1), rel=1e-5)
    assert 0.13 < everything < pair_resolvable_difference(20, 20, 19, 20)  # about what one failure resolves
    assert pair_resolvable_difference(0, 20, 0, 20) == pytest.approx(everything)  # no success: the mirror image


@pytest.mark.parametrize("call, message", [
    (lambda: resolvable_difference(1.0, 20, 20), "strictly between 0 and 1 .at 0 or 1 there is no spread"),
    (lambda: resolvable_difference(0.0, 20, 20), "pair_resolvable_difference"),
    (lambda: resolvable_difference(0.5, 0, 20), "episodes on both sides"),
    (lambda: resolvable_difference(0.5, 20, 2.5), "episodes on both sides"),
    (lambda: pair_resolvable_difference(0, 0, 3, 5), "episodes on both sides"),
    (lambda: pair_resolvable_difference(6, 5, 3, 5), "between 0 and the episodes"),
    (lambda: resolvable_difference(0.5, 20, 20, alpha=5), "alpha must lie strictly between 0 and 1"),
    (lambda: resolvable_difference(0.5, 20, 20, power=80), "power must lie strictly between 0 and 1"),
])
def test_bad_input_is_one_clear_error(call, message):
    with pytest.raises(RivernavError, match=message):
        call()


def test_each_comparison_row_carries_what_it_resolves():
    def cell(count, hybrid_wins, planner_wins, n):
        return [{"n_obstacles": count, "navigator": nav, "success": i < wins}
                for nav, wins in (("hybrid", hybrid_wins), ("planner-only", planner_wins)) for i in range(n)]

    table = pd.DataFrame(cell(5, 19, 16, 20) + cell(40, 95, 95, 100) + cell(10, 20, 20, 20))
    rows = compare_navigators(table, ["n_obstacles"]).set_index("n_obstacles")
    assert rows.verdict.tolist() == ["tied", "tied", "tied"]
    # 19/20 vs 16/20 tied: pooled 87.5 %, too few episodes to resolve anything under 29 points
    assert rows.resolvable[5] == pytest.approx(Z * math.sqrt(0.875 * 0.125 * 0.1), rel=1e-5)
    assert rows.resolvable[40] == pytest.approx(0.0864, abs=5e-4)  # 95 vs 95 of 100: no gap of 9 points
    assert rows.resolvable[10] == pytest.approx(pair_resolvable_difference(20, 20, 20, 20))
