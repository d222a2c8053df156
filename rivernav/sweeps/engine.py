"""The sweep engine: cells of conditions, their seeded tasks on a Dask cluster, finished cells cached on disk.

A sweep is a list of `Cell`s: one condition (JSON-able settings) and the explicit seeds of its runs. Each
cell splits into tasks of a few seeds; a task function `task(condition, seeds) -> rows` (a module-level
function, so any worker can unpickle it) turns one task into one JSON-able row per seed. Every random
choice comes from the task's own seeds, never from which worker runs it, so the table is the same with
1 worker, 2 workers or a class cluster.

When all the tasks of a cell are back, the client writes the cell to `<folder>/<key>.json`, where the
key hashes the task's identity, the condition, the seeds and the kit version (`kit_version`: the package
version and a hash of the package's sources and bundled maps, so an edit to the code, committed or not,
starts a fresh cache, while commits elsewhere in the repository keep it). A rerun
reads finished cells back and only submits the rest, so an interrupted sweep resumes. Workers write
nothing; the client writes only into the folder. A worker that dies mid-task costs only its tasks:
the scheduler reruns them on another worker (`retries` more covers tasks that raise).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
import warnings
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from tqdm.auto import tqdm

from rivernav import atomic
from rivernav.errors import RivernavError, is_count

TaskFunction = Callable[[dict, tuple[int, ...]], list[dict]]
# A row whose `cap_bound` is true depends on the machine's load (a wall-clock safety cap stopped some of its work
# before the counted work was done): its cell is returned but never cached, so a rerun computes it again.
CAP_BOUND = "cap_bound"
SCHEMES = ("tcp://", "tls://", "ucx://", "ws://", "wss://", "inproc://")
SOCKET_SCHEMES = ("tcp://", "tls://", "ws://", "wss://")  # addresses of a host and a TCP port


@dataclass(frozen=True)
class Cell:
    """One condition of a sweep and the seeds of its runs (an empty tuple: one unseeded run)."""

    condition: dict
    seeds: tuple[int, ...] = field(default_factory=tuple)

    def chunks(self, per_task: int) -> list[tuple[int, ...]]:
        """The cell's seeds in tasks of at most `per_task`, in order."""
        if not self.seeds:
            return [()]
        return [tuple(self.seeds[i : i + per_task]) for i in range(0, len(self.seeds), per_task)]


def kit_version() -> str:
    """The rivernav version and a hash of what decides a result: the package's Python sources and the maps.

    A content hash, not the git commit: a commit that touches neither (a notebook, the docs) keeps the
    cache, and an uncommitted edit to the code is seen. The DQN checkpoint is in each task's identity.
    """
    import rivernav
    from rivernav.resources import data_path

    package = Path(rivernav.__file__).parent
    digest = hashlib.sha256()
    sources = [(str(p.relative_to(package.parent)), p) for p in package.rglob("*.py")]
    maps = [(f"data/maps/{p.name}", p) for p in data_path("maps").glob("*.*")]
    for name, path in sorted(sources + maps):
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return f"{rivernav.__version__}+src.{digest.hexdigest()[:16]}"


worker_version = cache(kit_version)  # a worker hashes its sources once per process


def canonical(value) -> str:
    """JSON text that is the same for the same content (sorted keys, no spaces): what keys hash and files compare."""
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"))
    except TypeError as exc:
        raise RivernavError(f"sweep settings and rows must be JSON values (numbers, text, lists, dicts): {exc}") \
            from exc


def cell_record(task_id: dict, cell: Cell, version: str) -> dict:
    """Everything that decides a cell's rows: what its cache key hashes and its file stores beside the rows."""
    return {"task": task_id, "condition": cell.condition, "seeds": list(cell.seeds), "version": version}


def cell_key(record: dict) -> str:
    return hashlib.sha256(canonical(record).encode()).hexdigest()[:32]


