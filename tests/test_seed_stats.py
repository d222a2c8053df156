"""Claim 4 over training seeds, rliable's statistics (rivernav.study.seed_stats): intervals, profile, improvement,
the ten-seed rule, and the shipped figures recomputed to the last digit."""

import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from rivernav.errors import RivernavError
from rivernav.study import seed_stats as S

TEN = [0.93, 0.81, 0.87, 0.90, 0.85, 0.88, 0.79, 0.91, 0.86, 0.84]


def test_bootstrap_is_rliables_stratified_percentile_interval_on_one_task():
    # one task: the stratified bootstrap is the plain one over runs, so scipy's percentile bootstrap on the
    # same Generator stream gives the same interval to the last digit
    scores = S.as_scores(TEN)
    got = S.iqm_interval(scores, seed=5, reps=4000)
    ref = stats.bootstrap((scores.ravel(),), lambda a, axis: stats.trim_mean(a, 0.25, axis=axis), n_resamples=4000,
                          method="percentile", random_state=np.random.default_rng(5)).confidence_interval
    assert (got["low"], got["high"]) == (ref.low, ref.high)
    assert got["iqm"] == pytest.approx(np.mean(sorted(TEN)[2:8]))  # 25 % trimmed at each end: 6 of 10 remain


def test_stratified_resampling_keeps_each_task_to_its_own_runs():
    scores = np.array([[0.0, 10.0], [1.0, 11.0], [2.0, 12.0]])
    boot = S._resample(scores, 200, np.random.default_rng(0))
    assert set(np.unique(boot[:, :, 0])) <= {0.0, 1.0, 2.0} and set(np.unique(boot[:, :, 1])) <= {10.0, 11.0, 12.0}
    assert not np.array_equal(boot[:, :, 0] + 10.0, boot[:, :, 1])  # the tasks are drawn independently


def test_probability_of_improvement_counts_ties_as_half():
    x, y = S.as_scores([0.9, 0.8, 0.7]), S.as_scores([0.8])
    est = S.improvement(x, y, reps=2000)
    assert est["probability"] == pytest.approx(0.5)  # (1 + 0.5 + 0) / 3
    assert est["low"] < 0.5 < est["high"] and S.improvement_verdict(est, "VO") == "tie"
    above = S.improvement(S.as_scores([0.9, 0.95]), y, reps=500)
    assert above["probability"] == 1.0 and above["low"] == 1.0
    assert S.improvement_verdict(above, "VO") == "hybrid better"
    below = S.improvement(S.as_scores([0.6, 0.7]), y, reps=500)
    assert S.improvement_verdict(below, "SB-MPC") == "SB-MPC better"


def test_profile_counts_a_seed_at_exactly_tau():
    profile = S.performance_profile(S.as_scores([0.8, 0.9]), taus=[0.8, 0.85, 0.95], reps=500)
    assert list(profile.share) == [1.0, 0.5, 0.0]
    assert (profile.low <= profile.share).all() and (profile.share <= profile.high).all()


def test_ten_seed_rule():
    assert S.ten_seed_verdict(True, pd.Series(TEN))[0] == "reproduced"  # IQM low end 0.83, 9 of 10 at 0.8
    assert S.ten_seed_verdict(False, pd.Series(TEN))[0] == "not reproduced"
    two_short = [0.93, 0.78, 0.87, 0.90, 0.85, 0.88, 0.79, 0.91, 0.86, 0.84]
    assert S.ten_seed_verdict(True, pd.Series(two_short))[0] == "partly"  # IQM 0.867 >= 0.8, only 8 of 10
    low = [0.7, 0.75, 0.8, 0.78, 0.72, 0.9, 0.76, 0.74, 0.79, 0.81]
    assert S.ten_seed_verdict(True, pd.Series(low))[0] == "not reproduced"
    with pytest.raises(RivernavError, match="ten-seed rule needs 10"):
        S.ten_seed_verdict(True, pd.Series(TEN[:9]))


def test_bad_scores_are_refused():
    with pytest.raises(RivernavError, match=r"in \[0, 1\]"):
        S.as_scores([0.5, 93.0])


def test_navigator_scores_one_run_per_training_seed():
    episodes = pd.DataFrame({"navigator": ["hybrid"] * 4 + ["VO"] * 2, "training_seed": [3, 3, 4, 4, None, None],
                             "success": [1, 1, 1, 0, 1, 0]})
    scores = S.navigator_scores(episodes)
    assert scores["hybrid"].ravel().tolist() == [1.0, 0.5] and scores["VO"].ravel().tolist() == [0.5]


def test_shipped_figures_reproduce_to_the_last_digit():
    path = S.summary_path()
    if not path.is_file():
        pytest.skip("no shipped rliable.json")
    shipped = json.loads(path.read_text())
    assert S.shipped_summary() == shipped
    assert shipped["held_out"] == [float(v) for v in S.shipped_inputs()[0]]  # the seeds' own JSONs, none left out


def test_table1_mismatches_name_the_seed_and_setting():
    table1 = {"gamma": {"value": 0.9}, "replay_buffer_size": {"value": 20000}, "batch_size": {"value": 32},
              **{k: {"value": 1} for k in S.TABLE1_SETTINGS if k not in ("gamma", "replay_buffer_size", "batch_size")}}
    good = {S.TABLE1_SETTINGS[k]: v["value"] for k, v in table1.items()}
    assert S.table1_mismatches({0: good, 1: dict(good)}, table1) == []
    assert S.table1_mismatches({0: good, 4: {**good, "buffer_size": 10000}}, table1) == [
        "seed 4: replay_buffer_size 10000 != 20000"]


def test_pooled_test_pools_every_seed_of_the_hybrid():
    episodes = pd.DataFrame({"navigator": ["hybrid"] * 40 + ["VO"] * 20,
                             "training_seed": [0] * 20 + [1] * 20 + [None] * 20,
                             "success": [1] * 38 + [0] * 2 + [1] * 10 + [0] * 10})
    pooled = S.pooled_test(episodes, "hybrid", "VO")
    assert pooled["episodes"] == [40, 20] and pooled["difference"] == pytest.approx(0.95 - 0.5)
    assert pooled["reading"] == "better" and pooled["p_value"] < 0.001
