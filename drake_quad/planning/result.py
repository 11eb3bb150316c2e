"""What a trajectory optimisation returns (or raises).

:class:`TrajectoryResult` carries the optimum, the solver that produced it
in plain words, and its accuracy: the per-segment error of integrating the
reconstructed input through Plant A from each knot to the next
(:mod:`drake_quad.planning.accuracy`), against the problem's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning.problem import TrajectoryProblem


class TrajectoryOptimizationError(RuntimeError):
    """The solver did not report an optimal solution."""

    def __init__(self, message, *, solver, status, infeasible):
        super().__init__(message)
        self.solver = solver
        self.status = status
        self.infeasible = list(infeasible)


@dataclass(frozen=True, kw_only=True)
class SegmentAccuracy:
    """Per-segment error of the optimum against an independent integration.

    For each segment k the reconstructed input is integrated through the
    plant (Drake Simulator, QuadrotorPlant with its own Eq 3.8 Omega_r, or
    the channel plant) from knot k to t_{k+1} and compared with knot k+1.
    Rows the model does not have (e.g. attitude on the altitude channel)
    are zero.
    """
    segment_times: np.ndarray       # [s] (S + 1,) knot times
    position_error: np.ndarray      # [m] (S,) |p(t_k+1) - p_k+1|
    attitude_error: np.ndarray      # [rad] (S,) max |angle error|
    position_tolerance: float       # [m]
    attitude_tolerance: float       # [rad]

    @property
    def ratio(self) -> np.ndarray:
        """(S,) max(position/tol, attitude/tol); <= 1 meets the tolerance."""
        return np.maximum(self.position_error / self.position_tolerance,
                          self.attitude_error / self.attitude_tolerance)

    @property
    def met(self) -> bool:
        return bool(np.all(self.ratio <= 1.0))

    def to_dict(self) -> dict:
        return {
            "method": "each segment's input integrated through the plant "
                      "from its start knot (Drake Simulator, RK5, accuracy "
                      "1e-8), compared with the next knot",
            "position_error_m": self.position_error.tolist(),
            "attitude_error_rad": self.attitude_error.tolist(),
            "max_position_error_m": float(np.max(self.position_error)),
            "max_attitude_error_rad": float(np.max(self.attitude_error)),
            "position_tolerance_m": self.position_tolerance,
            "attitude_tolerance_rad": self.attitude_tolerance,
            "tolerance_met": self.met,
        }


@dataclass(frozen=True, kw_only=True)
class TrajectoryResult:
    """An optimal trajectory, how it was found and how accurate it is."""
    # The problem as finally solved (num_segments and waypoint knots are
    # those of the refined mesh).
    problem: TrajectoryProblem
    # Cubic Hermite state trajectory; input: first-order hold, or the
    # quadratic through u_k, u_c, u_k+1 of the "thesis" transcription.
    state_trajectory: PiecewisePolynomial
    input_trajectory: PiecewisePolynomial
    knot_times: np.ndarray      # [s] (N,)
    knot_states: np.ndarray     # (n, N)
    knot_inputs: np.ndarray     # (m, N)
    # "casadi_ipopt", "drake_ipopt" or "drake_snopt".
    solver: str
    # In plain words, e.g. "IPOPT 3.14.19 through CasADi 3.8.2, exact
    # Hessian" or "Drake IpoptSolver on DirectCollocation".
    solver_description: str
    # The producing solver's own status (IPOPT's return status for
    # CasADi; Drake's SolutionResult and the solver's status for Drake).
    status: str
    transcription: str          # "first_order_hold" or "thesis"
    iterations: int | None      # solver iterations of the last solve
    cost: float                 # the transcription's quadrature of (u'u + 1)
    final_time: float           # [s]
    solve_time: float           # [s] wall time of all solves
    build_time: float           # [s] wall time to build the programs + guess
    refinements: int = 0        # mesh refinements after the first solve
    accuracy: SegmentAccuracy | None = None
    # Per solve: segments, max error ratio, solve time [s].
    history: tuple = ()
    timing: dict = field(default_factory=dict)

    @property
    def num_segments(self) -> int:
        return len(self.knot_times) - 1

    def to_dict(self) -> dict:
        return {
            "model": self.problem.model,
            "knot_times": self.knot_times.tolist(),
            "states": self.knot_states.T.tolist(),
            "inputs": self.knot_inputs.T.tolist(),
            "cost": self.cost, "solver": self.solver,
            "solver_description": self.solver_description,
            "status": self.status, "transcription": self.transcription,
            "iterations": self.iterations, "final_time": self.final_time,
            "solve_time": self.solve_time, "build_time": self.build_time,
            "num_segments": self.num_segments,
            "refinements": self.refinements,
            "refinement_history": [dict(h) for h in self.history],
            "accuracy": (None if self.accuracy is None
                         else self.accuracy.to_dict()),
        }