class CellCache:
    """Finished cells, one JSON file per cell in `folder` (created at the first write)."""

    def __init__(self, folder: str | os.PathLike, overwrite: bool = False):
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise RivernavError(f"sweep folder {self.folder} is a file; give a folder (it is created if missing)")
        self.overwrite = overwrite

    def path(self, record: dict) -> Path:
        return self.folder / f"{cell_key(record)}.json"

    def load(self, record: dict) -> list[dict] | None:
        """The cell's rows if the folder holds them, else None; a file for another cell, or a damaged one (rows
        that are not a list of dicts, or that do not match the count and hash stored beside them), is an error.

        A cell written before the count and hash were stored (no `rows_sha256`) is read if its rows are a
        non-empty list of dicts; it cannot be checked further, and is not rewritten.
        """
        path = self.path(record)
        if not path.is_file():
            return None
        try:
            stored = json.loads(path.read_text())
            rows = stored.pop("rows")
            count, digest = stored.pop("row_count", None), stored.pop("rows_sha256", None)
        except (ValueError, KeyError, AttributeError, TypeError) as exc:
            raise RivernavError(f"{path} is not a sweep cell file ({exc}); move it out of the sweep folder") from exc
        if canonical(stored) != canonical(record):
            raise RivernavError(f"{path} holds another cell than its name says; move it out of the sweep folder")
        damage = _damage(rows, count, digest)
        if damage:
            raise RivernavError(f"sweep cell {path} is damaged ({damage}); delete it (rm {path}) and rerun the sweep "
                                "to compute that cell again")
        return rows

    def save(self, record: dict, rows: list[dict]) -> Path:
        """Write the cell (atomically); a file already holding different rows is replaced only with `overwrite`."""
        path = self.path(record)
        old = self.load(record)
        if old is not None and canonical(old) == canonical(rows):
            return path
        if old is not None and not self.overwrite:
            raise RivernavError(f"{path} already holds a different result for the same cell (same condition, seeds "
                                f"and code); something the key does not see changed (a dependency, a map file given "
                                f"by path?). Move the file away, or pass overwrite=True (CLI: --force) to replace it")
        self.folder.mkdir(parents=True, exist_ok=True)
        check = {"row_count": len(rows), "rows_sha256": rows_sha256(rows)}  # verified on every read
        atomic.write_text(path, json.dumps({**record, **check, "rows": rows}))  # rows keep their column order
        return path


def rows_sha256(rows: list[dict]) -> str:
    """The hash of a cell's rows as stored: what `CellCache.load` checks them against."""
    return hashlib.sha256(canonical(rows).encode()).hexdigest()


def _damage(rows, count, digest) -> str:
    """What is wrong with a cell's stored rows ("" if nothing): their type, their count, their hash."""
    if not isinstance(rows, list) or not all(isinstance(row, dict) for row in rows):
        return f"its rows are not a list of dicts: {str(rows)[:40]!r}"
    if digest is None:  # a cell written before the check was stored: only an empty one is refused
        return "it has no rows" if not rows else ""
    if count != len(rows):
        return f"it holds {len(rows)} rows, it was written with {count}"
    if digest != rows_sha256(rows):
        return "its rows do not match the hash written with them: they were edited"
    return ""


@contextmanager
def connect(scheduler: str | None = None, n_workers: int = 2, timeout: str = "20s"):
    """A Dask client: on the scheduler at `scheduler` ("tcp://HOST:PORT"), else on a fresh `LocalCluster`.

    The local cluster runs `n_workers` processes of one thread each (the tasks hold the GIL), under a
    nanny that restarts a worker that dies, its status page on a free port (no collision between users:
    a `None` address would still bind 8787) and its scratch space in a temporary folder removed afterwards.
    """
    from distributed import Client, LocalCluster

    check_scheduler(scheduler)
    if scheduler is not None:
        handshake(scheduler)
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise RivernavError(f"cannot reach the Dask scheduler at {scheduler} within {timeout} ({exc}); start "
                                f"it (dask scheduler; dask worker {scheduler} on each machine) and open its port "
                                f"from here, or leave the scheduler out (None, no --scheduler, no SCHEDULER=) "
                                f"to run on a local cluster") from exc
        with client:
            yield client
        return
    if not is_count(n_workers, least=1):
        raise RivernavError(f"n_workers must be a whole number >= 1, got {n_workers!r}")
    with tempfile.TemporaryDirectory(prefix="rivernav-dask-") as scratch, LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0",
            local_directory=scratch, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def check_scheduler(scheduler: str | None) -> tuple[str, int] | None:
    """(host, port) of a Dask address (tcp://HOST:PORT), None for None or an address without a TCP port (inproc://);
    anything else is one RivernavError."""
    if scheduler is None:
        return None
    shape = ("a scheduler address looks like tcp://HOST:PORT (e.g. --scheduler tcp://10.0.0.5:8786 or SCHEDULER="
             "tcp://10.0.0.5:8786; an IPv6 host in brackets, tcp://[::1]:8786); leave it out for a local cluster")
    if not str(scheduler).startswith(SCHEMES):
        raise RivernavError(f"{shape}; got {scheduler!r}")
    if not str(scheduler).startswith(SOCKET_SCHEMES):
        return None  # inproc:// (a scheduler in this very process) or ucx://: no host and port to check
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        host, port = parse_host_port(parse_address(str(scheduler))[1])
    except ValueError as exc:
        raise RivernavError(f"{shape}; got {scheduler!r} ({exc})") from None
    if not 1 <= int(port) <= 65535:
        raise RivernavError(f"{shape}; got {scheduler!r} (port {port} is outside 1-65535)")
    return host, int(port)


