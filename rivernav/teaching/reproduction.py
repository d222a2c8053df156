"""Notebook 09's reading of claim 3's sweeps: which table judges, the paired look, and the pieces of its prose.

The verdicts themselves are `rivernav.study.claims`'; this module only picks the tables the notebook shows
(this run's, or the shipped one), lays the paired look beside the two-proportion figures, and writes the
lists its sentences name (`rivernav.teaching.prose.say` renders the sentences).
"""

from __future__ import annotations

import math

import pandas as pd

from rivernav.errors import RivernavError
from rivernav.stats import episodes_per_arm, paired_episodes
from rivernav.study.compare import compare_against, paired_against
from rivernav.study.shipped import load_shipped
from rivernav.teaching.prose import spread

FULL_SWEEP = "claims"  # the sweep claim 3 is judged on at every profile (the larger ones decide where they hold)
FIVE_POINTS = 0.05  # the difference, as a share, the paired look asks episodes for (the notebook's 5 points)
PAIRED_OTHERS = ("planner-only", "planner-shielded", "DQN-only")  # the navigators claims-large sails beside the hybrid


def made_by_this_run(name: str) -> dict:
    """The provenance of a sweep this notebook ran itself, in the shipped tables' shape."""
    return {"command": f"this notebook (claims_sweep={name!r})", "date": "now"}


def full_sweep(live_name: str, live: pd.DataFrame) -> tuple[pd.DataFrame, dict, str]:
    """(table, provenance, name) of the full `claims` sweep: this run's if it ran it, else the shipped one,
    else (printing why) this run's smaller grid, which is then judged under its own name."""
    if live_name == FULL_SWEEP:
        return live, made_by_this_run(live_name), FULL_SWEEP
    try:
        table, made = load_shipped(FULL_SWEEP)
        return table, made, FULL_SWEEP
    except RivernavError as missing:  # a checkout without the shipped table: judge the small grid, and say so
        print(missing)
        return live, made_by_this_run(live_name), live_name


def larger_sweep(name: str, live_name: str, live: pd.DataFrame) -> tuple[pd.DataFrame | None, dict]:
    """(table, provenance) of a larger sweep: this run's, the shipped one, or (None, {}) where it is absent."""
    if live_name == name:
        return live, made_by_this_run(name)
    try:
        return load_shipped(name)
    except RivernavError as missing:
        print(f"no {name} table, so claim 3 is judged without it ({missing})")
        return None, {}


def tie_resolution(name: str, group: pd.DataFrame) -> str:
    """'claims: 3 tied pairs resolving 12-30 points': the ties one sweep decided and what it resolves."""
    return f"{name}: {len(group)} tied pair{'s' * (len(group) != 1)} resolving {spread(group.resolvable, 100)} points"


def ties_text(verdicts: pd.DataFrame) -> str:
    """Every sweep's ties (`tie_resolution`), joined; empty if no pair is tied."""
    tied = verdicts[verdicts.verdict == "tied"]
    return "; ".join(tie_resolution(name, g) for name, g in tied.groupby("decided_by", sort=False))


def lowest_per_regime(rates: pd.DataFrame) -> str:
    """'paper: DQN-only 89.2 %; dense: ...': each regime's least successful navigator."""
    lows = rates.sort_values("success").groupby("regime", sort=False).first()
    return "; ".join(f"{regime}: {row.navigator} {100 * row.success:.1f} %" for regime, row in lows.iterrows())


def outcome_lines(outcomes: pd.DataFrame) -> str:
    """A Markdown list, one line per regime and sweep: each navigator's successes and how the rest ended."""
    lines = []
    for (regime, name), group in outcomes.groupby(["regime", "sweep"], sort=False):
        parts = []
        for _, row in group.iterrows():
            failed = {k: int(row[k]) for k in ("land", "vessel", "timeout") if row[k]}
            parts.append(f"{row.navigator} {int(row.success)}/{int(row.episodes)}"
                         + (f" ({', '.join(f'{v} {k}' for k, v in failed.items())})" if failed else ""))
        lines.append(f"- **{regime}** ({name}): " + "; ".join(parts))
    return "\n".join(lines)


def coarse_pairs(in_paper: pd.DataFrame, goal: float = FIVE_POINTS) -> list[str]:
    """The pairs whose resolvable difference is above `goal`, each with what a tie there would need: the
    resolvable difference falls as 1 / sqrt(episodes per arm), so n (res / goal)^2 episodes reach `goal`."""
    coarse = in_paper[~(in_paper.resolvable <= goal + 1e-9)]
    return [f"{r.versus} in {r.regime} ({100 * r.resolvable:.0f} points at {r.episodes_per_arm} per arm, by "
            f"{r.decided_by}; "
            + (f"its {100 * r.difference:+.0f}-point gap is significant all the same)" if r.verdict != "tied" else
               f"~{math.ceil(r.episodes_per_arm * (r.resolvable / goal) ** 2):,} per arm would resolve 5)")
            for _, r in coarse.iterrows()]


def paired_look(table: pd.DataFrame, others=PAIRED_OTHERS, goal: float = FIVE_POINTS) -> pd.DataFrame:
    """The hybrid against each of `others` per regime, paired by seed, beside the two-proportion figures
    (differences and resolvable differences in points)."""
    paired = paired_against(table, ["regime"], others=list(others))
    unpaired = compare_against(table, ["regime"], others=list(others)).set_index(["regime", "other"])
    rows = []
    for _, r in paired.iterrows():
        two = unpaired.loc[(r.regime, r.other)]
        pooled = (r.hybrid + r.other_success) / 2
        rows.append({"regime": r.regime, "versus": r.versus, "pairs": r.pairs, "hybrid only": r.a_only,
                     "other only": r.b_only, "difference": 100 * r.difference, "McNemar p": r.p_value,
                     "95 % lo": 100 * r.diff_lo, "95 % hi": 100 * r.diff_hi, "paired res": 100 * r.resolvable,
                     "two-prop p": two.p_value, "two-prop res": 100 * two.resolvable,
                     "paired n for 5": paired_episodes((r.a_only + r.b_only) / r.pairs, goal),
                     "two-prop n for 5": episodes_per_arm(pooled, goal) if 0 < pooled < 1 else None})
    return pd.DataFrame(rows)


def paired_look_values(look: pd.DataFrame, alpha: float = 0.05, goal: float = FIVE_POINTS) -> dict:
    """The named values notebook 09's sentence under the paired look states (`say`'s keywords)."""
    significant = look["McNemar p"] < alpha
    resolved, tied = look[look["paired res"] <= 100 * goal], look[~significant]
    unpaired_n = tied["two-prop n for 5"].map(lambda n: "-" if pd.isna(n) else f"{n:,.0f}")
    needs = "; ".join(f"{r.versus} in {r.regime} {r['paired n for 5']:,} (two-proportion: {unpaired_n[i]})"
                      for i, r in tied.iterrows())
    return {"pairs": spread(look.pairs),
            "resolved": ", ".join(f"{r.versus} in {r.regime}" for _, r in resolved.iterrows()) or "**no pair**",
            "paired_res": spread(look["paired res"]), "two_prop_res": spread(look["two-prop res"]),
            "needs": needs or "none", "significant": int(significant.sum()),
            "gaps": spread(look.difference[significant].abs()),
            "agree": int((significant == (look["two-prop p"] < alpha)).sum()), "compared": len(look)}
