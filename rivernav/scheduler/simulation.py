"""A small deterministic model of placing tasks on P- and E-cores, for laptops without a hybrid CPU.

`simulate_schedule(tasks, topology, policy)` runs every task (work, kind), all queued at time 0, on the
topology's `n_p` P-cores and `n_e` E-cores (cores 0..n_p-1 are P, the rest E) and returns the makespan,
the energy and each core's timeline. Policies:

- "p_e_aware": what `AffinityExecutor` does. Compute work queues for P-cores, light work for E-cores;
  a free core takes its own queue's oldest task, else the other queue's when that class has no free core.
- "greedy": one FIFO queue, the earliest-free core takes the next task (a plain thread pool).
- "round_robin": task i goes to core i mod n, blind to kinds and to who is busy (naive static placement).

Work is measured in seconds on an E-core. A P-core runs compute work `topology.speed_ratio` times
faster and light work `CoreModel.light_speedup` times faster. Energy is busy power x busy time plus
idle power x idle time, per core, over the makespan.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from rivernav.errors import RivernavError
from rivernav.scheduler.executor import COMPUTE, KINDS, LIGHT, steal_margins
from rivernav.scheduler.topology import CoreTopology, E, P

POLICIES = ("p_e_aware", "greedy", "round_robin")


@dataclass(frozen=True)
class CoreModel:
    """Power draw per core class and how much a P-core speeds up light work."""

    # Our choice: a Raptor Cove P-core at high turbo draws roughly 10-15 W (the i7-14700HX's 55 W base
    # power over 8 busy P-cores is ~7 W each at base clock, more at turbo); 12 W sits in that range.
    p_busy_watts: float = 12.0
    # Our choice: a Gracemont E-core draws about a quarter of a P-core at its own top clock (~3 W).
    e_busy_watts: float = 3.0
    # Our choice: shallow C-state residency of an idle core, a few hundred milliwatts.
    p_idle_watts: float = 0.5
    e_idle_watts: float = 0.2
    # Our choice: light work (I/O, monitoring) waits on devices and memory, so a P-core is barely faster.
    light_speedup: float = 1.0

    def __post_init__(self):
        for name in ("p_busy_watts", "e_busy_watts", "p_idle_watts", "e_idle_watts"):
            if not (0 <= getattr(self, name) < np.inf):
                raise RivernavError(f"{name} must be a finite power >= 0 watts, got {getattr(self, name)}")
        if not (0 < self.light_speedup < np.inf):
            raise RivernavError(f"light_speedup must be a positive finite factor, got {self.light_speedup}")


@dataclass(frozen=True)
class Slot:
    """One task's run on one core."""

    core: int
    core_class: str
    task: int
    kind: str
    start: float
    end: float
    off_class: bool  # ran on the class its kind does not prefer (stolen, under p_e_aware)


@dataclass
class ScheduleResult:
    policy: str
    makespan: float  # seconds until the last task ends
    energy: float  # joules over the makespan, busy and idle
    core_classes: tuple[str, ...]  # class of each simulated core
    timeline: list[Slot] = field(default_factory=list)
    busy: np.ndarray = field(default_factory=lambda: np.zeros(0))  # seconds busy per core

    @property
    def utilisation(self) -> np.ndarray:
        """Busy fraction of the makespan per core."""
        return self.busy / self.makespan if self.makespan > 0 else np.zeros_like(self.busy)

    def to_frame(self):
        """The timeline as a pandas DataFrame (one row per task)."""
        import pandas as pd

        return pd.DataFrame([vars(s) for s in self.timeline])


