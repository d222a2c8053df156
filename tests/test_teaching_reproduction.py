"""rivernav.teaching.reproduction: notebook 09's choice of tables, its paired look and its sentences' pieces."""

import pandas as pd
import pytest

from rivernav.stats import episodes_per_arm, paired_episodes
from rivernav.teaching import reproduction as rep

# hybrid and planner-only on 40 shared seeds per regime: in "open" the hybrid alone succeeds on 10 seeds and
# planner-only alone on 2 (30 and 22 successes); in "narrow" they succeed and fail together (no discordant seed)
OUTCOMES = {"open": {"hybrid": [True] * 30 + [False] * 10, "planner-only": [True] * 20 + [False] * 12 + [True] * 2
                     + [False] * 6},
            "narrow": {"hybrid": [True] * 36 + [False] * 4, "planner-only": [True] * 36 + [False] * 4}}


def _table():
    rows = [{"regime": regime, "navigator": nav, "seed": seed, "success": ok}
            for regime, navs in OUTCOMES.items() for nav, wins in navs.items() for seed, ok in enumerate(wins)]
    return pd.DataFrame(rows)


def test_the_paired_look_counts_the_discordant_seeds_and_sets_them_beside_the_two_proportion_test():
    look = rep.paired_look(_table(), others=("planner-only",)).set_index("regime")
    open_, narrow = look.loc["open"], look.loc["narrow"]
    assert (open_["hybrid only"], open_["other only"], open_.pairs) == (10, 2, 40)
    assert open_.difference == pytest.approx(100 * (30 - 22) / 40)  # points, the same as the rates' difference
    assert open_["McNemar p"] < 0.05 < open_["two-prop p"]  # the pairs resolve what the unpaired test cannot
    assert open_["paired n for 5"] == paired_episodes(12 / 40, 0.05)
    assert open_["two-prop n for 5"] == episodes_per_arm((30 / 40 + 22 / 40) / 2, 0.05)
    assert (narrow["hybrid only"], narrow["other only"], narrow.difference, narrow["McNemar p"]) == (0, 0, 0, 1)


def test_the_paired_look_sentence_names_what_resolves_and_what_is_tied():
    look = rep.paired_look(_table(), others=("planner-only",))
    values = rep.paired_look_values(look)
    assert values["pairs"] == "40" and values["significant"] == 1 and values["compared"] == 2
    assert values["gaps"] == "20"  # the open regime's 20-point gap, the only significant one
    assert values["needs"].startswith("hybrid vs planner-only in narrow ")  # the tie, with the episodes it needs
    assert "open" not in values["needs"]


def test_the_full_sweep_is_this_runs_the_shipped_one_or_the_small_grid_said_so(monkeypatch, capsys):
    live = _table()
    table, made, name = rep.full_sweep("claims", live)
    assert table is live and name == "claims" and made["date"] == "now"
    shipped = live.head(3)
    monkeypatch.setattr(rep, "load_shipped", lambda n: (shipped, {"command": f"sweep {n}"}))
    assert rep.full_sweep("claims-quick", live) == (shipped, {"command": "sweep claims"}, "claims")

    def missing(n):
        raise rep.RivernavError(f"no shipped sweep table {n}.csv")
    monkeypatch.setattr(rep, "load_shipped", missing)
    table, made, name = rep.full_sweep("claims-quick", live)
    assert table is live and name == "claims-quick" and "claims-quick" in made["command"]
    assert rep.larger_sweep("claims-large", "claims-quick", live) == (None, {})
    assert "no claims-large table, so claim 3 is judged without it" in capsys.readouterr().out
    assert rep.larger_sweep("claims-large", "claims-large", live)[0] is live


def _verdicts():
    return pd.DataFrame({"regime": ["paper", "paper", "dense", "dense"], "versus": ["hybrid vs a", "hybrid vs b"] * 2,
                         "verdict": ["tied", "better", "tied", "tied"], "decided_by": ["claims", "claims",
                                                                                         "claims-5pt", "claims-5pt"],
                         "resolvable": [0.12, 0.04, 0.049, 0.061], "difference": [0.02, 0.1, 0.0, -0.01],
                         "episodes_per_arm": [20, 20, 500, 500]})


def test_ties_are_counted_per_deciding_sweep_with_what_they_resolve():
    assert rep.ties_text(_verdicts()) == ("claims: 1 tied pair resolving 12 points; "
                                          "claims-5pt: 2 tied pairs resolving 5-6 points")
    assert rep.ties_text(_verdicts().assign(verdict="better")) == ""


def test_coarse_pairs_are_those_above_five_points_with_the_episodes_a_tie_needs():
    coarse = rep.coarse_pairs(_verdicts())
    assert coarse == ["hybrid vs a in paper (12 points at 20 per arm, by claims; ~116 per arm would resolve 5)",
                      "hybrid vs b in dense (6 points at 500 per arm, by claims-5pt; ~745 per arm would resolve 5)"]
    # a significant gap is named as such, not given an episode count
    assert "significant all the same" in rep.coarse_pairs(_verdicts().assign(verdict="better"))[0]


def test_outcome_lines_and_lowest_rates_read_the_tables_they_are_given():
    outcomes = pd.DataFrame({"regime": ["paper", "paper"], "sweep": ["claims"] * 2, "navigator": ["hybrid", "DQN-only"],
                             "success": [9, 6], "episodes": [10, 10], "land": [1, 0], "vessel": [0, 3],
                             "timeout": [0, 1]})
    assert rep.outcome_lines(outcomes) == ("- **paper** (claims): hybrid 9/10 (1 land); DQN-only 6/10 "
                                           "(3 vessel, 1 timeout)")
    rates = pd.DataFrame({"regime": ["paper", "paper", "dense"], "navigator": ["hybrid", "DQN-only", "hybrid"],
                          "success": [0.97, 0.892, 0.95]})
    assert rep.lowest_per_regime(rates) == "paper: DQN-only 89.2 %; dense: hybrid 95.0 %"
