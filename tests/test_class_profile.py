"""The class profile's timing (issue 24 item 3): how it is measured and what `make class` prepares for it."""

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

from rivernav import classroom
from rivernav.resources import kit_root

ROOT = kit_root()
PROFILES = ROOT / "notebooks" / "profiles" / "class"


def _benchmark():
    spec = importlib.util.spec_from_file_location("class_profile", ROOT / "benchmarks" / "class_profile.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_benchmark_starts_kernels_in_its_own_session_but_their_own_process_group(monkeypatch, tmp_path):
    """A kernel in a new session would leave the burners' scheduling group (Linux autogroups go by session)."""
    from jupyter_client import launcher

    monkeypatch.setattr(launcher, "Popen", launcher.Popen)  # restored after the test
    _benchmark().kernel_in_this_session()
    with (tmp_path / "ids").open("w") as out:
        child = launcher.launch_kernel([sys.executable, "-c", "import os; print(os.getsid(0), os.getpgid(0))"],
                                       stdout=out, stderr=subprocess.DEVNULL)
        child.wait(timeout=30)
    sid, pgid = map(int, (tmp_path / "ids").read_text().split())
    assert sid == os.getsid(0)  # the burners' session, so their autogroup
    assert pgid == child.pid != os.getpgid(0)  # jupyter_client's signals reach the kernel alone


def test_make_class_runs_every_section_notebook_and_builds_only_where_the_profile_reads_shipped_results(tmp_path):
    fake = tmp_path / "bin"
    fake.mkdir()
    for tool in ("papermill", "python"):
        (fake / tool).write_text(f'#!/bin/sh\necho {tool} "$@"\n')
        (fake / tool).chmod(0o755)
    done = subprocess.run(["make", "-s", "class", "STAMP=", f"BIN={fake}", f"BUILD={tmp_path / 'build'}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60, check=True)
    assert "python -m rivernav.classroom" in done.stdout.splitlines()[0]  # the currents stored first
    calls = [line for line in done.stdout.splitlines() if line.startswith("papermill --no-progress-bar")]
    notebooks = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    assert [Path(c.split()[-2]).name for c in calls] == [nb.name for nb in notebooks]
    for call, nb in zip(calls, notebooks):
        reads = json.loads((PROFILES / f"{nb.stem}.json").read_text()).get("cache") == "use"
        assert ("-p cache build" in call) == reads, call


def test_every_result_a_class_notebook_reads_is_shipped_and_made_by_make_class():
    manifest = json.loads((classroom.CACHE_DIR / classroom.MANIFEST).read_text())
    using = [p.stem for p in sorted(PROFILES.glob("*.json")) if json.loads(p.read_text()).get("cache") == "use"]
    assert {"00_quickstart", "08_hybrid_navigation", "10_colregs"} <= set(using)
    for stem in using:
        source = "".join("".join(c["source"]) for c in json.loads(
            (ROOT / "notebooks" / f"{stem}.ipynb").read_text())["cells"] if c["cell_type"] == "code")
        names = re.findall(r'cached\(\s*"([^"]+)"', source)
        assert names and all(name.startswith(f"{stem}/") for name in names), (stem, names)
        missing = [n for n in names if n not in manifest or not (classroom.CACHE_DIR / f"{n}.pkl").is_file()]
        assert not missing, f"{stem} reads {missing}, not in data/class/ (run `make class`)"


def test_a_stored_current_is_read_bit_for_bit_and_only_for_its_own_solve(tmp_path, monkeypatch):
    from dataclasses import replace

    import numpy as np

    from rivernav import flow, flow_store, load_map

    grid = load_map("river_bend")
    live = flow.FlowField.from_map(grid, mean_current=0.5)
    assert flow.store_currents(["river_bend"], tmp_path)
    monkeypatch.setattr(flow_store, "STORE", tmp_path)
    monkeypatch.setattr(flow, "_CACHE", {})

    def no_solve(*_):
        raise AssertionError("solved again although the store holds this solve")

    monkeypatch.setattr(flow, "_solve_unit_field", no_solve)
    stored = flow.FlowField.from_map(grid, mean_current=0.5)
    assert stored.u.tobytes() == live.u.tobytes() and stored.v.tobytes() == live.v.tobytes()
    up, down = grid.default_start, grid.default_goal
    other = replace(flow.FlowConfig(), peak_ratio=4.0)
    assert flow_store.load(grid, up, down, other, tmp_path) is None  # another config: another solve
    assert flow_store.load(grid, down, up, flow.FlowConfig(), tmp_path) is None  # the stream reversed
    assert flow_store.load(grid, up, down, flow.FlowConfig(), tmp_path) is not None
    assert np.isfinite(stored.u).all()
