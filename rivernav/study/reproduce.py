"""Run every notebook through papermill with a profile's parameters; collect the report.

    python -m rivernav reproduce --profile paper --out build        # what `make reproduce` runs
    python -m rivernav reproduce --profile quick --only 03_bitstar   # one notebook, fast defaults
    python -m rivernav reproduce --scheduler tcp://HOST:8786        # the sweeps on a class's Dask cluster

Executed notebooks go to <out>/notebooks/, figures and tables (each notebook's `report_dir`) to
<out>/report/, an HTML rendering of each executed notebook and an index page to <out>/report/html/, and the
course book (rivernav.book: Sphinx, MathJax served from the book, so it reads offline) to <out>/book/html/.
A notebook that already ran with the same source, parameters, library code and data is skipped, so an
interrupted run resumes where it stopped (`--force` reruns everything). Notebooks that only count their
work run two at a time, each in its own kernel (`--jobs`, default 2); those that time the machine run
alone. `--scheduler` gives every notebook that declares a `scheduler` parameter (09's sweeps) the address
of a running Dask scheduler; the address is checked, and the scheduler reached once, before the first
notebook runs.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from rivernav import atomic
from rivernav.errors import RivernavError
from rivernav.resources import output_root

ROOT = output_root()  # the notebooks and build/: the checkout's (a wheel ships no notebooks: the working directory's)
NOTEBOOKS = ROOT / "notebooks"


def profile_parameters(profile: str, stem: str) -> dict:
    """The parameters a profile sets for one notebook ({} = the notebook's own fast defaults)."""
    from rivernav.study import (
        profiles,  # here, not at the top: every notebook imports this module, profiles imports torch
    )

    return profiles.profile(profile).notebook_parameters(stem)


def notebook_defaults(stem: str) -> dict:
    """The parameters a notebook declares, {name: default}, read from its cell tagged `parameters`.

    A default that is not a literal (an expression) is given as `...`: its type is then not checked.
    """
    path = NOTEBOOKS / f"{stem}.ipynb"
    if not path.is_file():
        known = ", ".join(nb.stem for nb in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")))
        raise RivernavError(f"no notebook {stem!r} in {NOTEBOOKS}; the notebooks are {known}")
    cells = [c for c in json.loads(path.read_text())["cells"] if "parameters" in c.get("metadata", {}).get("tags", [])]
    defaults = {}
    for cell in cells:
        source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        for node in ast.parse(source).body:  # `name = value` or `name: type = value`
            target = node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else getattr(
                node, "target", None) if isinstance(node, ast.AnnAssign) and node.value is not None else None
            if isinstance(target, ast.Name):
                try:
                    defaults[target.id] = ast.literal_eval(node.value)
                except ValueError:
                    defaults[target.id] = ...
    return defaults


def _fits(value, default) -> bool:
    """`value` may replace `default`: the same kind of literal (an int where a float is expected is fine;
    a bool is not a number, a float is not a count; JSON gives lists for tuples)."""
    if default is None or default is ...:
        return True
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(value, bool) and isinstance(default, bool)
    if isinstance(default, float):
        return isinstance(value, int | float)
    if isinstance(default, list | tuple):
        return isinstance(value, list | tuple)
    return isinstance(value, type(default))


def check_parameters(stem: str, parameters: dict) -> None:
    """Refuse parameters the notebook does not declare, of another type than its default, or out of range
    (`_out_of_range`), before it runs.

    papermill injects any name it is given, so a misspelt parameter would be ignored silently and the
    notebook would run on its fast default.
    """
    defaults = notebook_defaults(stem)
    for name, value in parameters.items():
        if name not in defaults:
            raise RivernavError(f"notebook {stem!r} has no parameter {name!r}; its parameters are "
                                f"{', '.join(defaults)} (see its cell tagged 'parameters')")
        if not _fits(value, defaults[name]):
            default = defaults[name]
            raise RivernavError(f"notebook {stem!r}: parameter {name} must be of type {type(default).__name__} "
                                f"like its default {default!r}, got {value!r} ({type(value).__name__})")
        if why := _out_of_range(name, value, defaults[name]):
            raise RivernavError(f"notebook {stem!r}: parameter {name} {why}, got {value!r} (default "
                                f"{defaults[name]!r})")


def check_injected_parameters(stem: str) -> None:
    """Check, inside notebook `stem`, the values papermill injected (`papermill -p name value`, or `reproduce`):
    names and values as `check_parameters` does, so a misspelt name or a value out of range stops the run.

    Each notebook calls it in the cell after its `parameters` cell. papermill inserts its injected cell (it
    starts with "# Parameters") just before; in an interactive session the cell before is another, and
    nothing is checked (the defaults are the notebook's own).
    """
    from IPython import get_ipython

    shell = get_ipython()
    history = shell.history_manager.input_hist_raw if shell is not None else []
    previous = history[-2] if len(history) >= 2 else ""
    if not previous.lstrip().startswith("# Parameters"):
        return
    given = {}
    for node in ast.parse(previous).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                given[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                given[node.targets[0].id] = ...
    check_parameters(stem, {k: v for k, v in given.items() if v is not ...})


FRACTIONS = frozenset({"light_share"})  # parameters that are shares of a whole: in [0, 1]


def _out_of_range(name: str, value, default) -> str:
    """Why a number (or each number of a list) is out of its parameter's range, "" if it is not.

    The range follows the default (our rule, so every notebook's numbers are covered without a table): finite
    always; a count whose default is >= 1 stays >= 1 (batches, episodes), a number whose default is >= 0 stays
    >= 0 (seeds, clearances, budgets); a current is a speed up to rivernav.flow.MAX_MEAN_CURRENT, a share <= 1.
    """
    from rivernav.flow import MAX_MEAN_CURRENT

    if isinstance(value, list | tuple):
        like = [d for d in default if isinstance(d, int | float)] if isinstance(default, list | tuple) else []
        return next((f"holds {v!r}: each {why}" for v in value if like and (why := _out_of_range(name, v, min(like)))),
                    "")
    if isinstance(value, bool) or not isinstance(value, int | float) or not isinstance(default, int | float):
        return ""
    if not math.isfinite(value):
        return "must be a finite number"
    if isinstance(default, int) and default >= 1 and value < 1:
        return "must be a whole number >= 1"
    if default >= 0 and value < 0:
        return "must be >= 0"
    if name.endswith("current") and value > MAX_MEAN_CURRENT:
        return f"is a current in m/s and must be at most {MAX_MEAN_CURRENT:g}"
    if name in FRACTIONS and value > 1:
        return "is a share and must be at most 1"
    return ""


def fingerprint(notebook: Path, parameters: dict) -> str:
    """What a notebook's output depends on: its source, its parameters, and the kit (code, data, pins)."""
    digest = hashlib.sha256(notebook.read_bytes())
    digest.update(json.dumps(parameters, sort_keys=True).encode())
    digest.update(kit_digest().encode())
    return digest.hexdigest()


def kit_digest() -> str:
    """SHA-256 over the package's Python files, the shipped data and environment.txt: a change to any of
    them makes every notebook run again, so no report mixes outputs of two versions of the kit."""
    files = sorted([*(ROOT / "rivernav").rglob("*.py"), *(ROOT / "data").rglob("*"), ROOT / "environment.txt"])
    digest = hashlib.sha256()
    for path in files:
        if path.is_file():
            digest.update(str(path.relative_to(ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def partial_path(output: Path) -> Path:
    """Where papermill writes a notebook while it runs (it saves after every cell): renamed to `output` only
    when the whole notebook ran, so a killed or failed run never leaves a half-executed `<stem>.ipynb`."""
    return output.with_name(f".{output.stem}.partial.ipynb")


def run_notebook(notebook: Path, out_dir: Path, parameters: dict, force: bool) -> tuple[str, float]:
    """Execute one notebook into <out>/notebooks unless it already ran with this kit and these parameters.

    Its `.done` stamp is removed first and written last (after the executed copy is renamed into place),
    so a notebook with a `.done` is one that finished: the report lists only those (`finished`)."""
    output = out_dir / "notebooks" / notebook.name
    stamp = output.with_suffix(".done")
    key = fingerprint(notebook, parameters)
    if not force and stamp.is_file() and stamp.read_text() == key and output.is_file():
        return "skipped (already ran with this kit and these parameters)", 0.0
    output.parent.mkdir(parents=True, exist_ok=True)
    stamp.unlink(missing_ok=True)
    start = time.perf_counter()
    partial = partial_path(output)
    execute(notebook, partial, parameters)
    os.replace(partial, output)
    atomic.write_text(stamp, key)
    return "ran", time.perf_counter() - start


def finished(out_dir: Path) -> list[Path]:
    """The executed notebooks in <out>/notebooks that finished (their `.done` stamp beside them), in order."""
    executed = sorted((out_dir / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    return [nb for nb in executed if nb.with_suffix(".done").is_file()]


def execute(notebook: Path, output: Path, parameters: dict) -> None:
    """papermill in its own process (so two notebooks can run side by side). Its log (with the kernel's start-up
    and shutdown chatter) goes to a file beside the executed copy; a failure prints the log's end here."""
    log = output.parent / f"{notebook.stem}.log"
    with tempfile.NamedTemporaryFile("w", suffix=".json", prefix=f"{notebook.stem}-") as given, log.open("w") as sink:
        json.dump(parameters, given)  # JSON is YAML: papermill's parameter file
        given.flush()
        done = subprocess.run([sys.executable, "-m", "papermill", str(notebook), str(output), "-f", given.name,
                               "-k", "rivernav", "--cwd", str(NOTEBOOKS), "--no-progress-bar"],
                              stdout=sink, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        tail = "\n".join(log.read_text(errors="replace").splitlines()[-40:])
        raise RivernavError(f"notebook {notebook.stem} failed; the end of papermill's log ({log}):\n{tail}\n"
                            f"The executed copy with the error is {output}. Fix it and rerun: finished notebooks "
                            f"are skipped")


# Notebooks that time work on the wall clock with both cores (MEO-BIT*'s threads, the executors, 09's local
# cluster and thread timing) run alone; every other notebook counts its work, so two of them can share the
# machine, each in its own kernel, without changing a result.
ALONE = frozenset({"04_meo_bitstar", "05_core_scheduler", "09_reproduction"})


# The shared stage starts its longest notebooks first (at paper scale), so the last one to finish is a short
# one and the slots end together (longest processing time first); the rest follow in order.
SLOWEST_FIRST = ("10_colregs", "07_dqn_training", "06_dqn_environment")


def stages(notebooks: list[Path], jobs: int) -> list[list[Path]]:
    """The order of work: one stage of the notebooks that may share the machine (run `jobs` at a time, slowest
    first), then each ALONE notebook as a stage of its own; with jobs=1, every notebook alone, in order."""
    if jobs == 1:
        return [[nb] for nb in notebooks]
    rank = {stem: i for i, stem in enumerate(SLOWEST_FIRST)}
    shared = sorted((nb for nb in notebooks if nb.stem not in ALONE), key=lambda nb: rank.get(nb.stem, len(rank)))
    return ([shared] if shared else []) + [[nb] for nb in notebooks if nb.stem in ALONE]


def export_html(out_dir: Path, timings: dict[str, float]) -> Path:
    """HTML of every executed notebook and an index page linking them and the figures and tables."""
    from nbconvert import HTMLExporter

    html_dir = out_dir / "report" / "html"
    html_dir.mkdir(parents=True, exist_ok=True)
    exporter = HTMLExporter()
    links, done = [], finished(out_dir)
    for executed in done:
        body, _ = exporter.from_filename(str(executed))
        atomic.write_text(html_dir / f"{executed.stem}.html", body)
        seconds = timings.get(executed.stem)
        took = f" ({seconds:.0f} s)" if seconds else ""
        links.append(f'<li><a href="{executed.stem}.html">{executed.stem}</a>{took}</li>')
    report = out_dir / "report"
    folders = [report / nb.stem for nb in done]  # a notebook's figures and tables: only if it finished
    figures = sorted(p.relative_to(report) for folder in folders for p in folder.glob("**/*.png"))
    tables = sorted(p.relative_to(report) for folder in folders for p in folder.glob("**/*.md"))
    items = lambda paths: "".join(f'<li><a href="../{p}">{p}</a></li>' for p in paths)  # noqa: E731
    index = html_dir / "index.html"
    atomic.write_text(
        index,
        "<!doctype html><meta charset='utf-8'><title>rivernav report</title>"
        "<h1>rivernav reproduction report</h1>"
        "<p>The same notebooks as a course book (contents, search, equations typeset offline): "
        "<a href='../../book/html/index.html'>book/html/index.html</a>.</p>"
        f"<h2>Notebooks</h2><ul>{''.join(links)}</ul>"
        f"<h2>Tables</h2><ul>{items(tables)}</ul><h2>Figures</h2><ul>{items(figures)}</ul>"
    )
    return index


def export_book(out_dir: Path, profile: str) -> Path:
    """The course book (rivernav.book) from <out>/notebooks and <out>/report into <out>/book/html/."""
    from rivernav.book import build_book, sources_for

    return build_book(sources_for(out_dir, profile), out_dir / "book")


def _jobs(text: str) -> int:
    if not (text.isascii() and text.isdigit()) or int(text) < 1:  # "²" is a digit to str.isdigit, not to int()
        raise argparse.ArgumentTypeError(f"--jobs takes a whole number >= 1, got {text!r}")
    return int(text)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--profile", default="paper", help="paper (default) or quick (the notebooks' fast defaults)")
    ap.add_argument("--out", default=str(ROOT / "build"), help="output directory (default: build/)")
    ap.add_argument("--only", nargs="*", help="notebook stems to run (default: all, in order)")
    ap.add_argument("--force", action="store_true", help="rerun notebooks that already ran")
    ap.add_argument("--jobs", type=_jobs, default=2,
                    help="notebooks run side by side when none of them times the machine (default: 2; 1: in order)")
    ap.add_argument("--scheduler", help="tcp://HOST:PORT of a running Dask scheduler for the notebooks' sweeps "
                                        "(default: each sweep starts a local cluster of 2 workers)")


def scheduler_parameters(stem: str, scheduler: str | None) -> dict:
    """{"scheduler": address} for a notebook that declares a `scheduler` parameter, else {}."""
    if scheduler is None or "scheduler" not in notebook_defaults(stem):
        return {}
    return {"scheduler": scheduler}


def check_scheduler_reachable(scheduler: str | None, timeout: str = "20s") -> None:
    """One clear RivernavError, before any notebook runs, if `scheduler` is not a Dask address or not reachable."""
    if scheduler is None:
        return
    from rivernav.sweeps.engine import connect

    with connect(scheduler, timeout=timeout):
        pass


def resume_command(args) -> str:
    """The command that continues an interrupted `reproduce` (the same one: finished notebooks are skipped)."""
    parts = ["python -m rivernav reproduce", f"--profile {args.profile}", f"--out {args.out}"]
    parts += [f"--only {' '.join(args.only)}"] if args.only else []
    parts += [f"--jobs {args.jobs}"] if getattr(args, "jobs", 2) != 2 else []
    parts += [f"--scheduler {args.scheduler}"] if getattr(args, "scheduler", None) else []
    return " ".join(parts)


def _run_stages(notebooks: list[Path], every: dict, out_dir: Path, args, timings: dict) -> None:
    """Run the notebooks stage by stage (`stages`), printing each as it finishes; its time into `timings`."""
    jobs, done = getattr(args, "jobs", 2), 0
    for stage in stages(notebooks, jobs):
        print(f"[{done + 1}-{done + len(stage)}/{len(notebooks)}] {', '.join(nb.stem for nb in stage)} "
              f"({args.profile}{f', {jobs} at a time' if len(stage) > 1 else ''}) ...", flush=True)
        pool = ThreadPoolExecutor(max_workers=jobs)
        try:
            runs = {pool.submit(run_notebook, nb, out_dir, every[nb], args.force): nb for nb in stage}
            for future in as_completed(runs):  # each notebook reported as it finishes
                notebook, (status, seconds) = runs[future], future.result()
                timings[notebook.stem] = seconds
                print(f"    {notebook.stem}: {status}" + (f" in {seconds:.0f} s" if seconds else ""), flush=True)
        finally:  # Ctrl-C reaches the papermill processes too (one process group): their threads end with them
            pool.shutdown(wait=True, cancel_futures=True)
        done += len(stage)


def run(args) -> int:
    """Run the notebooks of a profile into <out>/notebooks and collect <out>/report."""
    out_dir = atomic.check_writable_folder(Path(args.out).resolve(), "--out")
    notebooks = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
    if args.only:
        unknown = set(args.only) - {nb.stem for nb in notebooks}
        if unknown:
            raise RivernavError(f"unknown notebooks {sorted(unknown)}; known: {[nb.stem for nb in notebooks]}")
        notebooks = [nb for nb in notebooks if nb.stem in args.only]
    scheduler = getattr(args, "scheduler", None)
    every = {}
    for notebook in notebooks:  # every notebook's parameters checked before the first one runs
        every[notebook] = {**profile_parameters(args.profile, notebook.stem),
                           **scheduler_parameters(notebook.stem, scheduler),
                           "report_dir": str(out_dir / "report" / notebook.stem)}
        check_parameters(notebook.stem, every[notebook])
    check_scheduler_reachable(scheduler)
    timings, start = {}, time.perf_counter()
    try:
        _run_stages(notebooks, every, out_dir, args, timings)
    except KeyboardInterrupt:
        print(f"\ninterrupted; the notebooks that finished are kept and skipped next time; resume with "
              f"`{resume_command(args)}`", file=sys.stderr)
        return 130
    index = export_html(out_dir, timings)
    book = export_book(out_dir, args.profile)
    print(f"done in {time.perf_counter() - start:.0f} s. Report: {index}; the course book: {book}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