# Our choice: a scheduler on the same network answers its handshake in milliseconds; 5 s covers a slow Wi-Fi
# and is short enough that a wrong address (a web server, the dashboard's port) fails before anyone waits.
HANDSHAKE_SECONDS = 5.0
SCHEDULER_PORT, DASHBOARD_PORT = 8786, 8787  # Dask's defaults: `dask scheduler` listens on 8786, its web page 8787


def reach(scheduler: str, host: str, port: int, seconds: float) -> None:
    """A TCP connection to host:port within `seconds`, else one RivernavError: an unknown host, or nothing listening."""
    import socket

    fix = "check the address, or leave the scheduler out (None, no --scheduler, no SCHEDULER=) for a local cluster"
    try:
        socket.create_connection((host, port), timeout=seconds).close()
    except socket.gaierror:
        raise RivernavError(f"cannot reach the Dask scheduler at {scheduler}: unknown host {host!r}; {fix}") from None
    except OSError as exc:
        raise RivernavError(f"cannot reach the Dask scheduler at {scheduler}: nothing answers on port {port} "
                            f"({exc.strerror or type(exc).__name__}); start it (dask scheduler; dask worker "
                            f"{scheduler}), or {fix}") from None


def handshake(scheduler: str, seconds: float | None = None) -> None:
    """Open a Dask comm to `scheduler` and complete its handshake within `seconds`, else one RivernavError naming
    the address and the likely fix. (distributed's own connect waits for the handshake without a timeout, so a
    port where something else listens, e.g. the dashboard's, would hang it.)"""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor
    from concurrent.futures import TimeoutError as Late

    from distributed.comm import connect as comm_connect

    seconds = HANDSHAKE_SECONDS if seconds is None else seconds
    if (where := check_scheduler(scheduler)) is None:
        return
    host, port = where
    reach(scheduler, host, port, seconds)

    async def talk():
        comm = await asyncio.wait_for(comm_connect(scheduler, timeout=seconds, deserialize=False), seconds)
        await comm.close()

    with ThreadPoolExecutor(1) as pool:  # its own event loop: a notebook's kernel is already running one
        try:
            pool.submit(asyncio.run, talk()).result(timeout=seconds + 1.0)
        except (Exception, Late) as exc:  # refused, unknown host, timed out, not Dask's protocol
            why = f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:160].rstrip(": ")
            hint = (f"{DASHBOARD_PORT} is the scheduler's dashboard (a web page); its scheduler listens on "
                    f"{SCHEDULER_PORT}" if port == DASHBOARD_PORT else f"is a Dask scheduler running there? "
                    f"(`dask scheduler` listens on {SCHEDULER_PORT}; {DASHBOARD_PORT} is its dashboard)")
            raise RivernavError(f"cannot reach the Dask scheduler at {scheduler} within {seconds:g} s ({why}); {hint}; "
                                f"start one (dask scheduler; dask worker {scheduler}) or leave the scheduler out "
                                f"(None, no --scheduler, no SCHEDULER=) to run on a local cluster") from None


def run_task(task: TaskFunction, condition: dict, seeds: tuple[int, ...]) -> dict:
    """One task on a worker: its rows, and the kit version that made them (checked against the client's)."""
    return {"version": worker_version(), "rows": task(dict(condition), tuple(seeds))}


@dataclass(frozen=True)
class RunOptions:
    """Where and how `run_cells` runs the tasks; none of it enters a cell's key or changes a row.

    scheduler: "tcp://HOST:PORT" of a Dask scheduler (None: a `LocalCluster` of `n_workers` processes);
    client: an existing `distributed.Client` (then neither is used); overwrite: replace a cached cell that
    holds a different result; retries: reruns of a task that raised (a dead worker's tasks are rerun by the
    scheduler anyway)."""

    scheduler: str | None = None
    n_workers: int = 2
    client: object = None
    progress: bool = True
    overwrite: bool = False
    retries: int = 2


