"""Global planners behind one protocol: `planner.plan(problem, budget) -> PlanResult`."""

from rivernav.planning.astar import AStar
from rivernav.planning.base import Budget, Planner, PlanningProblem, PlanResult, SegmentCost, Status
from rivernav.planning.bitstar import BatchSnapshot, BITStar, BITStarConfig
from rivernav.planning.meo_bitstar import MEOBITStar
from rivernav.planning.reference import reference_optimum
from rivernav.planning.rrtstar import InformedRRTStar, RRTStar, RRTStarConfig
from rivernav.planning.sampling import InformedSampler

__all__ = [
    "BITStar",
    "BITStarConfig",
    "BatchSnapshot",
    "Budget",
    "InformedSampler",
    "MEOBITStar",
    "PlanResult",
    "Planner",
    "PlanningProblem",
    "SegmentCost",
    "Status",
]
__all__ += ["reference_optimum"]
__all__ += ["AStar"]
__all__ += ["InformedRRTStar", "RRTStar", "RRTStarConfig"]
