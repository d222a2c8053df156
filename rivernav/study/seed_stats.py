"""Claim 4 over ten training seeds, the rliable way (Agarwal et al., "Deep RL at the edge of the statistical
precipice", NeurIPS 2021): interquartile mean, stratified-bootstrap intervals, performance profile and the
probability of improvement of the DQN hybrid over each classical avoider; the rules of
data/training_seeds/claim4_rule.md, written before the runs (`ten_seed_verdict`, declared here as the claim
`convergence-ten-seeds` of `rivernav.study.claims`, beside the estimators it reads). STABLE_SUCCESS is the
three-seed rule's threshold (`rivernav.study.claims.convergence_verdict`).

Scores are a (runs x tasks) matrix, as rliable takes them; here one task (the held-out episodes of the paper
world) and one run per training seed. The point estimates are rliable's own (`rliable.metrics.aggregate_iqm`,
`rliable.metrics.probability_of_improvement`). The intervals are rliable's stratified bootstrap (resample the
runs with replacement within each task, percentile interval), written here on a seeded numpy Generator:
rliable's `library` module needs `arch` < 8, which cannot be imported beside the kit's pandas 3
(`pandas.util._decorators.deprecate_kwarg` changed its signature), and it draws from numpy's global state.
`tests/test_seed_stats.py` checks the bootstrap against scipy's on one task.

Every figure is a function of the shipped files alone (data/training_seeds/seed_<s>.json and
held_out_navigators.csv) and of BOOTSTRAP_SEED, so `claim4_summary()` gives the same numbers to the last
digit on any machine.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from rliable import metrics

from rivernav.errors import RivernavError
from rivernav.study.claims import STABLE_SUCCESS, claim  # the IQM's lower end must reach the three-seed rule's

BOOTSTRAP_SEED = 23  # our choice (the number), fixed so every interval reproduces to the last digit
BOOTSTRAP_REPS = 50_000  # rliable's default for get_interval_estimates
CONFIDENCE = 0.95  # rliable's default interval size
SEED_RULE_RUNS = 10  # training seeds the ten-seed rule needs (issue 23 item 4)
PROFILE_SHARE = 0.9  # share of seeds at or above STABLE_SUCCESS (9 of 10) for "reproduced"
PROFILE_TAUS = np.round(np.linspace(0.0, 1.0, 101), 2)  # the performance profile's thresholds


def as_scores(values) -> np.ndarray:
    """A (runs x 1) float matrix of scores in [0, 1] (one task), from a list, Series or array of run scores."""
    scores = np.asarray(values, dtype=float).reshape(-1, 1)
    if scores.size == 0 or not np.all(np.isfinite(scores)) or scores.min() < 0 or scores.max() > 1:
        raise RivernavError(f"scores must be success rates in [0, 1], one per run, got {np.ravel(scores)!r}")
    return scores


def _resample(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    """(reps, runs, tasks): each task's runs drawn with replacement, independently per task (stratified)."""
    runs, tasks = scores.shape
    index = rng.integers(0, runs, size=(reps, runs, tasks))
    return scores[index, np.arange(tasks)[None, None, :]]


def _interval(samples: np.ndarray) -> tuple[float, float]:
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(samples, [tail, 100 - tail])
    return float(low), float(high)


def iqm(scores: np.ndarray) -> float:
    return float(metrics.aggregate_iqm(scores))


def iqm_interval(scores: np.ndarray, seed: int = BOOTSTRAP_SEED, reps: int = BOOTSTRAP_REPS) -> dict:
    """The IQM of `scores` (runs x tasks) and its stratified-bootstrap percentile interval."""
    from scipy.stats import trim_mean

    boot = _resample(scores, reps, np.random.default_rng(seed))
    values = trim_mean(boot.reshape(reps, -1), 0.25, axis=1)  # aggregate_iqm of each resample
    low, high = _interval(values)
    return {"iqm": iqm(scores), "low": low, "high": high}


def performance_profile(scores: np.ndarray, taus=PROFILE_TAUS, seed: int = BOOTSTRAP_SEED,
                        reps: int = BOOTSTRAP_REPS) -> pd.DataFrame:
    """Share of runs with a score at least tau, per tau, with its bootstrap band (`low`, `high`).

    At least (>=), as the written rule says: rliable's `run_score_deviation` counts strictly above tau,
    which differs only where a seed's success equals a tau exactly."""
    taus = np.asarray(taus, dtype=float)
    boot = _resample(scores, reps, np.random.default_rng(seed)).reshape(reps, -1)
    tail = 100 * (1 - CONFIDENCE) / 2
    rows = []
    for tau in taus:
        shares = (boot >= tau).mean(axis=1)
        low, high = np.percentile(shares, [tail, 100 - tail])
        rows.append({"tau": float(tau), "share": float((scores >= tau).mean()), "low": float(low), "high": float(high)})
    return pd.DataFrame(rows)


