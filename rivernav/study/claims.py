"""The verdicts of claims 1 and 3 from the sweeps, by rules that can say "no", and the shipped sweep tables.

Claim 3 ("the hybrid is better than either layer alone"): every other navigator against the hybrid per
regime (`compare_against`; with a larger sweep of some regimes and pairs beside it, `compare_combined`
lets the larger one decide those), then `robustness_verdict` on the paper's regimes; `paired_against` reads
the same seeds as pairs beside it (and decides nothing). Claim 1 (MEO-BIT* saves
energy): `energy_verdict` on `rivernav.sweeps.energy.saving_summary`. A measured sweep table ships as
`data/sweeps/<name>.csv` with `<name>.json` beside it (the command, commit, date and load it ran with),
so a notebook can show it without rerunning it.
"""

from __future__ import annotations

import json
import math
import subprocess
from datetime import UTC, datetime
from numbers import Real

import numpy as np
import pandas as pd

from rivernav.errors import RivernavError
from rivernav.navigation import navigator_entry
from rivernav.sweeps.compare import compare_navigators, compare_paired

PAPER_HALVES = ("planner-only", "DQN-only")  # the paper's baselines: each layer alone
FAIR_HALVES = ("planner-shielded", "DQN-route")  # each layer alone, with what the hybrid has that it lacked


def _pair(table: pd.DataFrame, a: str, others) -> list[str]:
    """The navigators to set against `a` (default: every other one in the table), each a registry name."""
    others = [n for n in (others or table.navigator.unique()) if n != a]
    for name in (a, *others):
        navigator_entry(name)  # an unknown name: a RivernavError listing the known ones
    return others


def compare_against(table: pd.DataFrame, by: list[str], a: str = "hybrid", others=None,
                    alpha: float = 0.05) -> pd.DataFrame:
    """`compare_navigators(a, b)` for every other navigator b in the table, stacked, with a `versus` column
    ("a vs b") that `draw_verdicts` can take as its y axis: one heat-map row per navigator pair."""
    others = _pair(table, a, others)
    parts = [compare_navigators(table, by, a, b, alpha).assign(versus=f"{a} vs {b}", other=b) for b in others]
    return pd.concat(parts, ignore_index=True)


def paired_against(table: pd.DataFrame, by: list[str], a: str = "hybrid", others=None) -> pd.DataFrame:
    """`compare_paired(a, b)` for every other navigator b in the table, stacked, with `versus` ("a vs b")
    and `other` (b) columns, b's success rate in `other_success`: the paired look beside `compare_against`.
    It decides no verdict (the rules read `compare_against`'s two-proportion tests)."""
    others = _pair(table, a, others)
    parts = [compare_paired(table, by, a, b).rename(columns={b: "other_success"}).assign(versus=f"{a} vs {b}", other=b)
             for b in others]
    return pd.concat(parts, ignore_index=True)


SWEEP_NAMES = ("claims", "claims-large", "claims-5pt")  # claim 3's sweeps, smallest first: `compare_combined`'s names


def compare_combined(small: pd.DataFrame, *larger: pd.DataFrame | None, by: str = "regime", a: str = "hybrid",
                     names: tuple[str, ...] | None = None, alpha: float = 0.05) -> pd.DataFrame:
    """`compare_against` on every sweep table, each (`by`, pair) decided by the table that holds both of its
    navigators with the most episodes in the smaller arm (a tie: the later table): the rule for claim 3 on
    `claims`, `claims-large` and `claims-5pt` (benchmarks/results/claims_sweep.md). Episodes of different
    tables are not pooled.

    `names` name the tables in order (default `SWEEP_NAMES`); a table given as None is left out. Two more
    columns: `decided_by` (the deciding table's name) and `episodes_per_arm` (its episodes in the row's smaller
    arm). Rows come in the first table's order, then any row only a later table has. A `by` value in two tables
    must have the same settings in both (else a RivernavError: they would not be the same regime).
    """
    names = tuple(names or SWEEP_NAMES)
    if len(names) < 1 + len(larger):
        raise RivernavError(f"{1 + len(larger)} tables but only the names {names}; name every table")
    tables = [(name, table) for name, table in zip(names, (small, *larger)) if table is not None]
    for name, table in tables:
        if by not in table or a not in set(table.navigator):
            raise RivernavError(f"sweep table {name!r} needs a {by!r} column and navigator {a!r} in it; give the "
                                f"table of `python -m rivernav sweep {name}`")
    for k, (name, table) in enumerate(tables[1:], 1):
        for other_name, other in tables[:k]:
            _check_same_regimes(other, table, by, (other_name, name))
    parts = [_with_arms(compare_against(table, [by], a, alpha=alpha), a).assign(decided_by=name)
             for name, table in tables]
    rows = pd.concat(parts, ignore_index=True)
    keys = list(zip(rows[by], rows.other))
    order = {key: i for i, key in enumerate(dict.fromkeys(keys))}  # first seen, first shown
    deciding: dict = {}
    for i, key in enumerate(keys):  # later tables come later, so `>=` lets a tie go to the later one
        if key not in deciding or rows.episodes_per_arm[i] >= rows.episodes_per_arm[deciding[key]]:
            deciding[key] = i
    chosen = sorted(deciding.values(), key=lambda i: order[keys[i]])
    return rows.iloc[chosen].reset_index(drop=True)


