"""Global planners behind one protocol: `planner.plan(problem, budget) -> PlanResult`."""

from rivernav.planning.astar import AStar
from rivernav.planning.base import Budget, Planner, PlanningProblem, PlanResult, SegmentCost, Status
from rivernav.planning.reference import reference_optimum

__all__ = ["Budget", "PlanResult", "Planner", "PlanningProblem", "SegmentCost", "Status"]
__all__ += ["AStar"]
__all__ += ["reference_optimum"]
