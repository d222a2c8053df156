"""AffinityExecutor: pinning seen by the OS, no lost work, concurrent.futures semantics, stealing rule."""

import gc
import os
import threading
import time
import warnings
from concurrent.futures import CancelledError, ThreadPoolExecutor, wait
from concurrent.futures import TimeoutError as FuturesTimeout

import pytest

from rivernav.errors import RivernavError
from rivernav.scheduler import AffinityExecutor, CoreTopology, TopologyWarning, parse_cpulist, submit

TIMEOUT = 20  # seconds; a hang fails the test instead of blocking the suite


def spec(text):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TopologyWarning)
        return CoreTopology.from_spec(text)


def where_am_i(barrier):
    """Hold the worker until every worker holds one, so each task runs on a different worker."""
    barrier.wait(TIMEOUT)
    return threading.current_thread().name, os.sched_getaffinity(0)


def os_view(tid):
    """The kernel's own record of a thread's allowed CPUs."""
    for line in open(f"/proc/self/task/{tid}/status"):
        if line.startswith("Cpus_allowed_list:"):
            return line.split(":", 1)[1].strip()
    raise AssertionError("no Cpus_allowed_list")


def test_each_worker_is_pinned_to_its_class_cpus():
    topo = spec("2P+2E")
    with AffinityExecutor(topo) as ex:
        barrier = threading.Barrier(topo.n_workers)
        futures = [ex.submit(where_am_i, barrier, kind=k) for k in ("compute", "compute", "light", "light")]
        seen = dict(f.result(TIMEOUT) for f in futures)
        assert sorted(seen) == ["rivernav-E0", "rivernav-E1", "rivernav-P0", "rivernav-P1"]
        for name, cpus in seen.items():
            assert cpus == topo.cpus(name[len("rivernav-")])
        for stats in ex.stats():
            assert stats.pinned
            assert parse_cpulist(os_view(stats.native_id)) == stats.cpus


def test_process_mode_pins_worker_processes():
    topo = spec("1P+1E")
    with AffinityExecutor(topo, mode="process") as ex:
        compute = ex.submit(os.sched_getaffinity, 0).result(TIMEOUT)
        light = ex.submit(os.sched_getaffinity, 0, kind="light").result(TIMEOUT)
        pids = {ex.submit(os.getpid, kind=k).result(TIMEOUT) for k in ("compute", "light")}
        failure = ex.submit(int, "not a number")
        with pytest.raises(ValueError, match="invalid literal"):
            failure.result(TIMEOUT)
    assert compute == topo.p_cpus and light == topo.e_cpus
    assert os.getpid() not in pids and len(pids) == 2


def test_ten_thousand_tiny_tasks_complete():
    with AffinityExecutor(spec("2P+2E")) as ex:
        kinds = ["compute", "light", "compute"]
        futures = [ex.submit(pow, i, 2, kind=kinds[i % 3]) for i in range(10_000)]
        done, not_done = wait(futures, timeout=TIMEOUT)
        assert not not_done
        assert [f.result() for f in futures] == [i * i for i in range(10_000)]
        assert sum(s.tasks for s in ex.stats()) == 10_000


def boom():
    raise KeyError("task failed")


def test_exception_reaches_its_future_and_worker_survives():
    with AffinityExecutor(spec("1P+1E")) as ex:
        bad = ex.submit(boom, kind="light")
        with pytest.raises(KeyError, match="task failed"):
            bad.result(TIMEOUT)
        assert isinstance(bad.exception(), KeyError)
        assert ex.submit(sum, [1, 2], kind="light").result(TIMEOUT) == 3


def blocked_executor():
    """One worker, busy on a task that waits for `release`, with five more queued behind it."""
    ex = AffinityExecutor(spec("1P"))
    started, release = threading.Event(), threading.Event()
    first = ex.submit(lambda: (started.set(), release.wait(TIMEOUT))[1])
    assert started.wait(TIMEOUT)
    pending = [ex.submit(abs, -i) for i in range(5)]
    return ex, first, release, pending


def test_shutdown_cancel_futures_cancels_pending_only():
    ex, first, release, pending = blocked_executor()
    ex.shutdown(wait=False, cancel_futures=True)
    assert all(f.cancelled() for f in pending)
    with pytest.raises(CancelledError):
        pending[0].result(TIMEOUT)
    release.set()
    assert first.result(TIMEOUT) is True
    with pytest.raises(RuntimeError, match="after shutdown"):
        ex.submit(abs, 1)
    ex.shutdown(wait=True)