def _with_arms(comparison: pd.DataFrame, a: str) -> pd.DataFrame:
    """The comparison with `episodes_per_arm`: the episodes of each row's smaller arm."""
    arms = [int(min(r[f"{a}_n"], r[f"{r.other}_n"])) for _, r in comparison.iterrows()]
    return comparison.assign(episodes_per_arm=arms)


def _setting(value) -> str:
    """A setting as text that a live table and its CSV round trip agree on (40 = 40.0, None = NaN = "")."""
    if value is None or (isinstance(value, Real) and math.isnan(value)):
        return ""
    if isinstance(value, Real) and not isinstance(value, (bool, np.bool_)):
        return f"{float(value):g}"
    return str(value)


def _check_same_regimes(small: pd.DataFrame, large: pd.DataFrame, by: str, names: tuple[str, str]) -> None:
    """Each `by` value in both tables sets the same settings (the settings columns both tables have)."""
    from rivernav.sweeps.episodes import SETTINGS

    shared = sorted((set(small) & set(large) & SETTINGS) - {"navigator", by})
    for value in set(small[by]) & set(large[by]):
        seen = [table.loc[table[by] == value, shared].map(_setting).drop_duplicates() for table in (small, large)]
        if len(seen[0]) != 1 or not seen[0].reset_index(drop=True).equals(seen[1].reset_index(drop=True)):
            raise RivernavError(f"{by} {value!r} has different settings in {names[0]!r} and {names[1]!r} "
                                f"({seen[0].to_dict('records')} vs {seen[1].to_dict('records')}); combine tables "
                                f"of the same regimes")


def regimes_beating(comparison: pd.DataFrame, navigators, by: str = "regime") -> list:
    """The values of `by` where the hybrid is significantly better than every one of `navigators`."""
    for name in navigators:
        navigator_entry(name)
    better = comparison[comparison.other.isin(navigators) & (comparison.verdict == "better")]
    counts = better.groupby(by, sort=False).other.nunique()
    return [regime for regime, n in counts.items() if n == len(set(navigators))]


def robustness_verdict(comparison: pd.DataFrame, paper_regimes, by: str = "regime") -> tuple[str, str]:
    """(verdict, reason) of claim 3 from `compare_against`'s table, by the rule written before the sweep ran.

    Reproduced: in some paper regime the hybrid is significantly better than the paper's halves and the
    fair halves alike, and in no paper regime significantly worse than any of them. Partly: in some paper
    regime significantly better than at least one half, worse than none. Otherwise not reproduced.
    """
    halves = [*PAPER_HALVES, *FAIR_HALVES]
    missing = [n for n in halves if n not in set(comparison.other)]
    if missing:
        raise RivernavError(f"the comparison lacks {missing}; sweep every navigator of {halves} with the hybrid")
    paper = comparison[comparison[by].isin(paper_regimes) & comparison.other.isin(halves)]
    if paper.empty:
        raise RivernavError(f"no comparison in the paper's regimes {list(paper_regimes)}; the sweep must include them")
    worse = paper[paper.verdict == "worse"]
    beats_all = regimes_beating(paper, halves, by)
    beats_some = paper[paper.verdict == "better"]
    if len(worse):
        where = ", ".join(f"{r[by]} (vs {r.other}, {100 * r.difference:+.0f} points)" for _, r in worse.iterrows())
        return "not reproduced", f"significantly worse in a paper regime: {where}"
    if beats_all:
        return "reproduced", f"significantly better than every half in {', '.join(map(str, beats_all))}"
    if len(beats_some):
        where = ", ".join(f"{r[by]} vs {r.other}" for _, r in beats_some.iterrows())
        return "partly", f"significantly better only in {where}; tied with the rest"
    return "not reproduced", "tied with every half in every paper regime (a tie is not a lead)"