def improvement(scores_x: np.ndarray, scores_y: np.ndarray, seed: int = BOOTSTRAP_SEED,
                reps: int = BOOTSTRAP_REPS) -> dict:
    """P(X > Y) (rliable: the Mann-Whitney statistic per task, a tie counting a half, averaged over tasks) and
    its interval, X's and Y's runs resampled independently within each task."""
    rng = np.random.default_rng(seed)
    boot_x, boot_y = _resample(scores_x, reps, rng), _resample(scores_y, reps, rng)
    greater = (boot_x[:, :, None, :] > boot_y[:, None, :, :]).mean(axis=(1, 2))
    equal = (boot_x[:, :, None, :] == boot_y[:, None, :, :]).mean(axis=(1, 2))
    values = (greater + 0.5 * equal).mean(axis=1)
    low, high = _interval(values)
    return {"probability": float(metrics.probability_of_improvement(scores_x, scores_y)), "low": low, "high": high}


# ----- the verdicts of data/training_seeds/claim4_rule.md ------------------------------------------
@claim("convergence-ten-seeds", "the IQM of the DQN's held-out success over ten training seeds, its stratified-"
       "bootstrap interval and the share of seeds at STABLE_SUCCESS (rliable)", paper_id="convergence")
def ten_seed_verdict(table_matches: bool, held_out: pd.Series, seed: int = BOOTSTRAP_SEED) -> tuple[str, str]:
    """(verdict, reason) of claim 4 over ten seeds: reproduced if the IQM's 95 % interval lies at or above
    STABLE_SUCCESS and at least PROFILE_SHARE of the seeds reach it; partly if the IQM itself does; else not
    reproduced. Fewer than SEED_RULE_RUNS seeds: a RivernavError (this rule does not decide)."""
    if len(held_out) < SEED_RULE_RUNS:
        raise RivernavError(f"the ten-seed rule needs {SEED_RULE_RUNS} training seeds, got {len(held_out)}; train the "
                            f"rest with `python benchmarks/training_seeds.py --seeds ...` (data/training_seeds/)")
    scores = as_scores(held_out)
    est = iqm_interval(scores, seed)
    share = float((scores >= STABLE_SUCCESS).mean())
    reason = (f"IQM {est['iqm']:.3f} (95 % interval {est['low']:.3f}-{est['high']:.3f}) over {len(held_out)} seeds; "
              f"{share:.0%} of seeds at or above {STABLE_SUCCESS:.0%}")
    if not table_matches:
        return "not reproduced", f"Table 1 not matched; {reason}"
    if est["low"] >= STABLE_SUCCESS and share >= PROFILE_SHARE:
        return "reproduced", reason
    if est["iqm"] >= STABLE_SUCCESS:
        return "partly", reason
    return "not reproduced", reason


def improvement_verdict(estimate: dict, other: str) -> str:
    """"hybrid better" / "<other> better" / "tie" from P(hybrid > other)'s interval against 0.5."""
    if estimate["low"] > 0.5:
        return "hybrid better"
    if estimate["high"] < 0.5:
        return f"{other} better"
    return "tie"


