"""The claims the kit tests, each one declaration on its verdict rule: `@claim(...)` on the rule's function.

A `Claim` is its key (the verdict table's `claim`), the paper claim it reads (`paper_id`, whose statement is
read from data/paper/claims.json; None for a claim of the kit's own, which states itself), what the kit
measures, the named sweeps its evidence comes from (`rivernav.study.named_sweeps`), and its rule: a function
of the evidence that returns (verdict, reason), one of VERDICTS, and whose docstring states the rule in
words as it was written before the numbers were seen. `claims()` is every claim by key, `claim_entry(key)`
one (an unknown key is a RivernavError naming the known ones); `Claim.decide(evidence)` applies the rule and
`Claim.card(verdict, reason)` is its Markdown for a notebook.

The paper's four, in the order notebook 09 tests them: energy (`energy_verdict` on
`rivernav.study.energy_sweeps.saving_summary`), multithreading (`multithreading_verdict` on
`rivernav.study.planner_runs.run_thread_speedup` and the simulated P/E placement), robustness
(`robustness_verdict` on `rivernav.study.compare.compare_combined`), convergence (`convergence_verdict`;
over ten training seeds `rivernav.study.seed_stats.ten_seed_verdict`, declared beside its rliable
estimators). How to add a claim: docs/developers.md.
"""

from __future__ import annotations

import importlib
import inspect
import json
from collections.abc import Callable
from dataclasses import dataclass

import pandas as pd

from rivernav.errors import RivernavError, lookup
from rivernav.navigation import navigator_entry
from rivernav.study.compare import SWEEP_NAMES

VERDICTS = ("reproduced", "partly", "not reproduced")
RULE_MODULES = ("rivernav.study.claims", "rivernav.study.seed_stats")  # the modules whose functions carry @claim
Rule = Callable[..., tuple[str, str]]  # evidence -> (verdict, reason)


@dataclass(frozen=True)
class Claim:
    key: str  # the verdict table's `claim`
    measure: str  # what the kit measures, in one line
    rule: Rule  # evidence -> (verdict, reason); its docstring states the rule
    paper_id: str | None = None  # the paper claim (data/paper/claims.json's `id`) it tests; None: the kit's own
    evidence: tuple[str, ...] = ()  # the named sweeps (rivernav.study.named_sweeps) whose tables it reads
    own_statement: str = ""  # the claim in words, for a claim of the kit's own

    @property
    def statement(self) -> str:
        """The claim in words: the paper's (data/paper/claims.json), or the kit's own."""
        return paper_claims()[self.paper_id]["claim"] if self.paper_id else self.own_statement

    @property
    def rule_text(self) -> str:
        """The rule in words: its function's docstring."""
        return inspect.getdoc(self.rule) or ""

    def decide(self, *evidence, **options) -> tuple[str, str]:
        """(verdict, reason) of the rule on `evidence`; a verdict outside VERDICTS is a RivernavError."""
        verdict, reason = self.rule(*evidence, **options)
        if verdict not in VERDICTS:
            raise RivernavError(f"claim {self.key!r}: its rule gave the verdict {verdict!r}; a rule decides one of "
                                f"{', '.join(VERDICTS)}")
        return verdict, reason

    def card(self, verdict: str | None = None, reason: str = "") -> str:
        """Markdown of the claim: its statement, what the kit measures, the rule, and the verdict if given."""
        lines = [f"**Claim `{self.key}`**: {self.statement}", "", f"*Measured:* {self.measure}", "",
                 f"*Rule:* {' '.join(self.rule_text.split())}"]
        if verdict is not None:
            lines += ["", f"Verdict: **{verdict}**" + (f" ({reason})" if reason else "")]
        return "\n".join(lines)


_DECLARED: dict[str, Claim] = {}


def claim(key: str, measure: str, *, paper_id: str | None = None, evidence: tuple[str, ...] = (),
          statement: str = "") -> Callable[[Rule], Rule]:
    """Declare claim `key` on the function below it, its verdict rule (returned unchanged)."""
    if not paper_id and not statement:
        raise RivernavError(f"claim {key!r}: give the paper claim it tests (paper_id=) or its own statement=")

    def declare(rule: Rule) -> Rule:
        known = _DECLARED.get(key)
        if known is not None and (known.rule.__module__, known.rule.__qualname__) != (rule.__module__,
                                                                                       rule.__qualname__):
            raise RivernavError(f"claim {key!r} is declared twice ({known.rule.__module__}.{known.rule.__qualname__} "
                                f"and {rule.__module__}.{rule.__qualname__}); give the new one another key")
        _DECLARED[key] = Claim(key, measure, rule, paper_id, tuple(evidence), statement)
        return rule

    return declare


