"""rivernav.stats: one home for the statistics (defined nowhere else), light to import."""

from __future__ import annotations

import pytest

from rivernav import stats
from rivernav.errors import RivernavError


def test_no_statistic_is_defined_twice():
    """Every function of rivernav.stats is defined nowhere else in the package (the independent COLREG checker,
    written apart from everything it grades, aside), and no scipy test is called outside it."""
    import ast
    from pathlib import Path

    package = Path(stats.__file__).parent
    mine = {n.name for n in ast.parse(Path(stats.__file__).read_text()).body if isinstance(n, ast.FunctionDef)}
    assert {"wilson_interval", "two_proportion_test", "sign_test", "mcnemar_exact", "paired_interval"} <= mine
    twice, scipy_tests = [], []
    for path in package.rglob("*.py"):
        if path.name == "stats.py" and path.parent == package or "independent" in path.parts:
            continue
        tree = ast.parse(path.read_text())
        twice += [f"{path.name}: {n.name}" for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name in mine]
        scipy_tests += [f"{path.name}: {a.name}" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                        and (n.module or "").startswith("scipy.stats") for a in n.names
                        if a.name in ("binomtest", "norm", "chi2_contingency", "fisher_exact")]
    assert not twice, f"statistics defined again outside rivernav.stats: {twice}"
    assert not scipy_tests, f"scipy tests called outside rivernav.stats: {scipy_tests}"


@pytest.mark.parametrize("difference, p, verdict", [
    (0.2, 0.01, "better"), (-0.2, 0.01, "worse"), (0.2, 0.05, "tied"), (-0.4, 0.3, "tied"),
])
def test_a_lead_counts_only_when_significant(difference, p, verdict):
    assert stats.proportion_verdict(difference, p, alpha=0.05) == verdict


def test_the_verdict_of_counts_and_a_bad_level():
    diff, p = stats.two_proportion_test(18, 20, 8, 20)  # 90 % vs 40 %: p ~ 0.001
    assert stats.proportion_verdict(diff, p) == "better" and stats.proportion_verdict(-diff, p) == "worse"
    assert stats.proportion_verdict(*stats.two_proportion_test(11, 20, 9, 20)) == "tied"
    with pytest.raises(RivernavError, match="alpha must lie strictly between 0 and 1"):
        stats.proportion_verdict(0.1, 0.01, alpha=5)


def test_stats_stands_on_no_other_area_of_the_package():
    """Every area may use the statistics, so they use none of the package but its errors (no import cycle)."""
    import ast
    from pathlib import Path

    tree = ast.parse(Path(stats.__file__).read_text())
    modules = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    modules |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in modules if m.startswith("rivernav")} == {"rivernav.errors"}


def test_the_sign_test_counts_only_the_pairs_that_differ():
    from scipy.stats import binomtest

    assert stats.sign_test(0, 0) == 1.0  # no pair differs: no evidence
    assert stats.sign_test(9, 1) == pytest.approx(binomtest(9, 10, 0.5).pvalue) == pytest.approx(22 / 1024)
    assert stats.sign_test(1, 9) == stats.sign_test(9, 1)  # two-sided
    assert stats.mcnemar_exact(9, 1) == stats.sign_test(9, 1)  # McNemar's exact test is the sign test
    with pytest.raises(RivernavError, match="a sign test counts pairs"):
        stats.sign_test(-1, 3)