def energy_verdict(summary: pd.DataFrame, alpha: float = 0.05) -> tuple[str, str]:
    """(verdict, reason) of claim 1 from `saving_summary`, by the rule written before the sweep ran.

    Reproduced: in every (map, current) group the median saving is positive and MEO-BIT* saves on
    significantly more pairs than it loses (sign test). Partly: that holds in some groups and no group is
    significantly negative. Otherwise not reproduced.
    """
    if summary.empty:
        raise RivernavError("no energy results: run the energy sweep first")
    good = (summary["median %"] > 0) & (summary.saved > summary.lost) & (summary.sign_p < alpha)
    bad = (summary["median %"] < 0) & (summary.lost > summary.saved) & (summary.sign_p < alpha)
    groups = len(summary)
    if good.all():
        return "reproduced", f"a significant saving in all {groups} map x current groups"
    if good.any() and not bad.any():
        return "partly", f"a significant saving in {int(good.sum())} of {groups} map x current groups, no loss"
    return "not reproduced", (f"a significant saving in {int(good.sum())} of {groups} groups, a significant loss "
                              f"in {int(bad.sum())}")


def failures(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Episodes and outcomes per group and navigator: successes, land and vessel contacts, time-outs, no plan."""
    counts = table.groupby([*by, "navigator"], sort=False).outcome.value_counts().unstack(fill_value=0)
    for kind in ("success", "land", "vessel", "timeout"):
        if kind not in counts:
            counts[kind] = 0
    counts.insert(0, "episodes", counts.sum(axis=1))
    return counts.reset_index()


# ----- shipped tables ------------------------------------------------------------------------------
def shipped_paths(name: str):
    from rivernav.resources import data_path

    folder = data_path("sweeps")
    return folder / f"{name}.csv", folder / f"{name}.json"


def ship_table(table: pd.DataFrame, name: str, command: str, **facts) -> None:
    """Write `table` to data/sweeps/NAME.csv and what made it (command, commit, date, `facts`) to NAME.json."""
    from rivernav.resources import output_root

    csv, meta = shipped_paths(name)
    csv.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(csv, index=False)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=output_root(), capture_output=True,
                            text=True).stdout.strip()
    meta.write_text(json.dumps({"command": command, "commit": commit, "date": datetime.now(UTC)
                               .strftime("%Y-%m-%d %H:%M UTC"), "rows": len(table), **facts}, indent=1) + "\n")


def load_shipped(name: str) -> tuple[pd.DataFrame, dict]:
    """(table, what made it) of a shipped sweep table; a RivernavError naming the command if it is missing."""
    csv, meta = shipped_paths(name)
    if not csv.is_file() or not meta.is_file():
        raise RivernavError(f"no shipped sweep table {csv.name} in {csv.parent}; run `python -m rivernav sweep {name}` "
                            f"and ship it with rivernav.sweeps.claims.ship_table")
    return pd.read_csv(csv), json.loads(meta.read_text())


# ----- claim 4 -------------------------------------------------------------------------------------
MIN_SEEDS = 3  # training seeds the multi-seed rule needs (issue 13)
STABLE_SUCCESS = 0.8  # held-out success every seed must reach: the single-agent threshold of the earlier rule
STABLE_SPREAD = 0.15  # widest max - min held-out success over the seeds


def convergence_verdict(table_matches: bool, held_out: pd.Series) -> tuple[str, str]:
    """(verdict, reason) of claim 4 from the held-out success of each training seed's kept weights.

    Reproduced: Table 1 matched, at least MIN_SEEDS seeds, every one >= STABLE_SUCCESS, spread <=
    STABLE_SPREAD. Partly: Table 1 matched and the median seed >= STABLE_SUCCESS, but a seed falls short or
    the spread is wider. Otherwise not reproduced. Fewer seeds than MIN_SEEDS: the rule cannot decide.
    """
    if len(held_out) < MIN_SEEDS:
        raise RivernavError(f"claim 4's rule needs >= {MIN_SEEDS} training seeds, got {len(held_out)}; train them "
                            f"with `.venv/bin/python benchmarks/training_seeds.py --seeds 0 1 2`")
    spread = float(held_out.max() - held_out.min())
    shown = ", ".join(f"seed {s}: {v:.0%}" for s, v in held_out.items())
    reason = f"held-out success {shown} (spread {100 * spread:.0f} points)"
    if not table_matches:
        return "not reproduced", f"Table 1 not matched; {reason}"
    if (held_out >= STABLE_SUCCESS).all() and spread <= STABLE_SPREAD:
        return "reproduced", reason
    if held_out.median() >= STABLE_SUCCESS:
        return "partly", reason
    return "not reproduced", reason
