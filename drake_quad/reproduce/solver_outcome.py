"""One typed outcome for the trajectory solvers' own statuses.

Drake reports a ``SolutionResult`` enum member; IPOPT through CasADi reports
its ``ApplicationReturnStatus`` by name (``stats()["return_status"]``).
Both map, member by member, onto :class:`SolverOutcome`; a status outside
these tables raises instead of being guessed. The planning result keeps the
status as the solver gave it (``TrajectoryResult.status``: the
SolutionResult member's name first for Drake's solvers, IPOPT's name for
CasADi), and :func:`outcome_of` reads it by exact name, never by a
substring.
"""

from __future__ import annotations

import enum

from pydrake.solvers import SolutionResult


class SolverOutcome(enum.Enum):
    SOLVED = "solved"                  # optimal to the solver's tolerance
    ACCEPTABLE = "acceptable"          # optimal to a looser tolerance
    INFEASIBLE = "infeasible"
    LIMIT = "limit"                    # iteration or time limit
    FAILED = "failed"                  # any other error


DRAKE_OUTCOMES = {
    SolutionResult.kSolutionFound: SolverOutcome.SOLVED,
    SolutionResult.kInvalidInput: SolverOutcome.FAILED,
    SolutionResult.kInfeasibleConstraints: SolverOutcome.INFEASIBLE,
    SolutionResult.kUnbounded: SolverOutcome.FAILED,
    SolutionResult.kSolverSpecificError: SolverOutcome.FAILED,
    SolutionResult.kInfeasibleOrUnbounded: SolverOutcome.INFEASIBLE,
    SolutionResult.kIterationLimit: SolverOutcome.LIMIT,
    SolutionResult.kDualInfeasible: SolverOutcome.INFEASIBLE,
    SolutionResult.kSolutionResultNotSet: SolverOutcome.FAILED,
}

# IPOPT's ApplicationReturnStatus names as CasADi reports them.
IPOPT_OUTCOMES = {
    "Solve_Succeeded": SolverOutcome.SOLVED,
    "Solved_To_Acceptable_Level": SolverOutcome.ACCEPTABLE,
    "Feasible_Point_Found": SolverOutcome.ACCEPTABLE,
    "Infeasible_Problem_Detected": SolverOutcome.INFEASIBLE,
    "Search_Direction_Becomes_Too_Small": SolverOutcome.FAILED,
    "Diverging_Iterates": SolverOutcome.FAILED,
    "User_Requested_Stop": SolverOutcome.FAILED,
    "Maximum_Iterations_Exceeded": SolverOutcome.LIMIT,
    "Maximum_CpuTime_Exceeded": SolverOutcome.LIMIT,
    "Maximum_WallTime_Exceeded": SolverOutcome.LIMIT,
    "Restoration_Failed": SolverOutcome.FAILED,
    "Error_In_Step_Computation": SolverOutcome.FAILED,
    "Not_Enough_Degrees_Of_Freedom": SolverOutcome.FAILED,
    "Invalid_Problem_Definition": SolverOutcome.FAILED,
    "Invalid_Option": SolverOutcome.FAILED,
    "Invalid_Number_Detected": SolverOutcome.FAILED,
    "Unrecoverable_Exception": SolverOutcome.FAILED,
    "NonIpopt_Exception_Thrown": SolverOutcome.FAILED,
    "Insufficient_Memory": SolverOutcome.FAILED,
    "Internal_Error": SolverOutcome.FAILED,
}

_DRAKE_SOLVERS = ("drake_ipopt", "drake_snopt")


def drake_outcome(result: SolutionResult) -> SolverOutcome:
    if not isinstance(result, SolutionResult):
        raise ValueError(f"drake_outcome: need a SolutionResult, got "
                         f"{result!r}")
    return DRAKE_OUTCOMES[result]


def ipopt_outcome(return_status: str) -> SolverOutcome:
    if return_status not in IPOPT_OUTCOMES:
        raise ValueError(f"IPOPT return status {return_status!r}: not one of "
                         f"{sorted(IPOPT_OUTCOMES)}")
    return IPOPT_OUTCOMES[return_status]


def outcome_of(solver: str, status: str) -> SolverOutcome:
    """The outcome of a planning ``TrajectoryResult`` (its ``solver`` and
    ``status`` fields)."""
    if solver == "casadi_ipopt":
        return ipopt_outcome(status)
    if solver in _DRAKE_SOLVERS:
        name = status.split(" ", 1)[0]
        if name not in SolutionResult.__members__:
            raise ValueError(f"{solver} status {status!r}: does not start "
                             f"with a SolutionResult member")
        return drake_outcome(SolutionResult.__members__[name])
    raise ValueError(f"solver {solver!r}: one of 'casadi_ipopt', "
                     f"{', '.join(repr(s) for s in _DRAKE_SOLVERS)}")
