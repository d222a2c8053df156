"""Draw a simulated schedule as a Gantt chart: one row per core, one bar per task (draws, never computes)."""

from __future__ import annotations

from rivernav.scheduler.simulation import ScheduleResult

KIND_COLOURS = {"compute": "tab:red", "light": "tab:blue"}


def plot_gantt(result: ScheduleResult, ax=None, title: str | None = None):
    """Bars coloured by task kind; hatched: ran on the class its kind does not prefer (p_e_aware: stolen)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 0.35 * len(result.core_classes) + 1.2))
    for slot in result.timeline:
        ax.broken_barh(
            [(slot.start, slot.end - slot.start)], (slot.core - 0.4, 0.8), facecolors=KIND_COLOURS[slot.kind],
            edgecolor="white", linewidth=0.5, hatch="///" if slot.off_class else None,
        )
    labels = [f"{cls}{sum(c == cls for c in result.core_classes[:i])}" for i, cls in enumerate(result.core_classes)]
    ax.set_yticks(range(len(labels)), labels)
    ax.invert_yaxis()
    ax.set_xlabel("time [s]")
    ax.set_title(title or f"{result.policy}: makespan {result.makespan:.2f} s, energy {result.energy:.1f} J")
    handles = [Patch(color=c, label=k) for k, c in KIND_COLOURS.items()]
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="///", label="on the other class"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    return ax
