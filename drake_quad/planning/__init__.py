"""Trajectory optimisation (thesis Section 4.4, results Section 6.5).

Hermite-Simpson direct collocation (Drake's DirectCollocation, or for Plant A
the same NLP with vectorised defects and an exact Jacobian) on Plant A and
on its altitude/roll/pitch/yaw channels; the project's exact-Hessian
interior-point solver (default for Plant A), IPOPT or SNOPT; keep-out
obstacles, re-planning, and tracking diagrams (open and closed loop).
"""

from drake_quad.planning.collocation import (  # noqa: F401
    DEFAULT_SOLVER, TrajectoryOptimizationError, TrajectoryResult, replan,
    solve_trajectory)
from drake_quad.planning.problem import (  # noqa: F401
    BoxObstacle, CylinderObstacle, TrajectoryProblem, Waypoint)
