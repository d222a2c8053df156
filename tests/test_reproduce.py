"""`make reproduce SCHEDULER=...` / `python -m rivernav reproduce --scheduler`: the address reaches 09's sweeps."""

from __future__ import annotations

import argparse
import ast

import nbformat
import pytest

from rivernav.errors import RivernavError
from rivernav.study import reproduce

SWEEP_CALLS = ("run_sweep", "run_energy_sweep", "run_planner_sweep")


def _args(tmp_path, scheduler):
    return argparse.Namespace(profile="quick", out=str(tmp_path), only=None, force=False, scheduler=scheduler, jobs=2)


def _run_capturing(tmp_path, monkeypatch, scheduler) -> dict:
    """reproduce.run with the notebooks replaced by a recorder: stem -> the parameters it would get."""
    seen = {}
    monkeypatch.setattr(reproduce, "run_notebook",
                        lambda nb, out, parameters, force: (seen.setdefault(nb.stem, parameters), ("ran", 0.0))[1])
    monkeypatch.setattr(reproduce, "export_html", lambda out, timings: tmp_path / "index.html")
    monkeypatch.setattr(reproduce, "export_book", lambda out, profile: tmp_path / "book.html")
    assert reproduce.run(_args(tmp_path, scheduler)) == 0
    return seen


def test_the_scheduler_reaches_every_notebook_that_sweeps(tmp_path, monkeypatch):
    from distributed import Client

    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as client:
        address = client.scheduler.address  # a reachable scheduler, as a class cluster's would be
        seen = _run_capturing(tmp_path, monkeypatch, address)
    assert seen["09_reproduction"]["scheduler"] == address
    assert len(seen) > 1
    for stem, parameters in seen.items():  # exactly the notebooks that declare it get it
        assert ("scheduler" in parameters) == ("scheduler" in reproduce.notebook_defaults(stem)), stem
    local = _run_capturing(tmp_path / "local", monkeypatch, None)
    assert "scheduler" not in local["09_reproduction"]  # no address: the notebook's default, a local cluster


def test_notebook_09_declares_the_scheduler_and_passes_it_to_every_sweep():
    assert reproduce.notebook_defaults("09_reproduction")["scheduler"] is None  # None: a local cluster
    nb = nbformat.read(reproduce.NOTEBOOKS / "09_reproduction.ipynb", as_version=4)
    calls = [node for cell in nb.cells if cell.cell_type == "code" for node in ast.walk(ast.parse(cell.source))
             if isinstance(node, ast.Call) and getattr(node.func, "id", None) in SWEEP_CALLS]
    assert len(calls) >= 3  # the navigation sweeps, the energy sweep and the planner comparison
    for call in calls:
        given = {k.arg: ast.unparse(k.value) for k in call.keywords}
        assert given.get("scheduler") == "scheduler", f"{ast.unparse(call)} does not pass scheduler=scheduler"


@pytest.mark.parametrize("address, message", [
    ("localhost:8786", "tcp://HOST:PORT"),  # not an address: refused before anything starts
    ("tcp://127.0.0.1:9", "cannot reach the Dask scheduler"),  # nothing listens there
])
def test_a_bad_scheduler_is_one_clear_error_before_any_notebook(tmp_path, monkeypatch, address, message):
    ran = []
    monkeypatch.setattr(reproduce, "run_notebook", lambda *a: ran.append(a))
    monkeypatch.setattr(reproduce, "check_scheduler_reachable",
                        lambda s, timeout="2s", real=reproduce.check_scheduler_reachable: real(s, timeout))
    with pytest.raises(RivernavError, match=message) as err:
        reproduce.run(_args(tmp_path, address))
    assert ran == []
    assert "local cluster" in str(err.value)  # the fix: start the scheduler, or leave the address out


def test_notebooks_that_time_the_machine_run_alone_the_others_two_at_a_time():
    notebooks = sorted(reproduce.NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
    assert reproduce.ALONE <= {nb.stem for nb in notebooks}
    plan = reproduce.stages(notebooks, jobs=2)
    shared = [nb.stem for nb in plan[0]]
    assert sorted(shared) == [nb.stem for nb in notebooks if nb.stem not in reproduce.ALONE]
    slowest = list(reproduce.SLOWEST_FIRST)
    assert shared[:len(slowest)] == slowest  # the longest start first, so both slots end together
    assert shared[len(slowest):] == sorted(shared[len(slowest):])  # the rest in order
    assert all(len(stage) == 1 and stage[0].stem in reproduce.ALONE for stage in plan[1:])
    assert sorted(nb for stage in plan for nb in stage) == notebooks  # every notebook once
    assert reproduce.stages(notebooks, jobs=1) == [[nb] for nb in notebooks]  # --jobs 1: in order, one by one


def test_two_notebooks_run_side_by_side_and_a_rerun_skips_them(tmp_path, capfd):
    args = argparse.Namespace(profile="quick", out=str(tmp_path), only=["00_quickstart", "01_waterway_map"],
                              force=False, scheduler=None, jobs=2)
    assert reproduce.run(args) == 0
    for stem in args.only:
        executed = nbformat.read(tmp_path / "notebooks" / f"{stem}.ipynb", as_version=4)
        assert all(c.get("outputs") is not None for c in executed.cells if c.cell_type == "code")
        assert (tmp_path / "notebooks" / f"{stem}.done").is_file()
    out = capfd.readouterr()  # the file descriptors: what the papermill processes print lands there too
    assert "2 at a time" in out.out
    assert "IPKernelApp" not in out.out + out.err  # the kernels' chatter stays in the logs beside the notebooks
    assert (tmp_path / "notebooks" / "00_quickstart.log").is_file()
    assert reproduce.run(args) == 0
    assert capfd.readouterr().out.count("skipped") == 2


def test_a_failing_notebook_names_its_error_and_the_executed_copy(tmp_path):
    notebook = tmp_path / "broken.ipynb"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("raise ValueError('the cell says no')")])
    nbformat.write(nb, notebook)
    output = tmp_path / "out" / "broken.ipynb"
    output.parent.mkdir()
    with pytest.raises(RivernavError, match="(?s)notebook broken failed.*the cell says no.*executed copy"):
        reproduce.execute(notebook, output, {})
    assert output.is_file()


@pytest.mark.parametrize("notebook", sorted(reproduce.NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")), ids=lambda p: p.stem)
def test_papermill_reads_every_parameter_a_notebook_declares(notebook, caplog):
    """papermill's own parser (what `papermill --help-notebook` and its run log use) sees each declared parameter,
    without its "Unable to parse line" warning (a help comment holding a second `=` triggers it)."""
    import papermill

    with caplog.at_level("WARNING", logger="papermill"):
        seen = papermill.inspect_notebook(str(notebook))
    assert not [r.message for r in caplog.records if "Unable to parse" in r.message]
    assert set(seen) == set(reproduce.notebook_defaults(notebook.stem))
