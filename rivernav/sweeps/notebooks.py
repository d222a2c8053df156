"""A notebook sweep: one notebook over a list of parameter values, one papermill run per task.

Each value is a cell of the engine: the task executes the notebook (sent with the task, so a class
cluster's workers need only the kit) with that parameter and returns the executed notebook, which the
client caches like any cell and writes as `<folder>/<stem>_<parameter>=<value>.ipynb`. The cache key
hashes the notebook's source, so editing the notebook reruns it.
"""

from __future__ import annotations

import hashlib
import os
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from functools import partial
from pathlib import Path

import pandas as pd

from rivernav.errors import RivernavError
from rivernav.sweeps.engine import Cell, RunOptions, canonical, run_cells

KERNEL = "rivernav"  # the kit's Jupyter kernel, as `make reproduce` runs notebooks


def notebook_task(condition: dict, seeds: tuple[int, ...], source: str, kernel: str, cwd: str | None) -> list[dict]:
    """Execute the notebook `source` with `condition["parameters"]`; one row: the executed notebook's JSON text."""
    import nbformat
    import papermill

    from rivernav.resources import output_root

    nb = nbformat.reads(source, as_version=4)
    run = partial(papermill.execute_notebook, nb, None, parameters=condition["parameters"], kernel_name=kernel,
                  progress_bar=False, cwd=str(output_root() / cwd) if cwd else None)
    with ThreadPoolExecutor(1) as fresh:  # nbclient runs its own event loop: not on a Dask worker's thread
        done = fresh.submit(run).result()
    return [{"notebook": nbformat.writes(done)}]


def run_notebook_sweep(notebook: str | os.PathLike, parameter: str, values: list, folder: str | os.PathLike, *,
                       fixed: dict | None = None, cwd: str | None = "notebooks", kernel: str = KERNEL,
                       how: RunOptions | None = None) -> pd.DataFrame:
    """Run `notebook` once per value of `parameter` (with the `fixed` parameters too) on the sweep engine.

    cwd: the working directory of each run, relative to the kit (the notebooks' own folder by default).
    how: where the runs go (`RunOptions`: a local cluster, a scheduler or a client; `overwrite` also lets an
    executed notebook replace a file of other content; default: a local cluster); its `retries` are not used.
    Returns one row per value: the value and the executed notebook's path. A notebook that fails raises
    papermill's error (no retries: it would fail again); the values finished before stay cached.
    """
    how = how or RunOptions()
    path = Path(notebook)
    if not path.is_file():
        raise RivernavError(f"notebook {path} not found")
    if not isinstance(values, (list, tuple)) or not values:
        raise RivernavError(f"values must be a non-empty list of {parameter!r} values, got {values!r}")
    source = path.read_text()
    fixed = dict(fixed or {})
    cells = [Cell({"parameters": {**fixed, parameter: value}}) for value in values]
    canonical([c.condition for c in cells])  # JSON values only
    task_id = {"kind": "notebook", "name": path.name, "sha256": hashlib.sha256(source.encode()).hexdigest()[:16],
               "kernel": kernel, "cwd": cwd}
    results = run_cells(partial(notebook_task, source=source, kernel=kernel, cwd=cwd), task_id, cells, folder,
                        per_task=1, desc=path.stem, how=replace(how, retries=0))
    rows = []
    for value, (row,) in zip(values, results):
        shown = re.sub(r"[^\w.+-]", "_", str(value))  # a value as a file name
        out = Path(folder) / f"{path.stem}_{parameter}={shown}.ipynb"
        _write_new(out, row["notebook"], how.overwrite)
        rows.append({parameter: value, "notebook": str(out)})
    return pd.DataFrame(rows)


def _write_new(path: Path, text: str, overwrite: bool) -> None:
    """Write `text` to `path`; a file there with other content is replaced only with `overwrite`."""
    if path.is_file() and path.read_text() != text and not overwrite:
        raise RivernavError(f"{path} exists with other content; move it away or pass overwrite=True")
    path.write_text(text)
