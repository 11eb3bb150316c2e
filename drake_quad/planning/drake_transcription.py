"""The first-order-hold Hermite-Simpson NLP on Drake's
:class:`pydrake.planning.DirectCollocation`, solved by Drake's IPOPT
(limited-memory Hessian) or SNOPT.

DirectCollocation *is* the compressed Hermite-Simpson method of Eq 4.93:
cubic state between knots, first-order-hold input, the collocation
constraint at each segment midpoint, running cost by the trapezoidal rule.
A non-uniform mesh (segment fractions s, sum 1) is imposed by the linear
constraints h_k s_0 = h_0 s_k on the time steps. The constraints are the
arrays of :mod:`drake_quad.planning.constraints`, shared with the CasADi
transcription.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.math import ge, le
from pydrake.planning import DirectCollocation
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning.constraints import (body_tilt_bound, input_rows,
                                             keep_out_rows, state_bounds)
from drake_quad.planning.dynamics import ChannelPlant, MakeSymbolicPlantA
from drake_quad.planning.result import TrajectoryOptimizationError

# IPOPT's linear solver in Drake is SPRAL; its default matching-based
# ordering and scaling redo the symbolic analysis at every factorisation
# (measured on the 51-knot problem: 0.93 s of a 5 s solve) and METIS
# ordering without scaling halves the solve time at the same optimum.
IPOPT_OPTIONS = {"tol": 1e-8, "max_iter": 3000, "print_level": 0,
                 "spral_order": "metis", "spral_scaling": "none",
                 "spral_pivot_method": "threshold", "spral_use_gpu": "no"}
SNOPT_OPTIONS = {"Major iterations limit": 3000}


def solver_description(solver: str) -> str:
    return {"drake_ipopt": "Drake IpoptSolver (limited-memory Hessian) on "
                           "pydrake.planning.DirectCollocation",
            "drake_snopt": "Drake SnoptSolver on "
                           "pydrake.planning.DirectCollocation"}[solver]


def _solver_and_options(solver, solver_options):
    options = SolverOptions()
    s = IpoptSolver() if solver == "drake_ipopt" else SnoptSolver()
    defaults = IPOPT_OPTIONS if solver == "drake_ipopt" else SNOPT_OPTIONS
    for k, v in {**defaults, **(solver_options or {})}.items():
        options.SetOption(s.solver_id(), k, v)
    return s, options


def solve_on_mesh(problem, config, mesh, T0, Xg, Ug, *, solver: str,
                  solver_options=None) -> dict:
    """Solve ``problem`` on the segment fractions ``mesh`` from the knot
    guess (T0, Xg (n, N), Ug (m, N)); the same dict as
    :func:`drake_quad.planning.casadi_transcription.solve_on_mesh`."""
    t_build = time.perf_counter()
    mesh = np.asarray(mesh, float)
    N = problem.num_knots
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    system = (MakeSymbolicPlantA(config, drag=problem.drag)
              if problem.model == "plant_a"
              else ChannelPlant(problem.model, config))
    dc = DirectCollocation(system, system.CreateDefaultContext(), N,
                           lo * mesh.min(), hi * mesh.max())
    prog = dc.prog()
    h0 = dc.time_step(0)
    for k in range(1, N - 1):
        prog.AddLinearEqualityConstraint(
            dc.time_step(k)[0] * mesh[0] - h0[0] * mesh[k], 0.0)
    prog.AddBoundingBoxConstraint(lo * mesh[0], hi * mesh[0], h0)
    xlo, xhi = state_bounds(problem, Xg)
    for k in range(N):
        prog.AddBoundingBoxConstraint(xlo[:, k], xhi[:, k], dc.state(k)) \
            .evaluator().set_description(f"state bounds (knot {k})")
    A, alo, ahi, label = input_rows(problem, config)
    u = dc.input()
    Au = np.array([sum(A[i, j] * u[j] for j in range(len(u)) if A[i, j])
                   for i in range(A.shape[0])])
    for b in dc.AddConstraintToAllKnotPoints(ge(Au, alo)) + \
            dc.AddConstraintToAllKnotPoints(le(Au, ahi)):
        b.evaluator().set_description(label)
    c_tilt = body_tilt_bound(problem)
    if c_tilt is not None:
        from pydrake.symbolic import cos
        x = dc.state()
        for b in dc.AddConstraintToAllKnotPoints(
                [cos(x[0]) * cos(x[2]) >= c_tilt]):
            b.evaluator().set_description("body-axis tilt")
    for k, a, rhs, lab in keep_out_rows(problem, Xg):
        prog.AddLinearConstraint(a @ dc.state(k) >= rhs) \
            .evaluator().set_description(lab)
    dc.AddRunningCost(sum(ui * ui for ui in u) + 1.0)  # Eq 4.96
    times = T0 * np.concatenate([[0.0], np.cumsum(mesh)])
    dc.SetInitialTrajectory(PiecewisePolynomial.FirstOrderHold(times, Ug),
                            PiecewisePolynomial.FirstOrderHold(times, Xg))
    prog.SetInitialGuess(h0, [min(max(T0, lo), hi) * mesh[0]])
    s, options = _solver_and_options(solver, solver_options)
    build_time = time.perf_counter() - t_build
    t0 = time.perf_counter()
    result = s.Solve(prog, None, options)
    solve_time = time.perf_counter() - t0
    status = result.get_solution_result().name
    details = result.get_solver_details()
    status += (f" ({details.ConvertStatusToString()})"
               if solver == "drake_ipopt" else f" (SNOPT info {details.info})")
    if not result.is_success():
        names = result.GetInfeasibleConstraintNames(prog, tol=1e-5)
        raise TrajectoryOptimizationError(
            f"trajectory optimisation failed: {solver} returned {status}; "
            f"violated constraints: {names[:20] if names else 'none reported'}"
            f"{' ...' if len(names) > 20 else ''}",
            solver=solver, status=status, infeasible=names)
    X, U = dc.GetStateSamples(result), dc.GetInputSamples(result)
    t = np.asarray(dc.GetSampleTimes(result))
    F = np.column_stack([dc.ReconstructStateTrajectory(result).derivative(1)
                         .value(tk).ravel() for tk in t])
    return {"T": float(t[-1]), "X": X, "U": U,
            "Uc": 0.5 * (U[:, :-1] + U[:, 1:]), "F": F,
            "cost": float(result.get_optimal_cost()), "status": status,
            "iterations": None, "build_time": build_time,
            "solve_time": solve_time}
