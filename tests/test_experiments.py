"""The statistics the reproduction reports: Wilson intervals and per-group success tables."""

import pandas as pd
import pytest

from rivernav import RivernavError
from rivernav.stats import wilson_interval
from rivernav.study.compare import success_rates
from rivernav.study.profiles import experiment_size


def test_wilson_interval_matches_the_closed_form_at_the_extremes():
    z2 = 1.96**2
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z2 / (10 + z2))
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(10 / (10 + z2))
    for n in (1, 7, 30, 100, 1000):  # the interval always holds the rate itself (error bars never negative)
        assert wilson_interval(n, n)[1] == 1.0 and wilson_interval(0, n)[0] == 0.0
    lo, hi = wilson_interval(47, 100)
    assert lo < 0.47 < hi and hi - lo == pytest.approx(0.19, abs=0.01)  # ~ 2 x 1.96 x sqrt(p q / n)


def test_success_rates_count_outcomes_per_group():
    table = pd.DataFrame({
        "navigator": ["a", "a", "a", "b", "b"],
        "success": [True, False, False, True, True],
        "outcome": ["success", "land", "vessel", "success", "success"],
    })
    rates = success_rates(table, ["navigator"]).set_index("navigator")
    assert rates.loc["a", "success"] == pytest.approx(1 / 3) and rates.loc["b", "success"] == 1.0
    assert (rates.loc["a", ["land", "vessel", "timeout"]] == [1, 1, 0]).all()
    assert rates.loc["a", "success_lo"] < 1 / 3 < rates.loc["a", "success_hi"]


def test_unknown_profile_names_the_known_ones():
    with pytest.raises(RivernavError, match="quick"):
        experiment_size("huge")


def test_tune_fusion_sails_every_setting_on_validation_seeds_only():
    from rivernav.dqn import evaluation_seeds, validation_seeds
    from rivernav.study.navigation_runs import tune_fusion

    class IndifferentAgent:  # every heading alike: the route and the shields decide
        def q_values(self, obs):
            return [0.0] * 5

    table = tune_fusion(IndifferentAgent(), margins=[0.5], land_stops=[60.0], episodes=1, vessel_stops=[0.0, 1.5],
                        vessel_horizons=[60.0], progress=False)
    assert list(table.vessel_stop_radii) == [0.0, 1.5] and set(table.vessel_horizon_s) == {60.0}
    assert set(table.seed) == set(validation_seeds(1)) and not set(table.seed) & set(evaluation_seeds(100))
    assert {"q_margin", "land_stop_m", "success", "outcome", "decision_latency"} <= set(table.columns)


def test_planner_comparison_on_two_workers_plans_the_same_routes_as_in_order(tmp_path):
    """Counted work makes every job's route independent of where it ran: only the timings may differ."""
    from rivernav.planning import Budget
    from rivernav.study.planner_runs import run_planner_comparison, run_planner_sweep
    from rivernav.study.profiles import ExperimentSize

    size = ExperimentSize(seeds=2, planner_budget=Budget(batches=2, iterations=300, seconds=30.0), episodes=1,
                          encounter_episodes=1, maps=("achao",))
    serial = run_planner_comparison(size, progress=False)
    spread = run_planner_sweep(size, tmp_path / "jobs", n_workers=2, progress=False)
    assert len(serial) == 2 * 2 * serial.planner.nunique() and serial.success.all()
    timing = ["time_to_first_s"]
    pd.testing.assert_frame_equal(serial.drop(columns=timing), spread.drop(columns=timing))
    again = run_planner_sweep(size, tmp_path / "jobs", n_workers=2, progress=False)
    pd.testing.assert_frame_equal(spread, again)  # read back from the folder: the same table, timings included
