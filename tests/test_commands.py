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
    (["plan", "--map", "river_bend", "--mean-current", "-1"], "--mean-current must be a finite speed"),
    (["plan", "--map", "river_bend", "--seed", "-1"], "--seed must be a whole number >= 0"),
    (["plan", "--map", "river_bend", "--start", "abc"], "x,y"),
    (["plan", "--map", "river_bend", "--start", "nan,5"], "finite coordinates"),
    (["plan", "--map", "river_bend", "--clearance", "abc"], "--clearance: invalid float"),
    (["plan", "--map", "river_bend", "--batches", "0"], "--batches: expected a positive int"),
    (["plan", "--map", "river_bend", "--batches", "2.5"], "--batches: expected a positive int"),
    (["plan", "--map", "river_bend", "--max-seconds", "inf"], "--max-seconds: expected a positive float"),
    (["plan", "--map", "river_bend", "--budget", "2"], "unrecognized arguments: --budget"),
    (["plan", "--map", "river_bend", "--planner", "dijkstra"], "invalid choice"),
    (["navigate", "--episodes", "0"], "--episodes"),
    (["reproduce", "--profile", "nope", "--only", "00_quickstart"], "unknown profile"),
])
def test_bad_input_is_a_clear_error_and_exit_code_2(argv, message, capsys):
    try:
        code = main(argv)
    except SystemExit as exit:  # argparse's own errors
        code = exit.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def _plan_lines(capsys, *extra):
    assert main(["plan", "--map", "river_bend", "--planner", "bitstar", "--batches", "4", *extra]) == 0
    return capsys.readouterr().out.splitlines()


def test_the_same_seed_plans_the_same_route_under_load(capsys, tmp_path):
    """Work is counted in batches, so a CPU hog on both cores changes the time, not the route."""
    import subprocess
    import sys

    quiet = _plan_lines(capsys, "--out", str(tmp_path / "quiet.csv"))
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        busy = _plan_lines(capsys, "--out", str(tmp_path / "busy.csv"))
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert quiet[:2] == busy[:2]  # status, length, energy, waypoints (the third line is timing)
    assert (tmp_path / "quiet.csv").read_text() == (tmp_path / "busy.csv").read_text()
    assert _plan_lines(capsys, "--seed", "1")[1] != quiet[1]  # and the seed matters


@pytest.mark.parametrize("make_out, message", [
    (lambda tmp: tmp / "missing" / "route.csv", "does not exist; create it"),
    (lambda tmp: tmp, "is a folder"),
])
def test_plan_checks_its_output_before_planning(tmp_path, capsys, monkeypatch, make_out, message):
    from rivernav.planning import BITStar

    monkeypatch.setattr(BITStar, "plan", lambda *a, **k: pytest.fail("planned before checking --out"))
    out = make_out(tmp_path)
    assert main(["plan", "--map", "river_bend", "--planner", "bitstar", "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert sorted(tmp_path.iterdir()) == []  # nothing written


def test_an_existing_output_is_refused_before_planning_and_replaced_only_with_force(tmp_path, capsys, monkeypatch):
    from rivernav.planning import BITStar

    out = tmp_path / "route.csv"
    out.write_text("mine\n")
    real_plan = BITStar.plan
    monkeypatch.setattr(BITStar, "plan", lambda *a, **k: pytest.fail("planned before checking --out"))
    args = ["plan", "--map", "river_bend", "--planner", "bitstar", "--batches", "2", "--out", str(out)]
    assert main(args) == 2
    assert "--force" in capsys.readouterr().err and out.read_text() == "mine\n"
    monkeypatch.setattr(BITStar, "plan", real_plan)
    assert main([*args, "--force"]) == 0
    assert out.read_text().startswith("x_m,y_m")


def test_a_change_to_the_kit_reruns_every_notebook(monkeypatch):
    from rivernav.study import reproduce

    notebook = reproduce.NOTEBOOKS / "00_quickstart.ipynb"
    before = reproduce.fingerprint(notebook, {"seed": 0})
    assert reproduce.fingerprint(notebook, {"seed": 0}) == before  # stable: an unchanged run is skipped
    assert reproduce.fingerprint(notebook, {"seed": 1}) != before
    monkeypatch.setattr(reproduce, "kit_digest", lambda: "another version of the package")
    assert reproduce.fingerprint(notebook, {"seed": 0}) != before


@pytest.mark.parametrize("meta, message", [
    ([1, 2, 3], "must be a JSON object"),
    ({"resolution_m": "25"}, "resolution_m must be a positive number"),
    ({"resolution_m": -5}, "resolution_m must be a positive number"),
])
def test_a_map_file_with_a_malformed_provenance_is_a_clear_error(tmp_path, capsys, meta, message):
    import json
    import shutil

    from rivernav.maps.library import MAP_DIR

    shutil.copy(MAP_DIR / "achao.npz", tmp_path / "bad.npz")
    (tmp_path / "bad.json").write_text(json.dumps(meta))
    assert main(["plan", "--map", str(tmp_path / "bad.npz")]) == 2
    assert message in capsys.readouterr().err


def test_navigate_prints_every_outcome_count(monkeypatch, capsys):
    """The summary line reads success_rates' columns by their names (land, vessel, timeout)."""
    import pandas as pd

    from rivernav.study import navigation_runs

    table = pd.DataFrame({"navigator": ["hybrid"] * 4, "success": [True, False, False, False],
                          "outcome": ["success", "land", "vessel", "timeout"], "energy": [5e6] * 4,
                          "decision_latency": [1e-5] * 4, "replans": [0, 1, 2, 3]})
    monkeypatch.setattr(navigation_runs, "run_navigation_comparison", lambda *a, **k: table)
    assert main(["navigate", "--episodes", "4", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "success 25%" in out and "land 1, vessel 1, time-outs 1" in out
