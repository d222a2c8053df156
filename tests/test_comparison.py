"""The comparison sweep's reading (rivernav.study.comparison): verdicts per regime and rung, winners, sim-to-sim
gaps."""

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.navigation import navigator_entry
from rivernav.study import comparison as C
from rivernav.study.named_sweeps import COMPARISON_NAVIGATORS, SWEEPS


def _table(rates: dict, n: int = 40) -> pd.DataFrame:
    """Episodes: (regime, dynamics, navigator) -> success rate over n episodes."""
    rows = []
    for (regime, rung, nav), rate in rates.items():
        wins = round(rate * n)
        rows += [{"regime": regime, "dynamics": rung, "navigator": nav, "success": i < wins} for i in range(n)]
    return pd.DataFrame(rows)


def test_the_named_sweep_is_every_navigator_on_every_rung():
    spec = SWEEPS["comparison"]
    assert len(spec.conditions()) == 30 and spec.size == 600
    assert {c["dynamics"] for c in spec.conditions()} == set(C.RUNGS)
    for name in COMPARISON_NAVIGATORS:
        navigator_entry(name)


def test_verdicts_winner_and_gap():
    table = _table({("paper", "kinematic", "hybrid"): 1.0, ("paper", "kinematic", "VO"): 0.95,
                    ("paper", "kinematic", "SB-MPC"): 0.5,
                    ("paper", "mmg", "hybrid"): 0.4, ("paper", "mmg", "VO"): 1.0, ("paper", "mmg", "SB-MPC"): 0.4})
    verdicts = C.comparison_verdicts(table).set_index(["dynamics", "other"]).verdict
    assert verdicts["kinematic", "VO"] == "tied" and verdicts["kinematic", "SB-MPC"] == "better"
    assert verdicts["mmg", "VO"] == "worse"
    won = C.winners(table).set_index("dynamics")
    assert pd.isna(won.winner["kinematic"]) and won.leaders["kinematic"] == "hybrid"  # 100 vs 95 %: not resolved
    assert won.winner["mmg"] == "VO"
    gap = C.sim_to_sim(table).set_index("dynamics")
    assert gap.gap["mmg"] == "lower" and gap.difference["mmg"] == pytest.approx(-0.6)


def test_a_table_without_the_cells_is_refused():
    with pytest.raises(RivernavError, match="needs the columns"):
        C.winners(pd.DataFrame({"navigator": ["VO"], "success": [True]}))


def test_a_navigator_alone_in_a_cell_wins_nothing():
    table = _table({("paper", "kinematic", "hybrid"): 1.0})
    assert pd.isna(C.winners(table).winner[0])
    assert C.comparison_verdicts(table).empty


def _dqn(rates: dict, n: int = 100) -> pd.DataFrame:
    """A `dqn_dynamics_episodes` table: rung -> success rate over n episodes."""
    return pd.DataFrame([{"dynamics": rung, "seed": i, "success": i < round(rate * n)}
                         for rung, rate in rates.items() for i in range(n)])


def test_the_gap_of_a_dqn_is_taken_from_the_rung_it_trained_on():
    nomoto = _dqn({"kinematic": 0.6, "nomoto": 0.9, "mmg": 0.85})
    gap = C.dqn_dynamics_gap(nomoto, trained_on="nomoto").set_index("dynamics")
    assert list(gap.index) == ["kinematic", "mmg"] and (gap["nomoto"] == 0.9).all()
    assert gap.gap["kinematic"] == "lower" and gap.gap["mmg"] == "no resolved gap"
    assert gap.difference["kinematic"] == pytest.approx(-0.3)
    assert list(C.dqn_dynamics_gap(nomoto).dynamics) == ["nomoto", "mmg"]  # default: against kinematic
    with pytest.raises(RivernavError, match="base rung"):
        C.sim_to_sim(nomoto.assign(regime="r", navigator="n"), "n", base="rk4")


def test_two_dqns_side_by_side_per_rung():
    kin = _dqn({"kinematic": 0.9, "nomoto": 0.7, "mmg": 0.7})
    nom = _dqn({"kinematic": 0.88, "nomoto": 0.9, "mmg": 0.72})
    side = C.trained_on_table({"kinematic": kin, "nomoto": nom}).set_index("dynamics")
    assert side["trained kinematic"]["nomoto"] == 0.7 and side["trained nomoto"]["nomoto"] == 0.9
    assert side.verdict["nomoto"] == "better" and side.verdict["kinematic"] == "tied"  # the second against the first
    assert side.difference["nomoto"] == pytest.approx(0.2)
    assert "verdict" not in C.trained_on_table({"kinematic": kin})
