"""Hermite-Simpson direct collocation with mesh refinement (thesis Section
4.4.5, Eq 4.92-4.96): the entry point :func:`solve_trajectory`.

Each solve is followed by the independent accuracy check of
:mod:`drake_quad.planning.accuracy` (each segment's input integrated
through the plant from its start knot, against the next knot). Segments
whose position or attitude error exceeds the problem's tolerance (default
1 mm, 1 mrad) are split and the problem is re-solved from the previous
optimum, until every segment meets the tolerance or ``max_refinements``
is reached; the result carries its per-segment errors, the number of
segments and refinements either way (``result.accuracy.met``).

Solvers (``solver``):

- ``"casadi_ipopt"`` (default): IPOPT with the exact Hessian through
  CasADi, :mod:`drake_quad.planning.casadi_transcription`;
- ``"drake_ipopt"``, ``"drake_snopt"``: Drake's solvers on
  ``pydrake.planning.DirectCollocation``,
  :mod:`drake_quad.planning.drake_transcription`.

Transcriptions (``transcription``): ``"first_order_hold"`` (default;
Drake's NLP) and ``"thesis"`` (Eq 4.94 midpoint controls, Eq 4.92 Simpson
cost; casadi_ipopt only). A failed solve raises
:class:`TrajectoryOptimizationError`; a result is only returned for a
solution its solver reports as optimal.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.solvers import SnoptSolver
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning import casadi_transcription, drake_transcription
from drake_quad.planning.accuracy import (mesh_from_breaks, refine_mesh,
                                          segment_accuracy)
from drake_quad.planning.constraints import (  # noqa: F401 (re-exported)
    channel_input_bounds, rotor_limit_matrix)
from drake_quad.planning.guess import problem_guess, shifted_guess
from drake_quad.planning.problem import (GUESSES, SOLVERS, TRANSCRIPTIONS,
                                         TrajectoryProblem, Waypoint)
from drake_quad.planning.result import (  # noqa: F401 (re-exported)
    TrajectoryOptimizationError, TrajectoryResult)
from drake_quad.plants.quadrotor import PlantConfig

DEFAULT_SOLVER = "casadi_ipopt"
# Upper bound on the refined mesh (TrajectoryProblem allows 500 segments).
MAX_SEGMENTS = 500


def _quadratic_input(times, U, Uc):
    """The input of the thesis transcription: on each segment the
    quadratic through u_k, u_c (midpoint), u_k+1, as cubic Hermite pieces
    whose end slopes are the quadratic's."""
    pp = None
    for k in range(len(times) - 1):
        h = times[k + 1] - times[k]
        a, c, b = U[:, k], Uc[:, k], U[:, k + 1]
        d0, d1 = (-3 * a + 4 * c - b) / h, (a - 4 * c + 3 * b) / h
        seg = PiecewisePolynomial.CubicHermite(
            [times[k], times[k + 1]], np.column_stack([a, b]),
            np.column_stack([d0, d1]))
        if pp is None:
            pp = seg
        else:
            pp.ConcatenateInTime(seg)
    return pp


def _sample_guess(x_traj, u_traj, times):
    """Knot (and midpoint-input) samples of a guess on the given times,
    the guess's own duration stretched to times[-1]."""
    t0, t1 = x_traj.start_time(), x_traj.end_time()
    tau = t0 + (t1 - t0) * np.asarray(times) / times[-1]
    X = np.column_stack([x_traj.value(t).ravel() for t in tau])
    U = np.column_stack([u_traj.value(t).ravel() for t in tau])
    mid = 0.5 * (tau[:-1] + tau[1:])
    Uc = np.column_stack([u_traj.value(t).ravel() for t in mid])
    return X, U, Uc


def _check_arguments(problem, config, solver, transcription, initial_guess):
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError("solve_trajectory: problem must be a "
                         "TrajectoryProblem")
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r}; allowed values: "
                         f"{list(SOLVERS)}")
    if transcription not in TRANSCRIPTIONS:
        raise ValueError(f"transcription = {transcription!r}; allowed "
                         f"values: {list(TRANSCRIPTIONS)}")
    if transcription == "thesis" and solver != "casadi_ipopt":
        raise ValueError("transcription = 'thesis' (midpoint controls, "
                         "Eq 4.94) needs solver = 'casadi_ipopt'; "
                         "DirectCollocation has first-order-hold inputs")
    if isinstance(initial_guess, str) and initial_guess not in GUESSES:
        raise ValueError(f"initial_guess = {initial_guess!r}; allowed values:"
                         f" {list(GUESSES)} or (x_traj, u_traj)")
    if config.model != "A" or config.ground_contact:
        raise ValueError("config must be Plant A without ground contact "
                         "(PlantConfig(model='A', ground_contact=False))")
    if solver == "drake_snopt" and not SnoptSolver().available():
        raise ValueError("solver = 'drake_snopt' but this pydrake has no "
                         "SNOPT; allowed values here: 'casadi_ipopt', "
                         "'drake_ipopt'")


