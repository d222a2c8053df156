"""CoreTopology: sysfs parsing against fixture trees, allowed-CPU intersection, teaching specs."""

import os
import threading
import warnings
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rivernav.errors import RivernavError
from rivernav.scheduler import CoreTopology, TopologyWarning, format_cpulist, kernel_affinity, parse_cpulist
from rivernav.scheduler.topology import DEFAULT_HYBRID_SPEED_RATIO

SYSFS = Path(__file__).parent / "fixtures" / "sysfs"


def detect(tree, allowed):
    return CoreTopology.detect(SYSFS / tree, allowed=allowed, platform="linux")


def test_intel_hybrid_reads_core_and_atom_lists_and_clock_ratio():
    topo = detect("intel_hybrid", range(28))
    assert topo.source == "intel-hybrid"
    assert topo.p_cpus == frozenset(range(16)) and topo.e_cpus == frozenset(range(16, 28))
    assert (topo.n_p, topo.n_e) == (16, 12)
    assert topo.speed_ratio == pytest.approx(5.5 / 3.9)


def test_intel_hybrid_honours_allowed_cpus():
    topo = detect("intel_hybrid", {0, 1, 16, 17, 40})
    assert topo.p_cpus == {0, 1} and topo.e_cpus == {16, 17}


def test_only_e_cores_allowed_makes_them_the_fast_class():
    topo = detect("intel_hybrid", {20, 21})
    assert topo.p_cpus == {20, 21} and topo.n_e == 0


def test_intel_hybrid_without_cpufreq_uses_default_ratio():
    topo = detect("intel_hybrid_nofreq", range(6))
    assert topo.p_cpus == {0, 1} and topo.e_cpus == {2, 3, 4, 5}
    assert topo.speed_ratio == DEFAULT_HYBRID_SPEED_RATIO


def test_arm_three_tiers_split_at_capacity_midpoint():
    topo = detect("arm_biglittle", range(8))
    assert topo.source == "cpu_capacity"
    assert topo.p_cpus == {4, 5, 6, 7} and topo.e_cpus == {0, 1, 2, 3}
    assert topo.speed_ratio == pytest.approx((3 * 870 + 1024) / 4 / 325)


def test_homogeneous_is_uniform_all_p():
    topo = detect("homogeneous", range(4))
    assert topo.source == "uniform" and not topo.hybrid
    assert topo.p_cpus == {0, 1, 2, 3} and topo.e_cpus == frozenset() and topo.speed_ratio == 1.0


def test_offline_cpus_are_dropped_and_cpufreq_splits():
    topo = detect("offline", range(8))
    assert topo.source == "cpufreq"
    assert topo.p_cpus == {0, 1, 3} and topo.e_cpus == {4, 6, 7}
    assert topo.speed_ratio == pytest.approx(2400 / 1800)


def test_no_cpu_both_online_and_allowed_is_a_clear_error():
    with pytest.raises(RivernavError, match="online and allowed"):
        detect("offline", {2, 5})


def test_tree_without_class_information_is_uniform():
    assert detect("empty", range(8)).p_cpus == {0, 1, 2, 3}


def test_other_platforms_fall_back_to_equal_cores_with_a_warning():
    with pytest.warns(TopologyWarning, match="all .* cores treated as equal"):
        topo = CoreTopology.detect(platform="darwin")
    assert topo.source == "fallback" and topo.n_p == (os.cpu_count() or 1) and topo.n_e == 0


def test_detect_on_this_machine_stays_within_allowed_cpus():
    topo = CoreTopology.detect()
    assert (topo.p_cpus | topo.e_cpus) <= os.sched_getaffinity(0)
    assert topo.n_workers == len(topo.p_cpus | topo.e_cpus)


@given(st.sets(st.integers(0, 300), max_size=40))
def test_cpulist_round_trips(cpus):
    assert parse_cpulist(format_cpulist(cpus)) == cpus


def test_cpulist_stride_and_errors():
    assert parse_cpulist("0-6:3,10\n") == {0, 3, 6, 10}
    assert parse_cpulist("") == frozenset()
    for bad in ("0-", "a", "5-2", "1,,x"):
        with pytest.raises(RivernavError, match="cannot read"):
            parse_cpulist(bad)


def test_spec_with_enough_cpus_gives_each_worker_its_own():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        topo = CoreTopology.from_spec("2P+4E", allowed=range(8))
    assert topo.p_cpus == {0, 1} and topo.e_cpus == {2, 3, 4, 5} and not topo.shared
    assert (topo.n_p, topo.n_e, topo.source) == (2, 4, "spec")


def test_spec_on_fewer_cpus_shares_them_and_says_so():
    with pytest.warns(TopologyWarning, match="asks for 6 cores"):
        topo = CoreTopology.from_spec("2P+4E", allowed={0, 1})
    assert topo.shared and topo.p_cpus == {0} and topo.e_cpus == {1} and (topo.n_p, topo.n_e) == (2, 4)
    with pytest.warns(TopologyWarning):
        single = CoreTopology.from_spec("8p + 12e", allowed={3})
    assert single.p_cpus == single.e_cpus == {3} and (single.n_p, single.n_e) == (8, 12)


@given(st.integers(0, 12), st.integers(0, 12), st.sets(st.integers(0, 15), min_size=1, max_size=16))
def test_spec_mapping_properties(n_p, n_e, allowed):
    if n_p + n_e == 0:
        return
    spec = "+".join(t for t in (f"{n_p}P" if n_p else "", f"{n_e}E" if n_e else "") if t)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TopologyWarning)
        topo = CoreTopology.from_spec(spec, allowed=allowed)
    assert (topo.n_p, topo.n_e) == (n_p, n_e)
    assert (topo.p_cpus | topo.e_cpus) <= allowed
    assert bool(topo.p_cpus) == (n_p > 0) and bool(topo.e_cpus) == (n_e > 0)
    if len(allowed) >= n_p + n_e:
        assert len(topo.p_cpus) == n_p and len(topo.e_cpus) == n_e and not (topo.p_cpus & topo.e_cpus)
    elif len(allowed) >= 2:
        assert not (topo.p_cpus & topo.e_cpus)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("2P+4X", "cannot read core spec"),
        ("P+E", "cannot read core spec"),
        ("", "cannot read core spec"),
        ("2P+2P", "names the P class twice"),
        ("0P+0E", "has no cores"),
        ("1000P", "at most"),
        (6, "must be a string"),
    ],
)
def test_bad_specs_raise_clear_errors(spec, message):
    with pytest.raises(RivernavError, match=message):
        CoreTopology.from_spec(spec, allowed={0, 1})


def test_topology_validates_itself():
    with pytest.raises(RivernavError, match="at least one worker"):
        CoreTopology(frozenset({0}), frozenset(), 0, 0)
    with pytest.raises(RivernavError, match="E-CPU"):
        CoreTopology(frozenset({0}), frozenset(), 1, 2)
    with pytest.raises(RivernavError, match="speed_ratio"):
        CoreTopology(frozenset({0}), frozenset(), 1, 0, speed_ratio=0.0)


def test_kernel_affinity_reads_proc_status(tmp_path):
    task = tmp_path / "self/task/42"
    task.mkdir(parents=True)
    (task / "status").write_text("Name:\tpython\nCpus_allowed:\t5\nCpus_allowed_list:\t0,2-3\n")
    assert kernel_affinity(42, tmp_path) == {0, 2, 3}
    assert kernel_affinity(7, tmp_path) is None
    assert kernel_affinity(threading.get_native_id()) == os.sched_getaffinity(0)
