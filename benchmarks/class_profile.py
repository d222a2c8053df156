"""The class profile under load: Run All of every section notebook, and every exercise check, while two
CPU burners keep both cores busy (as other users' kernels do on a class JupyterHub).

    python benchmarks/class_profile.py                      # all, table into benchmarks/results/class_profile.md
    python benchmarks/class_profile.py --only 00 09 --no-exercises

Each section notebook runs through papermill with notebooks/profiles/class/NN.json (a fresh kernel, as a
student's "Restart and Run All"); "Run All" is the sum of its cells' execution times (what the student waits
after the kernel is up), "papermill" the wall time including the kernel's start. Each exercise runs with its
reference solution swapped into the answer cell (as tests/test_exercises.py does); its check time is the
execution time of the cells that call `check(`, the first call in the kernel. Targets: issue 24 item 3.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
CLASS = NOTEBOOKS / "profiles" / "class"
RESULTS = ROOT / "benchmarks" / "results" / "class_profile.md"
RUN_ALL_TARGET_S = 30.0  # issue 24 item 3: Run All of a section notebook under load
CHECK_TARGET_S = 5.0  # issue 24 item 3: an exercise check under load
BURN = "while True: pass"
# The kernel's CPU seconds per cell: a first cell hooks IPython's cell events, a last one prints them.
HOOK_CELL = ("import os as _os\n_cpu_pre, _cpu_cells = [], []\n"
             "_cpu_now = lambda: sum(_os.times()[:4])\n"
             "get_ipython().events.register('pre_run_cell', lambda *_: _cpu_pre.append(_cpu_now()))\n"
             "get_ipython().events.register('post_run_cell',\n"
             "                              lambda *_: _cpu_pre and _cpu_cells.append(_cpu_now() - _cpu_pre[-1]))")
CPU_CELL = "print('[cpu]', _cpu_now(), *_cpu_cells)"


def kernel_in_this_session() -> None:
    """Start kernels in this process's session, so they share its autogroup with the burners.

    jupyter_client starts every kernel in a new session (`start_new_session=True`), and Linux schedules
    each session as its own autogroup: a kernel would then compete with the burners' group as one group
    against another (a whole core to itself) and, in a high-priority group, leave that group for a
    nice-0 one that other users' work starves. Here the kernel gets its own process group instead (so
    jupyter_client can still signal it alone) in this session: the kernel and the burners are three
    processes sharing two cores.
    """
    from jupyter_client import launcher

    def popen(cmd, **kwargs):
        if kwargs.pop("start_new_session", False):
            kwargs["process_group"] = 0
        return subprocess.Popen(cmd, **kwargs)

    launcher.Popen = popen


def burners(n: int) -> list[subprocess.Popen]:
    """`n` processes that each keep one core busy until killed."""
    return [subprocess.Popen([sys.executable, "-c", BURN]) for _ in range(n)]


def cpu_seconds(procs: list[subprocess.Popen]) -> float:
    """The CPU seconds the processes have used so far (user + system, from /proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    return sum(sum(map(int, Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()[11:13])) / ticks
               for p in procs)


def durations(nb) -> list[float]:
    return [c.metadata.get("papermill", {}).get("duration") or 0.0 for c in nb.cells]


def run_notebook(path: Path, parameters: dict, cwd: Path) -> tuple[object, float, float]:
    """The executed notebook, its papermill wall seconds and the kernel's CPU seconds (a last cell asks)."""
    import nbformat
    import papermill

    folder = Path(tempfile.mkdtemp(prefix="class_profile_"))
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(HOOK_CELL))
    nb.cells.append(nbformat.v4.new_code_cell(CPU_CELL))
    nbformat.write(nb, folder / f"in_{path.name}")
    started = time.perf_counter()
    ran = papermill.execute_notebook(str(folder / f"in_{path.name}"), str(folder / path.name), parameters=parameters,
                                     kernel_name="rivernav", cwd=str(cwd), progress_bar=False, log_output=False)
    wall = time.perf_counter() - started
    cpu, *per_cell = map(float, "".join(o.get("text", "") for o in ran.cells[-1].outputs).split()[1:])
    ran.cells = ran.cells[1:-1]
    for cell, seconds in zip([c for c in ran.cells if c.cell_type == "code"], per_cell):
        cell.metadata["cpu_s"] = seconds
    return ran, wall, cpu


def print_cells(nb) -> None:
    """Each code cell's seconds and first line, slowest first (where a notebook's Run All goes)."""
    cells = [(d, c.metadata.get("cpu_s", 0.0), i, c.source.strip().splitlines()[0] if c.source.strip() else "")
             for i, (c, d) in enumerate(zip(nb.cells, durations(nb))) if c.cell_type == "code"]
    for seconds, cpu, index, first in sorted(cells, reverse=True):
        print(f"  cell {index:>2} {seconds:6.2f} s wall {cpu:6.2f} s cpu  {first[:80]}")


def section_rows(only: list[str], procs: list[subprocess.Popen], show_cells: bool = False) -> list[dict]:
    rows = []
    for path in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        if only and path.stem[:2] not in only:
            continue
        profile = CLASS / f"{path.stem}.json"
        parameters = json.loads(profile.read_text()) if profile.is_file() else {}
        burned = cpu_seconds(procs)
        nb, wall, cpu = run_notebook(path, parameters, NOTEBOOKS)
        burned = cpu_seconds(procs) - burned
        cells = durations(nb)
        if show_cells:
            print_cells(nb)
        slowest = max(range(len(cells)), key=cells.__getitem__)
        rows.append({"notebook": path.stem, "run_all_s": sum(cells), "papermill_s": wall, "cpu_s": cpu,
                     "cores_had": (cpu + burned) / wall, "load": os.getloadavg()[0],
                     "slowest": f"cell {slowest} ({cells[slowest]:.1f} s)",
                     "shipped": sum("[class] shipped result" in "".join(o.get("text", "") for o in c.get("outputs", []))
                                    for c in nb.cells if c.cell_type == "code")})
        print(rows[-1], flush=True)
    return rows


