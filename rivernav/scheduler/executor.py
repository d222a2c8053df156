"""`AffinityExecutor`: a `concurrent.futures.Executor` whose workers are pinned to P- or E-cores.

`submit(fn, *args, kind="compute"|"light", **kw)` queues compute work (collision checks, path
evaluation, DQN inference) for P-workers and light work (I/O, monitoring, bookkeeping) for E-workers.
A class with no workers sends its kind to the other class.

Work stealing, the rule: a worker first takes its own class's queue; when that is empty it takes the
other class's oldest task if more of those are queued than the other class's idle (or waking) workers
will start, plus a margin (`steal_margins`). A P-worker takes light work whenever it would otherwise
wait (it runs light work no slower), so its margin is 0. An E-worker runs compute work r times slower
(r = `topology.speed_ratio`); with n_p busy P-workers and tasks of similar size, the q-th queued task
would finish on a P-worker after about q / n_p P-task times, on this E-worker after r of them, so it
steals only when q > n_p (r - 1): then starting it now shortens the makespan. An E-worker therefore
never takes compute work while a P-worker is idle.

Mode "thread" pins each worker thread with `os.sched_setaffinity(0, cpus)` (on Linux pid 0 is the
calling thread); NumPy, SciPy and torch release the GIL, so threads run in parallel. Mode "process"
gives each worker thread its own pinned worker process, for pure-Python work the GIL would serialise
(tasks and results must pickle; each task pays one inter-process round trip).

Any other Executor (a `ThreadPoolExecutor`, a distributed engine's executor) can stand in wherever
rivernav takes an executor: call `rivernav.scheduler.submit(executor, fn, ..., kind=...)`.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
import weakref
from collections import deque
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures import TimeoutError as FuturesTimeout
from dataclasses import dataclass, replace

from rivernav.errors import RivernavError
from rivernav.scheduler.topology import CoreTopology, E, P, format_cpulist

COMPUTE, LIGHT = "compute", "light"
KINDS = (COMPUTE, LIGHT)
_CAN_PIN = hasattr(os, "sched_setaffinity")


@dataclass
class WorkerStats:
    """What one worker did. `native_id` is the OS thread id (thread mode) or the worker process id."""

    name: str
    core_class: str  # "P" or "E"
    cpus: frozenset[int]  # the CPUs it is pinned to
    native_id: int | None = None
    pinned: bool = False
    tasks: int = 0
    stolen: int = 0  # tasks of the other class's queue it took
    busy_seconds: float = 0.0  # wall time spent running tasks

    def describe(self) -> str:
        return (
            f"{self.name}: {self.core_class} on CPUs {format_cpulist(self.cpus)}, {self.tasks} tasks "
            f"({self.stolen} stolen), busy {self.busy_seconds:.3f} s"
        )


class _Dispatch:
    """State shared by the executor and its workers (not the executor itself, so it can be collected)."""

    def __init__(self, n_p: int, n_e: int, margin: dict[str, float]):
        self.lock = threading.Lock()
        self.margin = margin  # extra queued tasks of a class before the other class steals from it
        self.startup_errors: list[BaseException] = []  # e.g. a worker process that could not start
        self.queues = {P: deque(), E: deque()}
        self.idle = {P: [], E: []}  # wake locks of sleeping workers, held while they sleep
        # Workers woken (or starting) but not yet back at the queues: the other class leaves work to them.
        self.waking = {P: n_p, E: n_e}
        self.closed = False

    def wake_for(self, home: str):
        """Under the lock, after queueing on `home`: the wake lock of the worker that should start it."""
        other = E if home == P else P
        for cls in (home, other):
            if self.idle[cls] and (cls == home or len(self.queues[home]) > self.waking[home] + self.margin[home]):
                self.waking[cls] += 1
                return self.idle[cls].pop()
        return None

    def close(self, cancel: bool) -> list:
        """Stop accepting work; wake everyone; return the queued items to cancel if asked."""
        with self.lock:
            self.closed = True
            dropped = []
            if cancel:
                for queue in self.queues.values():
                    dropped.extend(queue)
                    queue.clear()
            wakers = self.idle[P] + self.idle[E]
            for cls in (P, E):
                self.waking[cls] += len(self.idle[cls])
                self.idle[cls].clear()
        for wake in wakers:
            wake.release()
        return dropped


class AffinityExecutor(Executor):
    """Pinned P- and E-worker pools behind one `concurrent.futures.Executor`.

    topology: a `CoreTopology`; default `CoreTopology.detect()`. One worker per P/E slot.
    mode: "thread" (default) or "process" (pure-Python work; see the module docstring).
    mp_context: multiprocessing context for process mode (default: the platform's default).
    """

    accepts_kind = True  # rivernav.scheduler.submit passes `kind=` to executors that say so

    def __init__(self, topology: CoreTopology | None = None, mode: str = "thread", mp_context=None):
        if mode not in ("thread", "process"):
            raise RivernavError(f"mode must be 'thread' or 'process', got {mode!r}")
        self.topology = CoreTopology.detect() if topology is None else topology
        self.mode = mode
        _check_cpus_allowed(self.topology)
        self._home = {COMPUTE: P if self.topology.n_p else E, LIGHT: E if self.topology.n_e else P}
        self._dispatch = _Dispatch(self.topology.n_p, self.topology.n_e, steal_margins(self.topology))
        self._stats: list[WorkerStats] = []
        self._threads: list[threading.Thread] = []
        ready = threading.Barrier(self.topology.n_workers + 1)
        context = mp_context or (multiprocessing.get_context() if mode == "process" else None)
        for cls, count in ((P, self.topology.n_p), (E, self.topology.n_e)):
            for i in range(count):
                stats = WorkerStats(f"{cls}{i}", cls, self.topology.cpus(cls))
                thread = threading.Thread(
                    target=_worker_loop, args=(self._dispatch, stats, ready, context), name=f"rivernav-{cls}{i}",
                    daemon=True,  # never hang interpreter exit; the finalizer below stops them politely
                )
                self._stats.append(stats)
                self._threads.append(thread)
                thread.start()
        ready.wait()  # every worker has pinned itself (and started its process) before the first submit
        weakref.finalize(self, self._dispatch.close, False)
        if self._dispatch.startup_errors:
            self.shutdown(wait=True)
            error = self._dispatch.startup_errors[0]
            raise RivernavError(f"a {mode} worker could not start: {error!r}; try mode='thread'") from error

    def submit(self, fn, /, *args, kind: str = COMPUTE, **kwargs) -> Future:
        """Queue `fn(*args, **kwargs)` as `kind` work ("compute" -> P-workers, "light" -> E-workers)."""
        home = self._home.get(kind)
        if home is None:
            raise RivernavError(f"kind must be one of {KINDS}, got {kind!r}")
        future = Future()
        dispatch = self._dispatch
        with dispatch.lock:
            if dispatch.closed:
                raise RuntimeError("cannot schedule new futures after shutdown")
            dispatch.queues[home].append((future, fn, args, kwargs))
            wake = dispatch.wake_for(home)
        if wake is not None:
            wake.release()
        return future

    def map(self, fn, *iterables, timeout: float | None = None, chunksize: int = 1, kind: str = COMPUTE):
        """As `Executor.map`, with every call queued as `kind` work (`chunksize` is ignored, as for threads)."""
        end = None if timeout is None else time.monotonic() + timeout
        futures = [self.submit(fn, *args, kind=kind) for args in zip(*iterables, strict=False)]

        def results():
            try:
                futures.reverse()  # pop from the end: results come back in input order
                while futures:
                    left = None if end is None else end - time.monotonic()
                    if left is not None and left <= 0:
                        raise FuturesTimeout()
                    yield futures.pop().result(left)
            finally:
                for future in futures:
                    future.cancel()

        return results()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """As `Executor.shutdown`: no new work; queued work runs unless `cancel_futures`; join if `wait`."""
        for future, *_ in self._dispatch.close(cancel_futures):
            future.cancel()
        if wait:
            me = threading.current_thread()
            for thread in self._threads:
                if thread is not me:
                    thread.join()

    def stats(self) -> list[WorkerStats]:
        """A snapshot of every worker's statistics (P-workers first)."""
        return [replace(s) for s in self._stats]

    def queued(self) -> dict[str, int]:
        """Tasks waiting per class queue, e.g. {"P": 3, "E": 0}."""
        with self._dispatch.lock:
            return {cls: len(q) for cls, q in self._dispatch.queues.items()}

    def __repr__(self) -> str:
        return f"AffinityExecutor({self.topology.describe()}, mode={self.mode!r})"


def submit(executor: Executor, fn, /, *args, kind: str = COMPUTE, **kwargs) -> Future:
    """Submit to any Executor: `kind` goes to executors that route by it, plain `submit` for the rest."""
    if kind not in KINDS:
        raise RivernavError(f"kind must be one of {KINDS}, got {kind!r}")
    if getattr(executor, "accepts_kind", False):
        return executor.submit(fn, *args, kind=kind, **kwargs)
    return executor.submit(fn, *args, **kwargs)


def steal_margins(topology: CoreTopology, light_speedup: float = 1.0) -> dict[str, float]:
    """Queued tasks of each class, beyond its idle workers, before the other class steals (module docstring).

    "P": E-workers steal compute work once n_p (r - 1) tasks wait; "E": P-workers steal light work at once
    unless they run it slower than E-workers (`light_speedup` < 1).
    """
    return {
        P: topology.n_p * max(0.0, topology.speed_ratio - 1.0),
        E: topology.n_e * max(0.0, 1.0 / light_speedup - 1.0),
    }


def _check_cpus_allowed(topology: CoreTopology) -> None:
    if not _CAN_PIN:
        return
    allowed = os.sched_getaffinity(0)
    missing = (topology.p_cpus | topology.e_cpus) - allowed
    if missing:
        raise RivernavError(
            f"the topology pins workers to CPUs {format_cpulist(missing)}, which this process may not use "
            f"(allowed: {format_cpulist(allowed)}); build it with CoreTopology.detect() or from_spec()"
        )


def _pin(cpus) -> bool:
    """Pin the calling thread (Linux: pid 0 is the calling thread) to `cpus`."""
    if not _CAN_PIN:
        return False
    try:
        os.sched_setaffinity(0, cpus)
    except OSError:
        return False
    return True


def _pinned_process_id(cpus) -> tuple[int, bool]:
    return os.getpid(), (set(os.sched_getaffinity(0)) == set(cpus)) if _CAN_PIN else False


def _worker_loop(dispatch: _Dispatch, stats: WorkerStats, ready: threading.Barrier, context) -> None:
    """Take work by the stealing rule in the module docstring; sleep on a private lock when there is none."""
    own = stats.core_class
    other = E if own == P else P
    own_queue, other_queue, margin = dispatch.queues[own], dispatch.queues[other], dispatch.margin[other]
    stats.native_id, stats.pinned = threading.get_native_id(), _pin(stats.cpus)
    pool = None
    try:
        if context is not None:
            pool = ProcessPoolExecutor(1, mp_context=context, initializer=_pin, initargs=(stats.cpus,))
            stats.native_id, stats.pinned = pool.submit(_pinned_process_id, stats.cpus).result()
    except BaseException as exc:  # noqa: BLE001 - reported by the constructor, which then shuts down
        dispatch.startup_errors.append(exc)
    ready.wait()
    wake = threading.Lock()
    wake.acquire()  # held = asleep; whoever pops us from `idle` releases it once
    woken = True  # counted in `waking` from the start
    try:
        while True:
            with dispatch.lock:
                if woken:
                    dispatch.waking[own] -= 1
                    woken = False
                stolen = False
                if own_queue:
                    item = own_queue.popleft()
                elif other_queue and len(other_queue) > len(dispatch.idle[other]) + dispatch.waking[other] + margin:
                    item, stolen = other_queue.popleft(), True
                elif dispatch.closed:
                    return
                else:
                    dispatch.idle[own].append(wake)
                    item = None
            if item is None:
                wake.acquire()
                woken = True
                continue
            _run(item, stats, stolen, pool)
            item = None  # drop references to the task's arguments and result
    finally:
        if pool is not None:
            pool.shutdown(wait=True)


def _run(item, stats: WorkerStats, stolen: bool, pool) -> None:
    future, fn, args, kwargs = item
    if not future.set_running_or_notify_cancel():
        return
    start = time.perf_counter()
    try:
        result = fn(*args, **kwargs) if pool is None else pool.submit(fn, *args, **kwargs).result()
    except BaseException as exc:  # noqa: BLE001 - as ThreadPoolExecutor: every failure reaches the future
        future.set_exception(exc)
    else:
        future.set_result(result)
    stats.busy_seconds += time.perf_counter() - start
    stats.tasks += 1
    stats.stolen += stolen
