"""rivernav.study.claims: every claim is one declaration on its verdict rule, and the registry finds them all."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.study import claims as claims_module
from rivernav.study.claims import (
    FREE_BOX,
    MIN_SPEEDUP,
    RULE_MODULES,
    VERDICTS,
    claim,
    claim_entry,
    claims,
    multithreading_verdict,
    paper_claims,
)

PACKAGE = Path(claims_module.__file__).resolve().parents[1]


def declared_in_source() -> dict[str, str]:
    """Function name -> module of every function decorated `@claim(...)` anywhere in the package."""
    found = {}
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and any(
                    isinstance(d, ast.Call) and getattr(d.func, "id", "") == "claim" for d in node.decorator_list):
                found[node.name] = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return found


def test_the_registry_holds_every_declared_rule():
    registered = {c.rule.__name__: c.rule.__module__ for c in claims().values()}
    assert registered == declared_in_source(), f"a module with @claim rules is missing from RULE_MODULES {RULE_MODULES}"
    assert list(claims())[:4] == ["energy", "multithreading", "robustness", "convergence"]  # notebook 09's order


def test_every_paper_claim_has_a_rule_and_every_rule_a_statement():
    shipped = {c["id"] for c in json.loads((PACKAGE.parent / "data" / "paper" / "claims.json").read_text())["claims"]}
    assert set(paper_claims()) == shipped
    assert {c.paper_id for c in claims().values() if c.paper_id} == shipped  # each tested, none made up
    for entry in claims().values():
        assert entry.statement and entry.measure and len(entry.rule_text.split()) > 20, entry.key


def test_each_claims_evidence_names_a_sweep():
    from rivernav.study.named_sweeps import ENERGY_SWEEPS, SWEEPS

    for entry in claims().values():
        unknown = set(entry.evidence) - set(SWEEPS) - set(ENERGY_SWEEPS)
        assert not unknown, f"claim {entry.key!r} reads sweeps no one can run: {sorted(unknown)}"


def test_an_unknown_claim_is_refused_with_the_known_ones_named():
    with pytest.raises(RivernavError, match="unknown claim 'speed'; choose one of energy, multithreading"):
        claim_entry("speed")


def test_a_claim_is_declared_once_and_decides_only_the_kit_verdicts(monkeypatch):
    monkeypatch.setattr(claims_module, "_DECLARED", dict(claims_module._DECLARED))

    @claim("toy", "a number", statement="a toy claim")
    def toy_rule(value):
        """Reproduced if the value is positive, else not reproduced."""
        return ("reproduced" if value > 0 else "not reproduced"), f"value {value}"

    entry = claim_entry("toy")
    assert entry.decide(3) == ("reproduced", "value 3") and entry.statement == "a toy claim"
    assert "**Claim `toy`**: a toy claim" in entry.card(*entry.decide(-1))
    assert "Verdict: **partly**" in entry.card("partly") and "Verdict" not in entry.card()
    with pytest.raises(RivernavError, match="declared twice"):
        claim("toy", "another", statement="again")(lambda value: ("partly", ""))
    with pytest.raises(RivernavError, match=r"\(paper_id=\) or its own statement="):
        claim("mute", "nothing")
    odd = claim("odd", "a number", statement="a claim whose rule says yes")(lambda value: ("yes", ""))
    with pytest.raises(RivernavError, match="a rule decides one of reproduced, partly, not reproduced"):
        claim_entry("odd").decide(1)
    assert odd(1) == ("yes", "")  # the decorator returns the rule itself


def threads(one_worker_s, two_worker_s, boxes) -> pd.DataFrame:
    """run_thread_speedup's table: per repetition a 1-worker and a 2-worker row."""
    rows = []
    for rep, (a, b, box) in enumerate(zip(one_worker_s, two_worker_s, boxes)):
        rows += [{"workers": 1, "repeat": rep, "plan_s": a, "batch_s": a, "box": box},
                 {"workers": 2, "repeat": rep, "plan_s": b, "batch_s": b, "box": box}]
    return pd.DataFrame(rows)


@pytest.mark.parametrize("table, ratio, verdict", [
    (threads([2.0, 2.0], [1.0, 1.1], [1.9, 1.95]), 0.8, "reproduced"),  # 2x and 1.8x on free cores, P/E wins
    (threads([2.0, 2.0], [1.0, 1.1], [1.9, 1.95]), 1.0, "partly"),  # measured holds, simulation does not
    (threads([2.0, 2.0], [1.0, 1.0], [1.2, 1.5]), 0.8, "partly"),  # no free pair: undecided, simulation holds
    (threads([2.0, 2.0], [1.0, 1.0], [1.2, 1.5]), 1.2, "not reproduced"),
    (threads([1.4, 1.6], [1.0, 1.0], [1.9, 1.9]), 1.2, "partly"),  # median 1.5x: MIN_SPEEDUP just met
])
def test_claim_2s_rule(table, ratio, verdict):
    assert multithreading_verdict(table, ratio)[0] == verdict
    assert claim_entry("multithreading").decide(table, ratio)[0] == verdict


def test_claim_2_counts_only_pairs_with_two_free_cores():
    slow_free, fast_busy = threads([1.2, 3.0], [1.0, 1.0], [FREE_BOX, FREE_BOX - 0.01]), 1.1
    verdict, reason = multithreading_verdict(slow_free, fast_busy)
    assert verdict == "not reproduced" and "1 of 2 pairs with two free cores, median 1.20x" in reason
    assert MIN_SPEEDUP == 1.5 and multithreading_verdict(threads([1.49], [1.0], [2.0]), 2.0)[0] == "not reproduced"
    assert VERDICTS == ("reproduced", "partly", "not reproduced")