def exercise_rows() -> list[dict]:
    import nbformat

    rows = []
    folder = NOTEBOOKS / "exercises"
    for path in sorted(folder.glob("ex*.ipynb"), key=lambda p: int(p.stem[2:].split("_")[0])):
        nb = nbformat.read(path, as_version=4)
        answer = next(c for c in nb.cells if "exercise-answer" in c.metadata.get("tags", []))
        answer.source = f"from rivernav.exercises.solutions.{path.stem} import *  # noqa: F403"
        solved = Path(tempfile.mkdtemp(prefix="class_profile_")) / path.name
        nbformat.write(nb, solved)
        ran, _, _ = run_notebook(solved, {}, folder)
        checks = [d for c, d in zip(ran.cells, durations(ran)) if c.cell_type == "code" and "check(" in c.source]
        passed = all("[FAIL]" not in "".join(o.get("text", "") for o in c.get("outputs", []))
                     for c in ran.cells if c.cell_type == "code")
        rows.append({"exercise": path.stem, "checks": len(checks), "slowest_check_s": max(checks, default=0.0),
                     "load": os.getloadavg()[0],
                     "all_checks_s": sum(checks), "passed": passed})
        print(rows[-1], flush=True)
    return rows


def table(rows: list[dict], columns: list[str]) -> str:
    fmt = lambda v: f"{v:.2f}" if isinstance(v, float) and v < 10 else f"{v:.1f}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    return "\n".join(lines + ["| " + " | ".join(fmt(r[c]) for c in columns) + " |" for r in rows])


def commit() -> str:
    done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return done.stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=[], help="section notebooks by number, e.g. 00 09")
    ap.add_argument("--no-exercises", action="store_true")
    ap.add_argument("--burners", type=int, default=2, help="CPU burner processes (default 2: both cores)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--cells", action="store_true", help="print every cell's seconds and first line (profiling)")
    ap.add_argument("--own-session", action="store_true",
                    help="kernels in their own session (autogroup), as jupyter_client starts them")
    args = ap.parse_args()
    if not args.own_session:
        kernel_in_this_session()
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    procs = burners(args.burners)
    try:
        time.sleep(2)  # the burners at full speed before the first notebook starts
        sections = section_rows(args.only, procs, args.cells)
        exercises = [] if args.no_exercises else exercise_rows()
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()
    args.out.write_text(report(args, sections, exercises, load_before, started))
    print(args.out.read_text())


def autogroup() -> str:
    """This process's scheduling group as Linux reports it, e.g. "/autogroup-561 nice -10"."""
    try:
        return Path("/proc/self/autogroup").read_text().strip()
    except OSError:
        return "unknown"


def report(args, sections: list[dict], exercises: list[dict], load_before: tuple, started: str) -> str:
    worst = max((r["run_all_s"] for r in sections), default=0.0)
    worst_check = max((r["slowest_check_s"] for r in exercises), default=0.0)
    flags = (" --only " + " ".join(args.only) if args.only else "") + (" --no-exercises" if args.no_exercises else "")
    where = ("each kernel in its own session (its own autogroup), as jupyter_client starts it" if args.own_session
             else "each kernel in this script's session, so the kernel and the burners share one autogroup: "
                  "three busy processes on the two cores")
    text = [
        "# The class profile under load (issue 24 item 3)", "",
        f"`python benchmarks/class_profile.py{flags}` at {commit()}, {started}, {platform.node() or 'this machine'} "
        f"({os.cpu_count()} cores), scheduling group {autogroup()}; {args.burners} CPU burners "
        f"(`python -c \"{BURN}\"`) running throughout, {where}. Load average before the burners "
        f"{load_before[0]:.1f} (other users' work on the shared machine). Section notebooks: "
        "notebooks/profiles/class/NN.json through papermill, a fresh kernel each. run_all_s: the sum of the "
        "cells' execution times (what a student waits after the kernel is up); papermill_s: wall time including "
        "the kernel's start; cpu_s: the kernel's CPU seconds (its own and its finished children's); cores_had: "
        "the CPU seconds the kernel and the burners got per second of the run (2.0: the two cores were all "
        "theirs; less: other users' work took the rest); shipped: cells that read a shipped result "
        "(data/class/, `make class`); load: the 1-minute load average when the notebook ended.", "",
        f"Worst Run All {worst:.1f} s (target {RUN_ALL_TARGET_S:g} s)" + (
            f"; slowest exercise check {worst_check:.1f} s (target {CHECK_TARGET_S:g} s)." if exercises else "."), "",
    ]
    if sections:
        text += ["## Section notebooks", "", table(sections, ["notebook", "run_all_s", "papermill_s", "cpu_s",
                                                              "cores_had", "slowest", "shipped", "load"]), ""]
    if exercises:
        text += ["## Exercise checks (reference solutions, first call in a fresh kernel)", "",
                 table(exercises, ["exercise", "checks", "slowest_check_s", "all_checks_s", "passed", "load"]), ""]
    return "\n".join(text)


if __name__ == "__main__":
    main()
