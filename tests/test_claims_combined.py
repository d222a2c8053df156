"""Claim 3 on `claims`, `claims-large` and `claims-5pt` together: the sweep with the most episodes in a pair's
smaller arm decides every pair it holds both sides of."""

from __future__ import annotations

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.study.claims import robustness_verdict
from rivernav.study.compare import compare_against, compare_combined

OTHERS = ("planner-only", "DQN-only", "planner-shielded", "DQN-route")
SETTINGS = {"paper": {"n_obstacles": 10, "obstacle_speed_ratio": 0.3},
            "dense": {"n_obstacles": 40, "obstacle_speed_ratio": 0.3},
            "dense fast": {"n_obstacles": 40, "obstacle_speed_ratio": 1.2}}


def regime(name, wins, n):
    return [{"regime": name, **SETTINGS[name], "navigator": nav, "success": i < k}
            for nav, k in wins.items() for i in range(n)]


def small_table():
    """20 per arm: the hybrid 19/20 against 16/20 (tied, p 0.15) in dense traffic, all 20/20 in the paper's."""
    dense = {"hybrid": 19, "planner-only": 16, "DQN-only": 16, "planner-shielded": 16, "DQN-route": 16}
    return pd.DataFrame(regime("paper", dict.fromkeys(("hybrid", *OTHERS), 20), 20) + regime("dense", dense, 20))


def large_table(others=OTHERS):
    """100 per arm in dense traffic: the same rates, 95 against 80, now significant (p 0.001)."""
    return pd.DataFrame(regime("dense", {"hybrid": 95, **dict.fromkeys(others, 80)}, 100))


def test_the_large_sweep_turns_a_tie_into_a_lead_and_the_verdict_follows():
    small, large = small_table(), large_table()
    alone = compare_against(small, ["regime"])
    assert set(alone[alone.regime == "dense"].verdict) == {"tied"}
    assert robustness_verdict(alone, ["paper", "dense"])[0] == "not reproduced"
    combined = compare_combined(small, large)
    dense = combined[combined.regime == "dense"]
    assert set(dense.verdict) == {"better"} and set(dense.decided_by) == {"claims-large"}
    assert set(dense.episodes_per_arm) == {100}
    assert dense.resolvable.max() < alone[alone.regime == "dense"].resolvable.min() / 2  # 100 per arm resolve more
    paper = combined[combined.regime == "paper"]
    assert set(paper.decided_by) == {"claims"} and set(paper.episodes_per_arm) == {20}
    assert len(combined) == len(alone)  # one row per (regime, pair), in the small sweep's order
    assert combined[["regime", "other"]].values.tolist() == alone[["regime", "other"]].values.tolist()
    assert robustness_verdict(combined, ["paper", "dense"]) == (
        "reproduced", "significantly better than every half in dense")


def test_a_pair_the_large_sweep_lacks_keeps_the_small_verdict():
    small = small_table()
    small.loc[(small.regime == "dense") & (small.navigator == "DQN-route"), "success"] = False  # 19/20 vs 0/20
    combined = compare_combined(small, large_table(others=OTHERS[:3]))  # no DQN-route in the large sweep
    row = combined[(combined.regime == "dense") & (combined.other == "DQN-route")].iloc[0]
    assert (row.verdict, row.decided_by, row.episodes_per_arm) == ("better", "claims", 20)
    assert set(combined[(combined.regime == "dense") & (combined.other != "DQN-route")].decided_by) == {"claims-large"}
    # the verdict reads the mixed table: better than all four in dense, three by the large sweep, one by the small
    assert robustness_verdict(combined, ["paper", "dense"])[0] == "reproduced"
    still_tied = compare_combined(small_table(), large_table(others=OTHERS[:3]))  # DQN-route stays tied at 20
    assert robustness_verdict(still_tied, ["paper", "dense"])[0] == "partly"


def test_a_regime_only_the_large_sweep_has_is_added_and_names_are_kept():
    large = pd.concat([large_table(), pd.DataFrame(regime("dense fast", {"hybrid": 70, "planner-only": 50}, 100))])
    combined = compare_combined(small_table(), large, names=("claims-rerun", "big"))
    fast = combined[combined.regime == "dense fast"]
    assert fast.other.tolist() == ["planner-only"] and fast.decided_by.tolist() == ["big"]
    assert combined.regime.tolist()[-1] == "dense fast"  # after the small sweep's rows
    assert set(combined[combined.regime == "paper"].decided_by) == {"claims-rerun"}


