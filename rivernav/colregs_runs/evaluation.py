"""The held-out COLREG evaluation: navigators sail the shipped encounter sets and two checkers grade them.

An encounter (`rivernav.encounters.EncounterSpec`, from `data/encounters/`) gives the map, own ship's start,
goal and nominal route, and the targets with their behaviours. Each navigator sails it from that route in a
`RiverEnv` built by `evaluation_env`: the paper's obstacle model replaced by the encounter's traffic (no
position noise of the traffic itself), sensing at a given sigma through the target tracker
(`rivernav.env.tracking`), and the speed levels of `EVALUATION_SPEED_LEVELS` so that a navigator may slow
down or stop (Rule 8(e)). The recorded tracks, the truth and not what was sensed, are graded twice:

- by the independent checker (`rivernav.colregs.independent`), written from the rules apart from every
  navigator: the verdicts reported, per rule;
- by the kit's own checker (`rivernav.colregs.assess_track`), the one the rule-aware navigator was first
  designed against: shown beside it, never as the headline.

Only the tuning set may be looked at while designing or tuning a navigator; the evaluation set is
reported. One episode row per (navigator, sigma, encounter); one encounter row per graded target.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Shares of the service speed a navigator may choose in the evaluation (WorldConfig.speed_levels): full,
#: half, and stopped. Our choice: the three speed commands of a ship's telegraph a pilot uses most.
EVALUATION_SPEED_LEVELS = (1.0, 0.5, 0.0)
#: The sensing noise levels reported (the Sci. Rep. 2025 study's, rivernav.env.sensing.STUDY_SIGMAS).
EVALUATION_SIGMAS = (0.0, 0.1, 0.3)


def evaluation_env(sigma: float = 0.0, config=None):
    """The env an encounter is sailed in: `config` (default EnvConfig()) with exact traffic motion, sensing
    noise `sigma` through the target tracker, and `EVALUATION_SPEED_LEVELS`."""
    from rivernav.env import EnvConfig, RiverEnv

    traffic = {"kind": "paper", "observation_noise": float(sigma), "tracking": True}
    base = config or EnvConfig()
    return RiverEnv(base.with_settings(obstacle_noise=0.0, traffic=traffic, speed_levels=EVALUATION_SPEED_LEVELS))


def sail(navigator, spec, seed: int = 0):
    """`navigator` (a HybridNavigator on an `evaluation_env`) through `spec` from its nominal route."""
    spec.check_speed(navigator.env.speed)
    options = spec.reset_options()
    return navigator.navigate(spec.grid(), options["start"], options["goal"], traffic=options["traffic"],
                              seed=seed, route=np.asarray(options["path"], dtype=float))


def grade(record, spec, env) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(independent checker's rule table, kit checker's assessment table) of one sailed episode."""
    from rivernav.colregs import assess_track, assessment_table
    from rivernav.colregs.independent import grade_episode, rule_table

    cfg = env.config
    targets = np.stack(record.traffic)
    independent = rule_table(grade_episode(record.trajectory, targets, cfg.world.step_s, cfg.world.safe_radius_m))
    kit = assessment_table(assess_track(record.trajectory, targets, cfg.world.step_s, cfg.world.safe_radius_m,
                                        cfg.sensing.sensor_range_m,
                                        initial_heading=spec.heading))
    return independent, kit


def episode_rows(name: str, sigma: float, spec, record, independent: pd.DataFrame, kit: pd.DataFrame) -> dict:
    """One row per episode: the encounter, the outcome, the closest approach and both checkers' counts."""
    graded = independent[independent.compliant.notna()] if len(independent) else independent
    return {"navigator": name, "sigma": float(sigma), "id": spec.id, "family": spec.family, "set": spec.set,
            "success": bool(record.success), "outcome": record.outcome,
            "min_distance": float(record.min_clearance_vessel), "steps": int(record.steps),
            "replans": int(record.replans), "encounters": int(len(graded)),
            "compliant": int(graded.compliant.astype(bool).sum()) if len(graded) else 0,
            "kit_encounters": int(len(kit)), "kit_compliant": int(kit.compliant.sum()) if len(kit) else 0}


def run_episode(name: str, navigator, spec, sigma: float, seed: int = 0) -> tuple[dict, list[dict]]:
    """Sail and grade one encounter: (episode row, the independent checker's rows with their labels)."""
    bound_before = getattr(navigator, "caps_bound", 0)
    record = sail(navigator, spec, seed)
    independent, kit = grade(record, spec, navigator.env)
    row = episode_rows(name, sigma, spec, record, independent, kit)
    row["cap_bound"] = getattr(navigator, "caps_bound", 0) > bound_before  # a wall-clock cap cut a plan short
    labels = {"navigator": name, "sigma": float(sigma), "id": spec.id, "family": spec.family}
    rows = [{**labels, **{k: _plain(v) for k, v in r.items()}} for r in independent.to_dict("records")]
    return row, rows


def evaluation_navigators(agent, sigma: float, names=("hybrid", "rule-aware hybrid")) -> dict:
    """name -> navigator on one `evaluation_env(sigma)`: the plain hybrid and the rule-aware hybrid of `agent`."""
    from rivernav.colregs_runs.navigation import rule_aware_navigator
    from rivernav.errors import lookup
    from rivernav.hybrid import HybridNavigator

    env = evaluation_env(sigma)
    build = {"hybrid": lambda: HybridNavigator.from_agent(agent, env=env),
             "rule-aware hybrid": lambda: rule_aware_navigator(agent, env=env)}
    from rivernav.planning.caps import watch_caps

    return {name: watch_caps(lookup(build, name, "navigator")()) for name in names}


