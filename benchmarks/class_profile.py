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
SHARE_OF_A_CORE = 2 / 3  # a kernel beside two burners on two cores: three busy processes share two cores
CPU_CELL = ("import os as _os\n_t = _os.times()\n"
            "print(f'[cpu] {_t.user + _t.system + _t.children_user + _t.children_system:.2f}')")


def burners(n: int) -> list[subprocess.Popen]:
    """`n` processes that each keep one core busy until killed."""
    return [subprocess.Popen([sys.executable, "-c", BURN]) for _ in range(n)]


def durations(nb) -> list[float]:
    return [c.metadata.get("papermill", {}).get("duration") or 0.0 for c in nb.cells]


def run_notebook(path: Path, parameters: dict, cwd: Path) -> tuple[object, float, float]:
    """The executed notebook, its papermill wall seconds and the kernel's CPU seconds (a last cell asks)."""
    import nbformat
    import papermill

    folder = Path(tempfile.mkdtemp(prefix="class_profile_"))
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(CPU_CELL))
    nbformat.write(nb, folder / f"in_{path.name}")
    started = time.perf_counter()
    ran = papermill.execute_notebook(str(folder / f"in_{path.name}"), str(folder / path.name), parameters=parameters,
                                     kernel_name="rivernav", cwd=str(cwd), progress_bar=False, log_output=False)
    wall = time.perf_counter() - started
    cpu = float("".join(o.get("text", "") for o in ran.cells[-1].outputs).split()[-1])
    ran.cells.pop()
    return ran, wall, cpu


def section_rows(only: list[str]) -> list[dict]:
    rows = []
    for path in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        if only and path.stem[:2] not in only:
            continue
        profile = CLASS / f"{path.stem}.json"
        parameters = json.loads(profile.read_text()) if profile.is_file() else {}
        nb, wall, cpu = run_notebook(path, parameters, NOTEBOOKS)
        cells = durations(nb)
        slowest = max(range(len(cells)), key=cells.__getitem__)
        rows.append({"notebook": path.stem, "run_all_s": sum(cells), "papermill_s": wall, "cpu_s": cpu,
                     "burners_only_s": cpu / SHARE_OF_A_CORE, "load": os.getloadavg()[0],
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
    fmt = lambda v: f"{v:.1f}" if isinstance(v, float) else str(v)  # noqa: E731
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
    args = ap.parse_args()
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    procs = burners(args.burners)
    try:
        time.sleep(2)  # the burners at full speed before the first notebook starts
        sections = section_rows(args.only)
        exercises = [] if args.no_exercises else exercise_rows()
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()
    worst = max((r["run_all_s"] for r in sections), default=0.0)
    worst_check = max((r["slowest_check_s"] for r in exercises), default=0.0)
    text = [
        "# The class profile under load (issue 24 item 3)", "",
        f"`python benchmarks/class_profile.py{' --only ' + ' '.join(args.only) if args.only else ''}"
        f"{' --no-exercises' if args.no_exercises else ''}` at {commit()}, {started}, "
        f"{platform.node() or 'this machine'} ({os.cpu_count()} cores), {args.burners} CPU burners "
        f"(`python -c \"{BURN}\"`) running throughout; load "
        f"average before the burners {load_before[0]:.1f} (other users' work on the shared machine, on top of the "
        "burners). Section notebooks: notebooks/profiles/class/NN.json through papermill, a fresh kernel each. "
        "Run All: the sum of the cells' execution times; papermill: wall time including the kernel's start; "
        "shipped: cells that read a shipped result (data/class/, `make class`); load: the 1-minute load average "
        "when the run ended (2 of it are the burners). cpu_s: the kernel's CPU seconds from its start to the "
        "last cell (its own and its finished children's), which other users' load changes little; "
        f"burners_only_s = cpu_s / {SHARE_OF_A_CORE:.2f}, the Run All a kernel would take beside the two burners "
        "alone (three busy processes sharing two cores): an estimate from the measured CPU, not a measurement.",
        "",
        f"Worst Run All {worst:.1f} s (target {RUN_ALL_TARGET_S:g} s)" + (
            f"; slowest exercise check {worst_check:.1f} s (target {CHECK_TARGET_S:g} s)." if exercises else "."), "",
    ]
    if sections:
        text += ["## Section notebooks", "", table(sections, ["notebook", "run_all_s", "papermill_s", "cpu_s",
                                                              "burners_only_s", "slowest", "shipped", "load"]), ""]
    if exercises:
        text += ["## Exercise checks (reference solutions, first call in a fresh kernel)", "",
                 table(exercises, ["exercise", "checks", "slowest_check_s", "all_checks_s", "passed", "load"]), ""]
    args.out.write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