def test_without_a_large_sweep_the_small_one_decides_every_row():
    small = small_table()
    combined = compare_combined(small, None)
    alone = compare_against(small, ["regime"])
    assert combined.drop(columns=["decided_by", "episodes_per_arm"]).equals(alone)
    assert set(combined.decided_by) == {"claims"} and set(combined.episodes_per_arm) == {20}


def test_tables_of_different_regimes_or_without_the_hybrid_are_refused():
    small, large = small_table(), large_table()
    with pytest.raises(RivernavError, match="regime 'dense' has different settings"):
        compare_combined(small, large.assign(n_obstacles=30))
    live, read_back = small.assign(traffic=None), large.assign(n_obstacles=40.0, traffic=float("nan"))
    assert len(compare_combined(live, read_back)) == len(compare_against(small, ["regime"]))  # 40 = 40.0, None = NaN
    with pytest.raises(RivernavError, match="navigator 'hybrid'"):
        compare_combined(small, large[large.navigator != "hybrid"])
    with pytest.raises(RivernavError, match="needs a 'regime' column"):
        compare_combined(small, large.drop(columns="regime"))


def test_the_shipped_claims_table_combines_with_a_subset_of_itself():
    from rivernav.study.shipped import load_shipped

    try:
        claims, _ = load_shipped("claims")
    except RivernavError:
        pytest.skip("no shipped claims table")
    subset = claims[claims.regime.isin(["dense", "dense fast", "dense noisy"])
                    & claims.navigator.isin(["hybrid", *OTHERS[:3]])].drop(columns="mean_current")
    combined = compare_combined(claims, subset)
    alone = compare_against(claims, ["regime"])
    columns = ["regime", "other", "verdict", "difference", "p_value"]
    assert combined[columns].equals(alone[columns])  # the same episodes decide alike, whichever table holds them
    assert (combined.decided_by == "claims-large").sum() == 3 * 3


def test_of_three_sweeps_the_one_with_the_most_episodes_per_arm_decides_each_pair():
    small, large = small_table(), large_table()
    huge = pd.DataFrame(regime("paper", {"hybrid": 500, "planner-only": 470, "DQN-only": 450}, 500)
                        + regime("dense", {"hybrid": 475, "planner-only": 475}, 500))
    combined = compare_combined(small, large, huge)
    decided = {(r.regime, r.other): (r.decided_by, r.episodes_per_arm, r.verdict) for _, r in combined.iterrows()}
    assert decided[("paper", "planner-only")] == ("claims-5pt", 500, "better")  # 100 % vs 94 % at 500 per arm
    assert decided[("paper", "planner-shielded")] == ("claims", 20, "tied")  # only the small sweep has it
    assert decided[("dense", "planner-only")] == ("claims-5pt", 500, "tied")  # 95 vs 95: overrides claims-large
    assert decided[("dense", "DQN-only")] == ("claims-large", 100, "better")  # claims-5pt lacks DQN-only in dense
    assert combined[["regime", "other"]].values.tolist() == compare_against(small, ["regime"])[
        ["regime", "other"]].values.tolist()  # one row per pair, in the small sweep's order
    equal = compare_combined(small, large, large.assign(), names=("claims", "first", "second"))
    assert set(equal[equal.regime == "dense"].decided_by) == {"second"}  # as many episodes: the later one
    reordered = compare_combined(small, huge, large, names=("claims", "claims-5pt", "claims-large"))
    assert reordered.loc[(reordered.regime == "dense") & (reordered.other == "planner-only"), "decided_by"].item() \
        == "claims-5pt"  # the most episodes decide, not the place in the list
    skipped = compare_combined(small, None, huge)
    assert set(skipped.decided_by) == {"claims", "claims-5pt"}  # an absent table is left out, names keep their places
    with pytest.raises(RivernavError, match="name every table"):
        compare_combined(small, large, huge, names=("a", "b"))