def simulate_schedule(tasks, topology: CoreTopology, policy: str = "p_e_aware", model: CoreModel | None = None):
    """Place `tasks`, a sequence of (work in E-core seconds, "compute"|"light"), by `policy`."""
    model = CoreModel() if model is None else model
    work, kinds = _validate(tasks, policy)
    classes = (P,) * topology.n_p + (E,) * topology.n_e
    is_p = np.array([cls == P for cls in classes], dtype=bool)
    compute_speed = np.where(is_p, topology.speed_ratio, 1.0)
    light_speed = np.where(is_p, model.light_speedup, 1.0)
    is_compute = np.array([k == COMPUTE for k in kinds], dtype=bool)[:, None]
    durations = np.asarray(work, dtype=float)[:, None] / np.where(is_compute, compute_speed, light_speed)
    placement = {"greedy": _greedy, "round_robin": _round_robin}.get(policy)
    if policy == "p_e_aware":
        margin = steal_margins(topology, model.light_speedup)
        order = _p_e_aware(durations, kinds, classes, margin)  # list of (task, core, start)
    else:
        order = placement(durations, kinds, classes)
    timeline = [
        Slot(c, classes[c], i, kinds[i], s, s + durations[i, c], (classes[c] == P) != (kinds[i] == COMPUTE))
        for i, c, s in order
    ]
    timeline.sort(key=lambda slot: (slot.core, slot.start))
    busy = np.zeros(len(classes))
    np.add.at(busy, [s.core for s in timeline], [s.end - s.start for s in timeline])
    makespan = max((s.end for s in timeline), default=0.0)
    busy_w = np.where(is_p, model.p_busy_watts, model.e_busy_watts)
    idle_w = np.where(is_p, model.p_idle_watts, model.e_idle_watts)
    energy = float(np.sum(busy_w * busy + idle_w * (makespan - busy)))
    return ScheduleResult(policy, float(makespan), energy, classes, timeline, busy)


def mixed_workload(rng: np.random.Generator, n_compute: int = 24, n_light: int = 36, light_share: float = 0.2):
    """A shuffled batch like one MEO-BIT* batch: compute tasks of ~1 E-second, light ones `light_share` of that.

    Durations are log-normal (sigma 0.3, our choice: task sizes vary but stay the same order of magnitude).
    """
    if n_compute < 0 or n_light < 0:
        raise RivernavError(f"task counts must be >= 0, got {n_compute} compute and {n_light} light")
    work = np.concatenate([rng.lognormal(0.0, 0.3, n_compute), light_share * rng.lognormal(0.0, 0.3, n_light)])
    kinds = [COMPUTE] * n_compute + [LIGHT] * n_light
    order = rng.permutation(len(kinds))
    return [(float(work[i]), kinds[i]) for i in order]


def _validate(tasks, policy):
    if policy not in POLICIES:
        raise RivernavError(f"policy must be one of {POLICIES}, got {policy!r}")
    work, kinds = [], []
    for i, task in enumerate(tasks):
        try:
            amount, kind = task
        except (TypeError, ValueError) as exc:
            raise RivernavError(f"task {i} must be a (work, kind) pair, got {task!r}") from exc
        if kind not in KINDS:
            raise RivernavError(f"task {i} has kind {kind!r}; use one of {KINDS}")
        if not (0 <= float(amount) < np.inf):
            raise RivernavError(f"task {i} has work {amount!r}; use a finite number of E-core seconds >= 0")
        work.append(float(amount))
        kinds.append(kind)
    return work, kinds


def _round_robin(durations, kinds, classes):
    free = np.zeros(len(classes))
    order = []
    for i in range(len(kinds)):
        core = i % len(classes)
        order.append((i, core, free[core]))
        free[core] += durations[i, core]
    return order


def _greedy(durations, kinds, classes):
    free = np.zeros(len(classes))
    order = []
    for i in range(len(kinds)):
        core = int(np.argmin(free))  # earliest free, lowest index on ties
        order.append((i, core, free[core]))
        free[core] += durations[i, core]
    return order


def _p_e_aware(durations, kinds, classes, margin):
    """Event loop over the times cores come free: own queue first, then steal (the executor's rule)."""
    has = {P: P in classes, E: E in classes}
    home = {COMPUTE: P if has[P] else E, LIGHT: E if has[E] else P}
    queues = {P: deque(), E: deque()}
    for i, kind in enumerate(kinds):
        queues[home[kind]].append(i)
    free = np.zeros(len(classes))
    order = []
    while queues[P] or queues[E]:
        now = free.min()
        ready = np.flatnonzero(free <= now)
        started = set()
        for core in ready:  # own class's queue first
            if queues[classes[core]]:
                _start(queues[classes[core]], core, now, durations, free, order)
                started.add(core)
        for core in (c for c in ready if c not in started):
            other = E if classes[core] == P else P
            idle = sum(free[c] <= now and c not in started for c in range(len(classes)) if classes[c] == other)
            if len(queues[other]) > idle + margin[other]:
                _start(queues[other], core, now, durations, free, order)
            else:  # nothing for it now: look again when the next core comes free
                later = free[free > now]
                free[core] = later.min() if later.size else np.inf
    return order


def _start(queue, core, now, durations, free, order) -> None:
    task = queue.popleft()
    order.append((task, core, now))
    free[core] = now + durations[task, core]
