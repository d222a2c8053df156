"""The sweep cache checks itself, a cell whose wall-clock cap bound is never cached, and two identical sweeps run
at once into one folder on a busy machine give the idle run's table (issue 25)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
import warnings

import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.study.episode_sweeps import EpisodeSweep, run_sweep
from rivernav.sweeps.engine import (
    CAP_BOUND,
    Cell,
    LoadDependentWarning,
    RunOptions,
    cell_record,
    kit_version,
    rows_sha256,
    run_cells,
)

TINY = dict(fixed={"max_episode_steps": 12, "plan_batches": 2, "replan_batches": 2, "map_name": "river_bend"},
            per_task=1)  # planner-only on the small synthetic map: the engine, not the navigation


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        yield client


def square_task(condition, seeds):
    return [{"seed": s, "value": condition["x"] * s, CAP_BOUND: bool(condition.get("capped"))} for s in seeds]


CELLS = [Cell({"x": 2}, (1, 2, 3))]


def _edit(change):
    def spoil(path):
        stored = json.loads(path.read_text())
        change(stored)
        path.write_text(json.dumps(stored))

    return spoil


DAMAGED_CELLS = [
    ("rows emptied", _edit(lambda s: s.update(rows=[])), "it holds 0 rows, it was written with 3"),
    ("rows not a list", _edit(lambda s: s.update(rows="oops")), "its rows are not a list of dicts: 'oops'"),
    ("rows of numbers", _edit(lambda s: s.update(rows=[1, 2, 3])), "its rows are not a list of dicts"),
    ("an outcome edited", _edit(lambda s: s["rows"][1].update(value=99)), "they were edited"),
    ("a row dropped", _edit(lambda s: s["rows"].pop()), "it holds 2 rows, it was written with 3"),
    ("a row dropped, count fixed", _edit(lambda s: (s["rows"].pop(), s.update(row_count=2))), "they were edited"),
    ("legacy cell emptied", _edit(lambda s: (s.pop("rows_sha256"), s.update(rows=[]))), "it has no rows"),
    ("not JSON", lambda p: p.write_text("{half"), "is not a sweep cell file"),
]


@pytest.mark.parametrize("spoil, phrase", [c[1:] for c in DAMAGED_CELLS], ids=[c[0] for c in DAMAGED_CELLS])
def test_a_damaged_cell_is_named_with_the_fix(tmp_path, client, spoil, phrase):
    run_cells(square_task, {"t": 1}, CELLS, tmp_path, how=RunOptions(client=client, progress=False))
    (path,) = tmp_path.glob("*.json")
    spoil(path)
    before = path.read_bytes()
    with pytest.raises(RivernavError) as err:
        run_cells(square_task, {"t": 1}, CELLS, tmp_path, how=RunOptions(client=client, progress=False))
    assert phrase in str(err.value) and "\n" not in str(err.value)
    if "sweep cell file" not in phrase:
        assert f"delete it (rm {path})" in str(err.value)
    assert path.read_bytes() == before and len(list(tmp_path.iterdir())) == 1  # nothing written or changed


def test_a_cell_stores_its_row_count_and_hash_and_a_legacy_cell_still_loads(tmp_path, client):
    rows = run_cells(square_task, {"t": 1}, CELLS, tmp_path, how=RunOptions(client=client, progress=False))[0]
    (path,) = tmp_path.glob("*.json")
    stored = json.loads(path.read_text())
    assert stored["row_count"] == 3 and stored["rows_sha256"] == rows_sha256(rows)
    record = cell_record({"t": 1}, CELLS[0], kit_version())
    path.write_text(json.dumps({**record, "rows": rows}))  # as the engine wrote cells before the check
    assert run_cells(square_task, {"t": 1}, CELLS, tmp_path,
                     how=RunOptions(progress=False)) == [rows]  # no client: read back


def test_a_cell_whose_cap_bound_is_returned_but_not_cached(tmp_path, client):
    cells = [Cell({"x": 2, "capped": True}, (1, 2)), Cell({"x": 3}, (1,))]
    with pytest.warns(LoadDependentWarning, match=r"in 1 cell\(s\) \(numbers 0\).*not cached"):
        results = run_cells(square_task, {"t": 1}, cells, tmp_path, how=RunOptions(client=client, progress=False))
    assert [len(r) for r in results] == [2, 1] and results[0][0][CAP_BOUND]
    assert len(list(tmp_path.glob("*.json"))) == 1  # only the cell computed within its work budget


def test_every_episode_row_says_whether_a_cap_bound(tmp_path, client):
    """A planner-only sweep: with the default caps no row's cap binds; with a cap of a microsecond every plan's
    does, and the cell is reported and not cached."""
    sweep = EpisodeSweep("caps", grid={"navigator": ["planner-only"]}, episodes=2, **TINY)
    table = run_sweep(sweep, tmp_path / "free", client=client, progress=False)
    assert CAP_BOUND in table and not table[CAP_BOUND].any()
    capped = EpisodeSweep("caps", grid={"navigator": ["planner-only"]}, episodes=2, per_task=1,
                          fixed={**TINY["fixed"], "plan_cap_s": 1e-6, "replan_cap_s": 1e-6})
    with pytest.warns(LoadDependentWarning):
        table = run_sweep(capped, tmp_path / "capped", client=client, progress=False)
    assert table[CAP_BOUND].all()
    assert not list((tmp_path / "capped").glob("*.json"))


def _busy(n: int) -> list[subprocess.Popen]:
    """`n` processes that keep a core busy each: the machine's other users."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def _sweep_into(tables: dict, name: str, sweep, folder, client) -> None:
    tables[name] = run_sweep(sweep, folder, client=client, progress=False)


def test_two_identical_sweeps_at_once_on_a_busy_machine_give_the_idle_table_three_times(tmp_path):
    """Issue 25: two `sweep`s of the same cells into one folder, two busy neighbours, three times: the table of
    one idle run each time, and every cell on disk verified. A tiny planner-only sweep, so it stays under 60 s."""
    from distributed import Client

    start = time.perf_counter()
    sweep = EpisodeSweep("race", grid={"navigator": ["planner-only"], "n_obstacles": [1, 4]}, episodes=2, **TINY)
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as idle:
        expected = run_sweep(sweep, tmp_path / "idle", client=idle, progress=False)
    hogs = _busy(2)
    try:
        for attempt in range(3):
            folder, tables = tmp_path / f"busy{attempt}", {}
            with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as one, \
                    Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as two:
                runs = [threading.Thread(target=_sweep_into, args=(tables, name, sweep, folder, c))
                        for name, c in (("a", one), ("b", two))]
                with warnings.catch_warnings():
                    warnings.simplefilter("error", LoadDependentWarning)  # a bound cap would be a failure here
                    for run in runs:
                        run.start()
                    for run in runs:
                        run.join()
            assert set(tables) == {"a", "b"}, f"attempt {attempt}: a sweep raised"
            for table in tables.values():
                pd.testing.assert_frame_equal(table, expected)
            pd.testing.assert_frame_equal(run_sweep(sweep, folder, progress=False), expected)  # read back, checked
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert time.perf_counter() - start < 60
