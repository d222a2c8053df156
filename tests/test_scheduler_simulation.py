"""simulate_schedule: every task once, no overlaps, right durations and energy, the executor's stealing rule."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav.errors import RivernavError
from rivernav.scheduler import CoreTopology
from rivernav.scheduler.executor import steal_margins
from rivernav.scheduler.simulation import POLICIES, CoreModel, mixed_workload, simulate_schedule


def topo(n_p, n_e, ratio=1.6):
    cpus = frozenset({0})
    return CoreTopology(cpus if n_p else frozenset(), cpus if n_e else frozenset(), n_p, n_e, ratio, "spec", True)


tasks_strategy = st.lists(
    st.tuples(st.floats(0.0, 5.0, allow_nan=False), st.sampled_from(["compute", "light"])), max_size=40
)


def expected_duration(work, kind, core_class, ratio, model):
    if core_class == "E":
        return work
    return work / (ratio if kind == "compute" else model.light_speedup)


@settings(max_examples=60, deadline=None)
@given(tasks_strategy, st.integers(0, 3), st.integers(0, 4), st.sampled_from(POLICIES), st.floats(1.0, 3.0))
def test_schedule_invariants(tasks, n_p, n_e, policy, ratio):
    if n_p + n_e == 0:
        return
    model = CoreModel(light_speedup=1.2)
    result = simulate_schedule(tasks, topo(n_p, n_e, ratio), policy, model)
    assert sorted(s.task for s in result.timeline) == list(range(len(tasks)))
    for slot in result.timeline:
        work, kind = tasks[slot.task]
        assert slot.kind == kind and slot.core_class == result.core_classes[slot.core]
        assert slot.end - slot.start == pytest.approx(expected_duration(work, kind, slot.core_class, ratio, model))
    for core in range(n_p + n_e):
        slots = sorted((s for s in result.timeline if s.core == core), key=lambda s: s.start)
        assert all(a.end <= b.start + 1e-12 for a, b in zip(slots, slots[1:], strict=False))
    fastest = [w / max(ratio, model.light_speedup, 1.0) for w, _ in tasks]
    assert result.makespan >= max(fastest, default=0.0) - 1e-9
    assert result.makespan >= sum(fastest) / (n_p + n_e) - 1e-9
    assert result.makespan == pytest.approx(max((s.end for s in result.timeline), default=0.0))
    busy = np.array([sum(s.end - s.start for s in result.timeline if s.core == c) for c in range(n_p + n_e)])
    is_p = np.array([c == "P" for c in result.core_classes])
    energy = np.sum(np.where(is_p, model.p_busy_watts, model.e_busy_watts) * busy) + np.sum(
        np.where(is_p, model.p_idle_watts, model.e_idle_watts) * (result.makespan - busy)
    )
    assert result.energy == pytest.approx(energy)


@settings(max_examples=60, deadline=None)
@given(tasks_strategy, st.integers(1, 3), st.integers(1, 4))
def test_p_e_aware_steals_compute_only_when_every_p_core_is_busy(tasks, n_p, n_e):
    result = simulate_schedule(tasks, topo(n_p, n_e), "p_e_aware")
    for slot in result.timeline:
        if slot.kind == "compute" and slot.core_class == "E" and slot.end > slot.start:
            for p_core in range(n_p):
                assert any(s.core == p_core and s.start <= slot.start < s.end for s in result.timeline)


def test_hand_worked_example():
    # 1P (2x faster) + 1E; two compute tasks of 2 E-seconds and one light task of 1 E-second.
    # P/E-aware: P runs both compute tasks back to back (1 s each), E the light one (1 s), E then idles 1 s.
    tasks = [(2.0, "compute"), (2.0, "compute"), (1.0, "light")]
    result = simulate_schedule(tasks, topo(1, 1, ratio=2.0), "p_e_aware")
    assert result.makespan == pytest.approx(2.0)
    assert result.energy == pytest.approx(12.0 * 2 + 3.0 * 1 + 0.2 * 1)
    # Round-robin puts the second compute task on the E-core (2 s) and the light task on P after the first.
    rr = simulate_schedule(tasks, topo(1, 1, ratio=2.0), "round_robin")
    assert [(s.task, s.core) for s in sorted(rr.timeline, key=lambda s: s.task)] == [(0, 0), (1, 1), (2, 0)]
    assert rr.makespan == pytest.approx(2.0) and rr.energy == pytest.approx(12.0 * 2 + 3.0 * 2)


def test_uniform_cores_p_e_aware_equals_greedy():
    tasks = mixed_workload(np.random.default_rng(3), 10, 15)
    a, b = (simulate_schedule(tasks, topo(3, 0, ratio=1.0), p) for p in ("p_e_aware", "greedy"))
    assert [(s.task, s.core, s.start) for s in a.timeline] == [(s.task, s.core, s.start) for s in b.timeline]


def test_p_e_aware_beats_round_robin_on_a_hybrid_laptop_batch():
    wins = 0
    for seed in range(10):
        tasks = mixed_workload(np.random.default_rng(seed))
        aware, naive = (simulate_schedule(tasks, topo(2, 4), p) for p in ("p_e_aware", "round_robin"))
        wins += aware.makespan < naive.makespan and aware.energy < naive.energy
    assert wins >= 8


def test_deterministic_and_margins():
    tasks = mixed_workload(np.random.default_rng(0))
    assert simulate_schedule(tasks, topo(2, 4)).to_frame().equals(simulate_schedule(tasks, topo(2, 4)).to_frame())
    assert steal_margins(topo(2, 4, ratio=1.5)) == {"P": pytest.approx(1.0), "E": 0.0}


def test_mixed_workload_counts_and_seed():
    tasks = mixed_workload(np.random.default_rng(1), 5, 7)
    assert sorted(k for _, k in tasks) == ["compute"] * 5 + ["light"] * 7
    assert tasks == mixed_workload(np.random.default_rng(1), 5, 7)
    assert tasks != mixed_workload(np.random.default_rng(2), 5, 7)


@pytest.mark.parametrize(
    ("tasks", "policy", "message"),
    [
        ([(1.0, "compute")], "fifo", "policy must be one of"),
        ([(1.0, "gpu")], "greedy", "kind"),
        ([(-1.0, "light")], "greedy", "work"),
        ([(float("inf"), "light")], "greedy", "work"),
        ([1.0], "greedy", "pair"),
    ],
)
def test_bad_input_is_a_clear_error(tasks, policy, message):
    with pytest.raises(RivernavError, match=message):
        simulate_schedule(tasks, topo(1, 1), policy)
    with pytest.raises(RivernavError, match="light_speedup"):
        CoreModel(light_speedup=0)