def solve_trajectory(problem: TrajectoryProblem, *,
                     config: PlantConfig | None = None,
                     solver: str = DEFAULT_SOLVER,
                     transcription: str = "first_order_hold",
                     initial_guess="flat",
                     solver_options: dict | None = None,
                     refine: bool = True) -> TrajectoryResult:
    """Solve ``problem`` by Hermite-Simpson collocation with mesh refinement.

    Args:
      config: the plant (default Plant A without ground contact).
      solver: "casadi_ipopt" (default), "drake_ipopt" or "drake_snopt".
      transcription: "first_order_hold" (default) or "thesis".
      initial_guess: "flat" (closed-form flat-output manoeuvre, default),
        "straight_line", or a (state, input) PiecewisePolynomial pair, e.g.
        a previous solution (:func:`replan`) or a closed-loop simulation.
      solver_options: IPOPT (without the "ipopt." prefix) or SNOPT options.
      refine: False solves once on the first mesh (the accuracy is still
        measured and reported).
    Raises:
      ValueError: bad arguments, before any work.
      TrajectoryOptimizationError: the solver did not succeed.
    """
    config = (PlantConfig(model="A", ground_contact=False)
              if config is None else config)
    _check_arguments(problem, config, solver, transcription, initial_guess)
    t_start = time.perf_counter()
    x_traj, u_traj = problem_guess(problem, config, initial_guess)
    T0 = x_traj.end_time() - x_traj.start_time()
    # The first mesh: the guess's own breaks if it has one per knot (a
    # previous solution, the flat legs through waypoints), else uniform.
    mesh = mesh_from_breaks(x_traj.get_segment_times(), problem.num_segments)
    history, solve_time, build_time = [], 0.0, 0.0
    while True:
        times = T0 * np.concatenate([[0.0], np.cumsum(mesh)])
        Xg, Ug, Ucg = _sample_guess(x_traj, u_traj, times)
        if solver == "casadi_ipopt":
            r = casadi_transcription.solve_on_mesh(
                problem, config, mesh, T0, Xg, Ug, Ucg,
                transcription=transcription, solver_options=solver_options,
                warm=bool(history))
        else:
            r = drake_transcription.solve_on_mesh(
                problem, config, mesh, T0, Xg, Ug, solver=solver,
                solver_options=solver_options)
        solve_time += r["solve_time"]
        build_time += r["build_time"]
        t = r["T"] * np.concatenate([[0.0], np.cumsum(mesh)])
        xs = PiecewisePolynomial.CubicHermite(t, r["X"], r["F"])
        us = (_quadratic_input(t, r["U"], r["Uc"])
              if transcription == "thesis"
              else PiecewisePolynomial.FirstOrderHold(t, r["U"]))
        acc = segment_accuracy(problem, config, t, r["X"], us)
        ratio = acc.ratio
        history.append({"segments": problem.num_segments,
                        "max_error_ratio": float(ratio.max()),
                        "iterations": r["iterations"],
                        "solve_time_s": r["solve_time"]})
        if acc.met or not refine or len(history) > problem.max_refinements:
            break
        new_mesh, index = refine_mesh(mesh, ratio, MAX_SEGMENTS)
        if new_mesh is None:
            break
        problem = dataclasses.replace(
            problem, num_segments=len(new_mesh),
            waypoints=tuple(dataclasses.replace(w, knot=int(index[w.knot]))
                            for w in problem.waypoints))
        mesh, x_traj, u_traj, T0 = new_mesh, xs, us, r["T"]
    description = (casadi_transcription.solver_description()
                   if solver == "casadi_ipopt"
                   else drake_transcription.solver_description(solver))
    return TrajectoryResult(
        problem=problem, state_trajectory=xs, input_trajectory=us,
        knot_times=t, knot_states=r["X"], knot_inputs=r["U"],
        solver=solver, solver_description=description, status=r["status"],
        transcription=transcription, iterations=r["iterations"],
        cost=r["cost"], final_time=float(t[-1]), solve_time=solve_time,
        build_time=build_time, refinements=len(history) - 1, accuracy=acc,
        history=tuple(history),
        timing={"total_s": time.perf_counter() - t_start})


def replan(previous: TrajectoryResult, *, t_now: float, current_state,
           config: PlantConfig | None = None, solver: str = DEFAULT_SOLVER,
           num_segments: int | None = None, **kwargs) -> TrajectoryResult:
    """Re-plan from ``current_state`` at time ``t_now`` of ``previous``,
    warm-started from ``previous`` shifted by ``t_now`` (remaining time).
    Waypoints already passed are dropped; later ones keep their position
    at the knot nearest their time on the new horizon."""
    xt, ut = shifted_guess(previous.state_trajectory,
                           previous.input_trajectory, t_now)
    p = previous.problem
    remaining = previous.final_time - t_now
    S = num_segments or max(10, min(p.num_segments, MAX_SEGMENTS))
    changes = {"num_segments": S}
    if p.duration is not None:
        changes["duration"] = remaining
    else:
        lo, hi = p.duration_bounds
        changes["duration_bounds"] = (min(lo, 0.5 * remaining),
                                      max(hi - t_now, 1.5 * remaining))
    ahead = []
    for w in p.waypoints:
        tw = previous.knot_times[w.knot] - t_now
        k = int(round(S * tw / remaining))
        if 0 < k < S:
            ahead.append(Waypoint(knot=k, position=w.position,
                                  at_rest=w.at_rest))
    changes["waypoints"] = tuple(ahead)
    problem = p.with_start(current_state, **changes)
    return solve_trajectory(problem, config=config, solver=solver,
                            initial_guess=(xt, ut), **kwargs)