def run_cells(task: TaskFunction, task_id: dict, cells: Sequence[Cell], folder: str | os.PathLike, *,
              per_task: int = 5, desc: str = "sweep", how: RunOptions = RunOptions()) -> list[list[dict]]:
    """Every cell's rows, in cell order: from the folder's cache, the rest computed as Dask tasks of at most
    `per_task` seeds (`desc` labels the progress bar).

    task_id: JSON-able identity of `task` and its fixed inputs (name, agent checksum, ...): part of each key.
    `how.client` is used if given, else `connect(how.scheduler, how.n_workers)` makes one, only if some cell
    is not cached yet. On a given scheduler or client every task's kit version must be the client's (the key
    names the client's code); a local cluster runs this checkout. A task that still fails after `how.retries`
    raises here; finished cells stay saved.
    """
    if not is_count(per_task, least=1):
        raise RivernavError(f"per_task (seeds per task) must be a whole number >= 1, got {per_task!r}")
    check_scheduler(how.scheduler)
    cache, version = CellCache(folder, how.overwrite), kit_version()
    records = [cell_record(task_id, cell, version) for cell in cells]
    results = [cache.load(record) for record in records]
    todo = [i for i, rows in enumerate(results) if rows is None]
    if not todo:
        return results
    remote = how.client is not None or how.scheduler is not None  # a local cluster runs this very checkout
    pending = _Pending(task, cells, records, cache, per_task, desc)
    with _client(how.client, how.scheduler, how.n_workers) as cl:
        _compute(cl, pending, todo, results, how, remote)
    return results


@dataclass(frozen=True)
class _Pending:
    """What `_compute` computes the cells with: the task, every cell with its record, the cache."""

    task: TaskFunction
    cells: Sequence[Cell]
    records: list[dict]
    cache: CellCache
    per_task: int
    desc: str


@contextmanager
def _client(client, scheduler, n_workers):
    if client is not None:
        yield client
    else:
        with connect(scheduler, n_workers) as own:
            yield own


def _compute(client, pending: _Pending, todo: list[int], results: list, how: RunOptions, remote: bool) -> None:
    """Submit the tasks of the cells in `todo`, save each cell as its last task returns, fill `results`.

    `remote`: the workers may run another checkout, so each task's kit version must match the client's.
    """
    from distributed import as_completed

    cells, records, desc = pending.cells, pending.records, pending.desc
    futures, parts, bound = {}, {}, []
    for i in todo:
        chunks = cells[i].chunks(pending.per_task)
        parts[i] = [None] * len(chunks)
        for j, seeds in enumerate(chunks):
            future = client.submit(run_task, pending.task, cells[i].condition, seeds, pure=False, retries=how.retries)
            futures[future] = (i, j)
    try:
        with tqdm(total=len(futures), desc=desc, unit="task", disable=not how.progress) as bar:
            for future in as_completed(futures):
                i, j = futures[future]
                out = future.result()
                if remote and out["version"] != records[i]["version"]:
                    raise RivernavError(f"a worker runs rivernav {out['version']}, this client "
                                        f"{records[i]['version']}; install the same code on the cluster's workers")
                parts[i][j] = out["rows"]
                if all(p is not None for p in parts[i]):
                    rows = [row for part in parts[i] for row in part]
                    results[i] = json.loads(json.dumps(rows))  # exactly what a rerun reads back
                    if any(row.get(CAP_BOUND) for row in rows):
                        bound.append(i)
                    else:
                        pending.cache.save(records[i], results[i])
                bar.update()
    finally:
        client.cancel([f for f in futures if not f.done()])
    if bound:
        shown = ", ".join(map(str, bound[:5])) + (", ..." if len(bound) > 5 else "")
        warnings.warn(f"{desc}: in {len(bound)} cell(s) (numbers {shown}) a wall-clock safety cap stopped a "
                      f"plan before its counted work was done, so those rows (cap_bound=True) depend on the "
                      f"machine's load; they are not cached: rerun on a quieter machine, or raise "
                      f"NavigatorConfig.plan_cap_s / replan_cap_s", LoadDependentWarning, stacklevel=3)


class LoadDependentWarning(UserWarning):
    """Some cells of a sweep depend on the machine's load (a wall-clock cap bound): returned, not cached."""
