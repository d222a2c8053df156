"""Whether a plan's wall-clock cap bound: a navigator's planner wrapped to count the plans its budget's
seconds stopped before their batches were done. Such a plan, and so its episode, depends on the machine's
load; sweeps and the COLREG evaluation record it beside every episode."""

from __future__ import annotations


class CapWatch:
    """A planner whose `plan` tells `navigator.caps_bound` when the wall-clock cap of its budget bound."""

    def __init__(self, planner, navigator):
        self.planner, self.navigator = planner, navigator

    def plan(self, problem, budget):
        result = self.planner.plan(problem, budget)
        self.navigator.caps_bound += result.extra.get("stopped") == "seconds"
        return result


def watch_caps(navigator):
    """`navigator`, its planner wrapped so `navigator.caps_bound` counts the plans a wall-clock cap
    (`plan_cap_s`, `replan_cap_s`) stopped before their batches were done: such a plan, and so its
    episode, depends on the machine's load."""
    make = navigator.planner
    navigator.caps_bound = 0
    navigator.planner = lambda seed=0: CapWatch(make(seed), navigator)
    return navigator
