"""Where the batch work runs: CPU core classes (P/E), a pinned `concurrent.futures.Executor`, a simulator.

- `CoreTopology`: which CPUs are performance (P) and efficiency (E) cores (`detect()`, `from_spec("2P+4E")`).
- `AffinityExecutor`: workers pinned to their class; `submit(fn, *args, kind="compute"|"light")`.
- `submit(executor, fn, *args, kind=...)`: the same call for any Executor (plain ones ignore `kind`).
- `simulate_schedule(tasks, topology, policy)`: makespan and energy of P/E-aware vs naive placement.
- `parallel_capacity()`: the 1-vs-2-thread ratio of a perfectly parallel loop now (~2: two cores free).
"""

from rivernav.scheduler.capacity import parallel_capacity
from rivernav.scheduler.executor import COMPUTE, KINDS, LIGHT, AffinityExecutor, WorkerStats, steal_margins, submit
from rivernav.scheduler.gantt import plot_gantt
from rivernav.scheduler.simulation import POLICIES, CoreModel, ScheduleResult, Slot, mixed_workload, simulate_schedule
from rivernav.scheduler.topology import (
    DEFAULT_HYBRID_SPEED_RATIO,
    CoreTopology,
    TopologyWarning,
    format_cpulist,
    kernel_affinity,
    parse_cpulist,
)

__all__ = [
    "COMPUTE",
    "DEFAULT_HYBRID_SPEED_RATIO",
    "KINDS",
    "LIGHT",
    "POLICIES",
    "AffinityExecutor",
    "CoreModel",
    "CoreTopology",
    "ScheduleResult",
    "Slot",
    "TopologyWarning",
    "WorkerStats",
    "format_cpulist",
    "kernel_affinity",
    "mixed_workload",
    "parallel_capacity",
    "parse_cpulist",
    "plot_gantt",
    "simulate_schedule",
    "steal_margins",
    "submit",
]
