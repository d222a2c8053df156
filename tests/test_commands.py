"""`python -m rivernav plan | navigate | reproduce`: answers, written files and clear errors."""

import numpy as np
import pytest

from rivernav import load_map
from rivernav.__main__ import main


def test_plan_writes_a_collision_free_path_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / "route.csv"
    args = ["plan", "--map", "river_bend", "--planner", "astar", "--clearance", "20", "--out", str(out)]
    assert main(args) == 0
    assert "solved" in capsys.readouterr().out
    path = np.loadtxt(out, delimiter=",", skiprows=1)
    grid = load_map("river_bend")
    np.testing.assert_allclose(path[0], grid.default_start, atol=1e-3)
    assert grid.segments_free(path[:-1], path[1:], 20.0).all()
    assert main(args) == 2  # the file exists: refused, not replaced
    assert "exists" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["plan", "--map", "nowhere"], "unknown map"),
    (["plan", "--map", "river_bend", "--start", "1990,1990"], "on land"),
    (["plan", "--map", "river_bend", "--start", "12;5"], "x,y"),
    (["plan", "--map", "river_bend", "--current", "-1"], "--current"),
    (["navigate", "--episodes", "0"], "--episodes"),
    (["reproduce", "--profile", "nope", "--only", "00_quickstart"], "unknown profile"),
])
def test_bad_input_is_a_clear_error_and_exit_code_2(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_a_change_to_the_kit_reruns_every_notebook(monkeypatch):
    from rivernav import reproduce

    notebook = reproduce.NOTEBOOKS / "00_quickstart.ipynb"
    before = reproduce.fingerprint(notebook, {"seed": 0})
    assert reproduce.fingerprint(notebook, {"seed": 0}) == before  # stable: an unchanged run is skipped
    assert reproduce.fingerprint(notebook, {"seed": 1}) != before
    monkeypatch.setattr(reproduce, "kit_digest", lambda: "another version of the package")
    assert reproduce.fingerprint(notebook, {"seed": 0}) != before