def navigator_scores(episodes: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per navigator, its runs' held-out success (runs x 1): the hybrid one run per training seed, each
    deterministic avoider one run; from `held_out_navigators.csv`'s episode rows."""
    need = {"navigator", "training_seed", "success"}
    if not need <= set(episodes):
        raise RivernavError(f"held-out navigator episodes need columns {sorted(need)}, got {sorted(episodes)}")
    rates = episodes.groupby(["navigator", "training_seed"], dropna=False, sort=True).success.mean()
    return {name: as_scores(rates.loc[name].to_numpy()) for name in rates.index.get_level_values(0).unique()}


def pooled_test(episodes: pd.DataFrame, a: str, b: str) -> dict:
    """The kit's two-proportion test (`rivernav.stats`) of `a` against `b` on their pooled held-out episodes (every
    training seed's of the hybrid together): shown beside P(a > b), deciding nothing (claim4_rule.md)."""
    from rivernav.stats import proportion_verdict, two_proportion_test

    x, y = episodes[episodes.navigator == a].success, episodes[episodes.navigator == b].success
    diff, p = two_proportion_test(int(x.sum()), len(x), int(y.sum()), len(y))
    return {"episodes": [len(x), len(y)], "difference": diff, "p_value": p, "reading": proportion_verdict(diff, p)}


def claim4_summary(held_out: pd.Series, episodes: pd.DataFrame | None = None, seed: int = BOOTSTRAP_SEED) -> dict:
    """Every figure of claim 4's rliable reading from the shipped results: the DQN's held-out success per seed,
    its IQM and interval, the share of seeds at 0.8, and (with the navigators' episodes) each navigator's
    success and P(hybrid > avoider) with its interval and verdict."""
    scores = as_scores(held_out)
    out = {"seeds": [int(s) for s in held_out.index], "held_out": [float(v) for v in held_out],
           "dqn": iqm_interval(scores, seed), "share_at_stable": float((scores >= STABLE_SUCCESS).mean()),
           "bootstrap": {"seed": seed, "reps": BOOTSTRAP_REPS, "confidence": CONFIDENCE}}
    if episodes is not None:
        navs = navigator_scores(episodes)
        out["navigators"] = {name: {"runs": int(len(s)), "success": [float(v) for v in s.ravel()],
                                    **iqm_interval(s, seed)} for name, s in navs.items()}
        if "hybrid" in navs:
            out["improvement"] = {}
            for other in sorted(set(navs) - {"hybrid"}):
                est = improvement(navs["hybrid"], navs[other], seed)
                out["improvement"][other] = {**est, "verdict": improvement_verdict(est, other),
                                             "pooled": pooled_test(episodes, "hybrid", other)}
    return out


# Table 1's names (data/paper/table1.json) -> DQNConfig's: the settings notebook 09 checks for claim 4
TABLE1_SETTINGS = {"gamma": "gamma", "learning_rate": "learning_rate", "epsilon_start": "epsilon_start",
                   "epsilon_decay": "epsilon_decay", "epsilon_min": "epsilon_min",
                   "replay_buffer_size": "buffer_size", "batch_size": "batch_size",
                   "target_update_every": "target_sync_interval"}


def table1_mismatches(configs: dict[int, dict], table1: dict) -> list[str]:
    """Every departure of a seed's training config (its JSON's `config`) from Table 1, as "seed s: name kit
    value != paper value"; empty when every seed trained with Table 1 ("Table 1 matched" of the rule)."""
    return [f"seed {s}: {paper} {config.get(kit)!r} != {table1[paper]['value']!r}"
            for s, config in sorted(configs.items()) for paper, kit in TABLE1_SETTINGS.items()
            if config.get(kit) != table1[paper]["value"]]


# ----- the shipped reading ---------------------------------------------------------------------------
def shipped_inputs(folder=None) -> tuple[pd.Series, pd.DataFrame | None]:
    """(the DQN's held-out success per training seed, the navigators' held-out episodes or None) as shipped in
    data/training_seeds/ (`seed_<s>.json`, `held_out_navigators.csv`)."""
    from pathlib import Path

    from rivernav.dqn.seed_runs import SEED_RUNS_DIR, load_seed_runs

    folder = Path(folder or SEED_RUNS_DIR)
    held_out = load_seed_runs(folder).held_out_success()
    navigators = folder / "held_out_navigators.csv"
    return held_out, (pd.read_csv(navigators) if navigators.is_file() else None)


def summary_path(folder=None):
    from pathlib import Path

    from rivernav.dqn.seed_runs import SEED_RUNS_DIR

    return Path(folder or SEED_RUNS_DIR) / "rliable.json"


def shipped_summary(folder=None) -> dict:
    """`claim4_summary` of the shipped inputs, with the Table 1 check of every seed's config and, from ten seeds
    on, the verdict of claim 4 by the written rule (`claim4`: verdict and reason)."""
    import json

    from rivernav.dqn.seed_runs import SEED_RUNS_DIR, load_seed_runs
    from rivernav.resources import data_path

    runs = load_seed_runs(folder or SEED_RUNS_DIR)
    table1 = json.loads(data_path("paper", "table1.json").read_text())
    mismatches = table1_mismatches({s: runs.summaries[s]["config"] for s in runs.seeds}, table1)
    summary = {**claim4_summary(*shipped_inputs(folder)), "table1_mismatches": mismatches}
    if len(runs.seeds) >= SEED_RULE_RUNS:
        verdict, reason = ten_seed_verdict(not mismatches, runs.held_out_success())
        summary["claim4"] = {"verdict": verdict, "reason": reason}
    return summary


def write_summary(folder=None) -> dict:
    """`shipped_summary`, written to data/training_seeds/rliable.json (what notebooks and the README quote;
    tests/test_seed_stats.py recomputes it to the last digit)."""
    import json

    from rivernav.atomic import write_text

    summary = shipped_summary(folder)
    write_text(summary_path(folder), json.dumps(summary, indent=1) + "\n")
    return summary
