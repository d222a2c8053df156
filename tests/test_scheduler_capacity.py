"""parallel_capacity: the 1-vs-2-thread ratio of a perfectly parallel loop."""

import pytest

from rivernav.errors import RivernavError
from rivernav.scheduler import parallel_capacity


def test_capacity_is_a_ratio_between_a_busy_and_an_idle_pair_of_cores():
    ratio = parallel_capacity(reps=1)
    assert 0.3 < ratio < 2.6  # ~1 when one core is free, ~2 when two are; never far beyond either


@pytest.mark.parametrize("reps", [0, 1.5, True])
def test_bad_repetitions_are_refused(reps):
    with pytest.raises(RivernavError, match="reps must be a whole number"):
        parallel_capacity(reps)
