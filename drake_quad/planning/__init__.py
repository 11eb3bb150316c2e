"""Trajectory optimisation (thesis Section 4.4, results Section 6.5).

Hermite-Simpson direct collocation on Plant A and on its altitude/roll/
pitch/yaw channels, with a per-segment accuracy check against the plant
and mesh refinement to a tolerance; IPOPT with the exact Hessian through
CasADi (default) or Drake's IPOPT/SNOPT on DirectCollocation; the
first-order-hold or the thesis's midpoint-control transcription; keep-out
obstacles, re-planning, and tracking diagrams (open and closed loop).
"""

from drake_quad.planning.collocation import (  # noqa: F401
    DEFAULT_SOLVER, replan, solve_trajectory)
from drake_quad.planning.problem import (  # noqa: F401
    BoxObstacle, CylinderObstacle, TrajectoryProblem, Waypoint)
from drake_quad.planning.result import (  # noqa: F401
    SegmentAccuracy, TrajectoryOptimizationError, TrajectoryResult)