def claims() -> dict[str, Claim]:
    """Every declared claim by key, in the order of RULE_MODULES and, within one, of the source."""
    for module in RULE_MODULES:
        importlib.import_module(module)
    return dict(_DECLARED)


def claim_entry(key: str) -> Claim:
    """The claim `key`; an unknown key is a RivernavError naming the known ones."""
    return lookup(claims(), key, "claim")


def paper_claims() -> dict[str, dict]:
    """The paper's claims the kit tests, by id, as data/paper/claims.json states them."""
    from rivernav.resources import data_path

    return {c["id"]: c for c in json.loads((data_path("paper") / "claims.json").read_text())["claims"]}


# ----- claim 1: MEO-BIT* saves energy -----------------------------------------------------------------------
@claim("energy", "MEO-BIT*'s route energy against BIT*'s shortest route, per start-goal pair, per map and "
       "current (sign test)", paper_id="energy", evidence=("energy",))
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


# ----- claim 2: multithreading and P/E-core scheduling speed planning up -------------------------------------
FREE_BOX = 1.8  # parallel_capacity at which both cores count as free (2 when perfectly free): our choice
MIN_SPEEDUP = 1.5  # whole-plan speed-up with 2 vs 1 workers the measured half needs: our choice, 75 % of 2


@claim("multithreading", "MEO-BIT*'s whole-plan wall time with 2 vs 1 workers on fixed work, and the simulated "
       "P/E-aware placement against round-robin on 8P+12E", paper_id="multithreading")
def multithreading_verdict(threads: pd.DataFrame, makespan_ratio: float) -> tuple[str, str]:
    """(verdict, reason) of claim 2 from `run_thread_speedup`'s table and the simulated makespan of P/E-aware
    placement over round-robin's, by the rule written before the runs.

    The measured half holds if the whole plan's median speed-up (1-worker over 2-worker `plan_s`) over the
    repetitions with two free cores (the 1-worker run's `box` >= FREE_BOX) is at least MIN_SPEEDUP; with no
    such repetition it does not hold (undecided). The simulated half holds if makespan_ratio < 1.
    Reproduced if both hold; partly if one does; otherwise not reproduced.
    """
    paired = threads.pivot_table(index="repeat", columns="workers", values=["plan_s", "box"])
    end_to_end = paired["plan_s"][1] / paired["plan_s"][2]
    free = end_to_end[paired["box"][1] >= FREE_BOX]
    measured_ok, simulated_ok = len(free) > 0 and free.median() >= MIN_SPEEDUP, makespan_ratio < 1
    on_free = (f"{len(free)} of {len(end_to_end)} pairs with two free cores, median {free.median():.2f}x"
               if len(free) else "no pair with two free cores: the measured half is undecided")
    reason = f"{on_free}; simulated P/E makespan {makespan_ratio:.2f}x of round-robin"
    verdict = "reproduced" if measured_ok and simulated_ok else "partly" if measured_ok or simulated_ok \
        else "not reproduced"
    return verdict, reason


# ----- claim 3: the hybrid is better than either layer alone --------------------------------------------------
PAPER_HALVES = ("planner-only", "DQN-only")  # the paper's baselines: each layer alone
FAIR_HALVES = ("planner-shielded", "DQN-route")  # each layer alone, with what the hybrid has that it lacked


def regimes_beating(comparison: pd.DataFrame, navigators, by: str = "regime") -> list:
    """The values of `by` where the hybrid is significantly better than every one of `navigators`."""
    for name in navigators:
        navigator_entry(name)
    better = comparison[comparison.other.isin(navigators) & (comparison.verdict == "better")]
    counts = better.groupby(by, sort=False).other.nunique()
    return [regime for regime, n in counts.items() if n == len(set(navigators))]


@claim("robustness", "success of the hybrid against each layer alone (and the fair halves) per traffic "
       "regime, two-proportion tests, the largest sweep deciding", paper_id="robustness", evidence=SWEEP_NAMES)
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


# ----- claim 4: Table 1's settings train the DQN stably -----------------------------------------------------
MIN_SEEDS = 3  # training seeds the multi-seed rule needs (issue 13)
STABLE_SUCCESS = 0.8  # held-out success every seed must reach (and, over ten seeds, the IQM's lower end): our rule
STABLE_SPREAD = 0.15  # widest max - min held-out success over the seeds


@claim("convergence", "held-out success of each training seed's kept weights (three or more seeds) and Table 1 "
       "against the config", paper_id="convergence")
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