def test_shutdown_without_cancel_runs_pending_work():
    ex, first, release, pending = blocked_executor()
    threading.Timer(0.05, release.set).start()
    ex.shutdown(wait=True)
    assert first.done() and [f.result(0) for f in pending] == [0, 1, 2, 3, 4]
    assert not any(t.is_alive() for t in ex._threads)


def test_context_manager_waits_and_closes():
    with AffinityExecutor(spec("1P+1E")) as ex:
        slow = ex.submit(time.sleep, 0.05, kind="light")
    assert slow.done()
    with pytest.raises(RuntimeError):
        ex.submit(abs, 1)


def test_map_keeps_order_and_honours_timeout():
    with AffinityExecutor(spec("1P+1E")) as ex:
        assert list(ex.map(pow, range(20), range(20), kind="light")) == [i**i for i in range(20)]
        results = ex.map(time.sleep, [0.5], timeout=0.05)
        with pytest.raises(FuturesTimeout):
            next(results)


def test_statistics_count_tasks_and_busy_time():
    with AffinityExecutor(spec("1P+1E")) as ex:
        for _ in range(3):  # one at a time: the P-worker has nothing to steal
            ex.submit(time.sleep, 0.02, kind="light").result(TIMEOUT)
        by_name = {s.name: s for s in ex.stats()}
    e0 = by_name["E0"]
    assert (e0.core_class, e0.tasks, e0.stolen) == ("E", 3, 0)
    assert e0.busy_seconds >= 0.06
    assert by_name["P0"].tasks == 0


def test_e_worker_never_takes_compute_while_a_p_worker_is_idle():
    with AffinityExecutor(spec("1P+1E")) as ex:
        names = {ex.submit(threading.current_thread).result(TIMEOUT).name for _ in range(50)}
    assert names == {"rivernav-P0"}


def test_idle_worker_steals_when_the_owner_class_is_busy():
    with AffinityExecutor(spec("1P+1E")) as ex:
        started, release = threading.Event(), threading.Event()
        ex.submit(lambda: (started.set(), release.wait(TIMEOUT)))
        assert started.wait(TIMEOUT)
        thief = ex.submit(threading.current_thread).result(TIMEOUT).name
        release.set()
        stats = {s.name: s for s in ex.stats()}
    assert thief == "rivernav-E0" and stats["E0"].stolen == 1


def test_classes_without_workers_route_to_the_other_class():
    with AffinityExecutor(spec("1P")) as ex:
        assert ex.submit(threading.current_thread, kind="light").result(TIMEOUT).name == "rivernav-P0"
    assert ex.stats()[0].stolen == 0


def test_submit_helper_passes_kind_only_to_kind_aware_executors():
    def kwargs_seen(**kw):
        return kw

    with ThreadPoolExecutor(1) as pool:
        assert submit(pool, kwargs_seen, kind="light", x=1).result(TIMEOUT) == {"x": 1}
    with AffinityExecutor(spec("1P+1E")) as ex:
        assert submit(ex, threading.current_thread, kind="light").result(TIMEOUT).name == "rivernav-E0"
        with pytest.raises(RivernavError, match="kind must be"):
            ex.submit(abs, 1, kind="heavy")
    with pytest.raises(RivernavError, match="kind must be"):
        submit(pool, abs, 1, kind="gpu")


def test_bad_arguments_are_clear_errors():
    with pytest.raises(RivernavError, match="may not use"):
        AffinityExecutor(CoreTopology(frozenset({10_000}), frozenset(), 1, 0))
    with pytest.raises(RivernavError, match="mode must be"):
        AffinityExecutor(spec("1P"), mode="fiber")


def test_dropped_executor_stops_its_workers():
    ex = AffinityExecutor(spec("1P+1E"))
    threads = list(ex._threads)
    del ex
    gc.collect()
    for thread in threads:
        thread.join(TIMEOUT)
        assert not thread.is_alive()


def test_workloads_give_the_same_answer_everywhere():
    from rivernav.scheduler.workloads import numpy_kernel, python_loop

    with AffinityExecutor(spec("1P+1E"), mode="process") as ex:
        assert ex.submit(python_loop, 1000).result(TIMEOUT) == sum(i * i % 7 for i in range(1000))
        assert ex.submit(numpy_kernel, 1000, 3, kind="light").result(TIMEOUT) == numpy_kernel(1000, 3)


class BrokenContext:
    """A multiprocessing context whose processes cannot start."""

    def __getattr__(self, name):
        raise OSError("no processes here")


def test_worker_process_that_cannot_start_is_a_clear_error():
    with pytest.raises(RivernavError, match="could not start"):
        AffinityExecutor(spec("1P"), mode="process", mp_context=BrokenContext())
