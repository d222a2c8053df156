"""The class profile's shipped results (rivernav.classroom): read back only for their own key, made by the kit."""

import json

import numpy as np
import pytest

from rivernav import classroom
from rivernav.errors import RivernavError
from rivernav.resources import kit_root


def test_build_writes_the_value_with_its_provenance_and_use_reads_it_back(tmp_path, capsys):
    calls = []
    compute = lambda: calls.append(1) or {"route": [1.0, 2.0]}  # noqa: E731
    built = classroom.cached("nb/plan", {"seed": 0, "maps": ["a"]}, "build", compute, folder=tmp_path)
    used = classroom.cached("nb/plan", {"maps": ("a",), "seed": 0}, "use", compute, folder=tmp_path)
    assert used == built and len(calls) == 1  # a tuple and a list, keys in another order: the same key
    assert "[class] shipped result nb/plan: made by `make class`" in capsys.readouterr().out
    manifest = json.loads((tmp_path / classroom.MANIFEST).read_text())
    assert manifest["nb/plan"]["key"] == {"maps": ["a"], "seed": 0}
    assert {"command", "commit", "made_utc", "seconds", "kit"} <= set(manifest["nb/plan"])


def test_use_computes_live_and_says_why_when_the_key_differs_or_nothing_is_shipped(tmp_path, capsys):
    classroom.cached("nb/x", {"seed": 0}, "build", lambda: 1, folder=tmp_path)
    assert classroom.cached("nb/x", {"seed": 1}, "use", lambda: 2, folder=tmp_path) == 2
    assert "was made for {'seed': 0}, not {'seed': 1}" in capsys.readouterr().out
    assert classroom.cached("nb/y", {}, "use", lambda: 3, folder=tmp_path) == 3
    assert "no shipped result y.pkl" in capsys.readouterr().out
    assert classroom.cached("nb/x", {"seed": 0}, "off", lambda: 4, folder=tmp_path) == 4  # off never reads


def test_bad_modes_and_names_are_refused(tmp_path):
    with pytest.raises(RivernavError, match="cache mode must be one of off, use, build"):
        classroom.cached("nb/x", {}, "on", lambda: 1, folder=tmp_path)
    with pytest.raises(RivernavError, match="a relative path"):
        classroom.cached("../x", {}, "build", lambda: 1, folder=tmp_path)


def test_every_notebook_the_class_profile_reads_from_has_its_results_shipped():
    profiles = kit_root() / "notebooks" / "profiles" / "class"
    using = {p.stem for p in profiles.glob("*.json") if json.loads(p.read_text()).get("cache") == "use"}
    manifest = json.loads((classroom.CACHE_DIR / classroom.MANIFEST).read_text())
    shipped = {name.split("/")[0] for name in manifest}
    assert using and using <= shipped
    assert all(entry["command"] == classroom.BUILD_COMMAND and entry["commit"] for entry in manifest.values())


def test_the_shipped_plan_of_notebook_00_is_what_the_kit_plans_for_its_key():
    """Not typed in: the kit plans the same route again from the stored key (budgets count work)."""
    from rivernav import load_map
    from rivernav.energy import EnergyCost
    from rivernav.flow import FlowField
    from rivernav.planning import Budget, MEOBITStar, PlanningProblem

    manifest = json.loads((classroom.CACHE_DIR / classroom.MANIFEST).read_text())
    key = manifest["00_quickstart/plan"]["key"]
    shipped, _ = classroom.read("00_quickstart/plan", key)
    grid = load_map(key["map"])
    problem = PlanningProblem(grid, grid.default_goal, grid.default_start, clearance=key["clearance_m"],
                              cost=EnergyCost(FlowField.from_map(grid, mean_current=key["current_m_s"])))
    again = MEOBITStar(seed=key["seed"]).plan(problem, Budget(batches=key["batches"], seconds=60.0))
    np.testing.assert_array_equal(again.path, shipped.path)
    assert again.energy == shipped.energy