def _plain(value):
    """A table cell as JSON stores it: pandas' NA as None, numpy scalars as Python numbers."""
    if value is pd.NA or (isinstance(value, float) and np.isnan(value)):
        return None
    return value.item() if hasattr(value, "item") else value


def compliance_summary(episodes: pd.DataFrame, by=("navigator", "sigma")) -> pd.DataFrame:
    """Per group: episodes, success with its 95 % Wilson interval, closest approach, and the independent
    checker's compliance (compliant encounters / graded ones) with its interval, beside the kit's own rate."""
    from rivernav.stats import wilson_interval

    rows = []
    for key, g in episodes.groupby(list(by), sort=False):
        n, wins = len(g), int(g.success.sum())
        enc, ok = int(g.encounters.sum()), int(g.compliant.sum())
        kit_enc, kit_ok = int(g.kit_encounters.sum()), int(g.kit_compliant.sum())
        s_lo, s_hi = wilson_interval(wins, n)
        c_lo, c_hi = wilson_interval(ok, enc) if enc else (np.nan, np.nan)
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "episodes": n,
                     "success": wins / n, "success_lo": s_lo, "success_hi": s_hi,
                     "min_distance": float(g.min_distance.min()), "encounters": enc,
                     "compliance": ok / enc if enc else np.nan, "compliance_lo": c_lo, "compliance_hi": c_hi,
                     "kit_compliance": kit_ok / kit_enc if kit_enc else np.nan})
    return pd.DataFrame(rows)


def rule_rates(encounters: pd.DataFrame, by=("navigator", "sigma")) -> pd.DataFrame:
    """Per group and rule: the independent checker's `rule_summary` (applies, passed, rate, interval)."""
    from rivernav.colregs.independent import RULE_COLUMNS, rule_summary

    parts = []
    for key, g in encounters.groupby(list(by), sort=False):
        table = g.reindex(columns=["encounter", *RULE_COLUMNS, "compliant"]).astype(
            {c: "boolean" for c in (*RULE_COLUMNS, "compliant")})
        summary = rule_summary(table).reset_index()
        for column, value in zip(by, key if isinstance(key, tuple) else (key,)):
            summary.insert(0, column, value)
        parts.append(summary)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


# ----- the shipped results (data/colregs/, written by benchmarks/colregs_heldout.py --ship) -----------------
#: Issue 22's must-reach thresholds for the rule-aware hybrid on the evaluation set, written before the run.
MUST_SUCCESS, MUST_COMPLIANCE = 0.99, {0.0: 0.90, 0.1: 0.80}
MUST_RULE, MUST_OVERTAKEN = 0.80, 0.90


def shipped_results(set_name: str = "evaluation", directory=None) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(episodes, encounters, provenance) of the shipped run on `set_name` (data/colregs/ by default)."""
    import json
    from pathlib import Path

    from rivernav.errors import RivernavError
    from rivernav.maps.library import DATA_DIR

    folder = Path(directory or DATA_DIR / "colregs")
    files = [folder / f"{set_name}_episodes.csv", folder / f"{set_name}_encounters.csv", folder / f"{set_name}.json"]
    if not all(f.is_file() for f in files):
        raise RivernavError(f"no shipped COLREG results for the {set_name!r} set in {folder}; run "
                            f"benchmarks/colregs_heldout.py --set {set_name}, then its --summary with --ship")
    return pd.read_csv(files[0]), pd.read_csv(files[1]), json.loads(files[2].read_text())


def must_reach(episodes: pd.DataFrame, encounters: pd.DataFrame, navigator: str = "rule-aware hybrid",
               safe_radius: float = 50.0) -> pd.DataFrame:
    """Issue 22's must-reach lines for `navigator`, each with the measured value and whether it is met."""
    mine_e = episodes[episodes.navigator == navigator]
    mine = encounters[(encounters.navigator == navigator) & encounters.compliant.notna()]
    rows = []
    for sigma, g in mine_e.groupby("sigma"):
        rows.append((f"success at sigma {sigma:g}", g.success.mean(), MUST_SUCCESS))
        rows.append((f"closest approach at sigma {sigma:g} (m)", g.min_distance.min(), safe_radius))
        enc = mine[mine.sigma == sigma]
        if sigma in MUST_COMPLIANCE and len(enc):
            rows.append((f"independent compliance at sigma {sigma:g}", enc.compliant.astype(bool).mean(),
                         MUST_COMPLIANCE[sigma]))
    rates = rule_rates(encounters[encounters.navigator == navigator])
    for _, r in rates[(rates.rule != "compliant") & (rates.applies > 0)].iterrows():
        if r.sigma in MUST_COMPLIANCE and r.rule != "safe_passing":
            rows.append((f"{r.label} at sigma {r.sigma:g}", r.pass_rate, MUST_RULE))
    overtaken = mine[(mine.encounter == "being overtaken") & (mine.sigma == 0.0)]
    if len(overtaken):
        rows.append(("being overtaken, compliant at sigma 0", overtaken.compliant.astype(bool).mean(), MUST_OVERTAKEN))
    table = pd.DataFrame(rows, columns=["must reach", "measured", "threshold"])
    return table.assign(met=table.measured >= table.threshold)
