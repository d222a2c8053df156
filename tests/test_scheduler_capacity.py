"""parallel_capacity: the 1-vs-2-thread ratio of a perfectly parallel loop.

The ratio of the real loop is two wall-clock times on a machine shared with other jobs, so no bound on it
tells a right ratio from a wrong one; the first test checks instead what the function makes of the real
loop's clock reads. What it computes is checked with jobs whose parallelism is known whatever the load
(they wait rather than compute) and with a scripted clock.
"""

import threading
import time

import pytest

from rivernav.errors import RivernavError
from rivernav.scheduler import parallel_capacity

WAIT_S = 0.1  # our choice: long beside a thread's start-up and wake-up delays (~1 ms), short for a test


def test_the_real_loop_is_timed_serial_over_threaded_from_its_own_clock_reads():
    # The real loop's ratio depends on the load, so no band on it can fail only when the code is wrong. What
    # the code does with it can: the default job runs once per leg timing, and the ratio is exactly the serial
    # leg over the threaded one, read from the clock it is given (here the real clock, recorded).
    reads = []

    def clock():
        reads.append(time.perf_counter())
        return reads[-1]

    ratio = parallel_capacity(reps=1, clock=clock)
    assert len(reads) == 4  # serial start, serial end, threaded start, threaded end
    serial, threaded = reads[1] - reads[0], reads[3] - reads[2]
    assert serial > 0 and threaded > 0
    assert ratio == serial / threaded


def test_the_ratio_is_the_median_of_serial_over_threaded_time():
    # Four clock reads per repetition: serial start, serial end, threaded start, threaded end.
    legs = [(2.0, 2.0), (4.0, 2.0), (30.0, 3.0)]  # ratios 1, 2 and 10: median 2 (mean 4.33, last 10)
    times = iter([t for serial, threaded in legs for t in (0.0, serial, 0.0, threaded)])
    assert parallel_capacity(reps=3, job=lambda: None, clock=lambda: next(times)) == 2.0


def test_two_jobs_that_can_run_side_by_side_give_two():
    ratio = parallel_capacity(reps=3, job=lambda: time.sleep(WAIT_S))
    assert 1.7 < ratio < 2.05  # the threaded leg takes one wait, the serial leg two


def test_two_jobs_that_take_turns_give_one():
    lock = threading.Lock()

    def job():
        with lock:
            time.sleep(WAIT_S)

    assert 0.85 < parallel_capacity(reps=3, job=job) < 1.15  # both legs take two waits


@pytest.mark.parametrize("reps", [0, 1.5, True])
def test_bad_repetitions_are_refused(reps):
    with pytest.raises(RivernavError, match="reps must be a whole number"):
        parallel_capacity(reps)
