"""Hermite-Simpson direct collocation (thesis Section 4.4.5, Eq 4.92-4.96)
with Drake's :class:`pydrake.planning.DirectCollocation`.

Drake's DirectCollocation *is* the Hermite-Simpson method of Eq 4.93: cubic
state between knots, first-order-hold input, the collocation constraint at
each segment midpoint. Its running cost is the trapezoidal rule on the
knots (the thesis's Eq 4.92 uses Simpson's rule; with a first-order-hold
input both converge to the same integral, the project keeps Drake's so that
every path solves the same NLP). The segments have equal length (the
thesis's 50 equal segments); with a free final time that length is a
decision variable bounded by ``duration_bounds / num_segments``.

Two transcriptions of that same NLP: ``transcription="drake"`` is
DirectCollocation; ``"vectorised"`` (:mod:`drake_quad.planning.vectorised`,
the default for Plant A with IPOPT) writes the defects on a
MathematicalProgram with generated numpy dynamics and an exact analytic
Jacobian, evaluated a few segments per call instead of through AutoDiff of
the system at every segment.

Solvers: ``"auto"`` (default) solves Plant A with ``"newton"``, the
project's exact-Hessian interior-point method on the vectorised NLP
(:mod:`drake_quad.planning.newton`; Drake's IPOPT only has a limited-memory
Hessian), and re-solves with IPOPT if it does not converge; the channels
use IPOPT. ``"ipopt"`` and ``"snopt"`` select Drake's solvers directly.

Entry point: :func:`solve_trajectory`. A failed solve raises
:class:`TrajectoryOptimizationError`; a result is only returned for a
solution the solver reports as optimal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import ge, le
from pydrake.planning import DirectCollocation
from pydrake.solvers import (IpoptSolver, SnoptSolver,
                             SolverOptions)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning import interior_point as ip
from drake_quad.planning.dynamics import (CHANNELS, ChannelPlant,
                                          MakeSymbolicPlantA)
from drake_quad.planning.guess import (flat_output_guess,
                                       straight_line_guess)
from drake_quad.planning.newton import HermiteSimpsonNLP
from drake_quad.planning.problem import (GUESSES, SOLVERS, TrajectoryProblem)
from drake_quad.plants.mixer import mixer_matrix
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant

DEFAULT_SOLVER = "auto"
TRANSCRIPTIONS = ("auto", "drake", "vectorised")


class TrajectoryOptimizationError(RuntimeError):
    """The solver did not report an optimal solution."""

    def __init__(self, message, *, solver, status, infeasible):
        super().__init__(message)
        self.solver = solver
        self.status = status
        self.infeasible = list(infeasible)


@dataclass(frozen=True, kw_only=True)
class TrajectoryResult:
    """An optimal trajectory and how it was found."""
    problem: TrajectoryProblem
    # Cubic Hermite state trajectory and first-order-hold input trajectory.
    state_trajectory: PiecewisePolynomial
    input_trajectory: PiecewisePolynomial
    knot_times: np.ndarray      # [s] (N,)
    knot_states: np.ndarray     # (n, N)
    knot_inputs: np.ndarray     # (m, N)
    solver: str
    status: str
    iterations: int | None      # solver iterations (IPOPT) or None
    cost: float                 # integral of (u'u + 1) dt, trapezoidal
    final_time: float           # [s]
    solve_time: float           # [s] wall time of Solve()
    build_time: float           # [s] wall time to build the program + guess
    # Where the solve time went. Vectorised transcription with IPOPT/SNOPT:
    # "evaluations" (cost/constraint calls), "callbacks" [s] (Python time
    # inside them; the rest of solve_time is the solver, its linear algebra
    # and pydrake's AutoDiff conversions), "cache_hits", "cache_misses".
    # Newton: "evaluations", "evaluate", "hessian", "factorise",
    # "backsolve", "total" [s], "factorisations", "soc" (accepted
    # second-order corrections), "restorations" (restoration phases).
    timing: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "model": self.problem.model,
            "knot_times": self.knot_times.tolist(),
            "states": self.knot_states.T.tolist(),
            "inputs": self.knot_inputs.T.tolist(),
            "cost": self.cost, "solver": self.solver, "status": self.status,
            "iterations": self.iterations, "final_time": self.final_time,
            "solve_time": self.solve_time, "build_time": self.build_time,
        }


def _default_config() -> PlantConfig:
    return PlantConfig(model="A", ground_contact=False)


def rotor_limit_matrix(config: PlantConfig):
    """(M^-1, W_max^2): rotor squared speeds W^2 = M^-1 U (Eq 3.7 inverted)."""
    q = config.quad
    return (np.linalg.inv(mixer_matrix(q.k_f, q.k_m)),
            q.max_rotor_speed ** 2)


def channel_input_bounds(channel: str, config: PlantConfig,
                         fraction: float = 1.0) -> tuple[float, float]:
    """Interval of the channel input u for which 0 <= W_i^2 <= f W_max^2 with
    the other inputs at hover (U1 = m g, others 0), by Eq 3.7."""
    Minv, w2 = rotor_limit_matrix(config)
    w2 = w2 * fraction
    _, j, _, _ = CHANNELS[channel]
    base = Minv @ np.array([config.hover_thrust(), 0.0, 0.0, 0.0])
    if channel == "altitude":
        base = np.zeros(4)
    col = Minv[:, j]
    lo, hi = -math.inf, math.inf
    for b, c in zip(base, col):
        if c == 0.0:
            continue
        a1, a2 = sorted(((0.0 - b) / c, (w2 - b) / c))
        lo, hi = max(lo, a1), min(hi, a2)
    return lo, hi


def _make_system(problem: TrajectoryProblem, config: PlantConfig,
                 dynamics: str):
    if problem.model != "plant_a":
        return ChannelPlant(problem.model, config)
    if dynamics == "symbolic":
        return MakeSymbolicPlantA(config)
    if dynamics == "plant":
        return QuadrotorPlant(config)
    raise ValueError(f"dynamics = {dynamics!r}; allowed values: "
                     f"'symbolic', 'plant'")


def _knot_guess(problem, config, initial_guess, lo, hi):
    """(h0, X (n, N), U (m, N)): the initial guess sampled at the knots,
    with the segment length clipped to [lo, hi] / segments."""
    N, S = problem.num_knots, problem.num_segments
    x_traj, u_traj = _guess(problem, config, initial_guess)
    T0 = x_traj.end_time() - x_traj.start_time()
    h0 = min(max(T0 / S, lo / S), hi / S)
    tg = np.linspace(x_traj.start_time(), x_traj.end_time(), N)
    Xg = np.column_stack([x_traj.value(t).ravel() for t in tg])
    Ug = np.column_stack([u_traj.value(t).ravel() for t in tg])
    return h0, Xg, Ug


def _guess(problem, config, initial_guess):
    x0, xf = np.array(problem.start), np.array(problem.goal)
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    if not isinstance(initial_guess, str):
        return initial_guess  # (x_traj, u_traj)
    if initial_guess not in GUESSES:
        raise ValueError(f"initial_guess = {initial_guess!r}; allowed values:"
                         f" {list(GUESSES)} or (x_traj, u_traj)")
    if problem.model == "plant_a":
        u_hover = [config.hover_thrust(), 0.0, 0.0, 0.0]
        if initial_guess == "flat" and not problem.waypoints:
            xt, ut, _ = flat_output_guess(
                x0, xf, config=config, num_knots=problem.num_knots,
                duration_bounds=(lo, hi),
                duration=problem.duration)
            return xt, ut
        if initial_guess == "flat":
            return _flat_with_waypoints(problem, config, lo, hi)
        T = problem.duration or min(max(4.0, lo), hi)
        return straight_line_guess(x0, xf, T, u_guess=u_hover)
    u = [config.hover_thrust() if problem.model == "altitude" else 0.0]
    T = problem.duration or min(max(2.0, lo), hi)
    return straight_line_guess(x0, xf, T, u_guess=u)


def _flat_with_waypoints(problem, config, lo, hi):
    """Flat legs start -> waypoint(s) -> goal, concatenated."""
    points = [np.array(problem.start)]
    knots = [0]
    for w in sorted(problem.waypoints, key=lambda w: w.knot):
        s = np.array(problem.goal, float).copy() * 0.0
        s[4] = problem.start[4]
        s[8], s[10], s[6] = w.position
        points.append(s)
        knots.append(w.knot)
    points.append(np.array(problem.goal))
    knots.append(problem.num_segments)
    legs = []
    for a, b, ka, kb in zip(points[:-1], points[1:], knots[:-1], knots[1:]):
        frac = (kb - ka) / problem.num_segments
        xt, ut, T = flat_output_guess(
            a, b, config=config, num_knots=kb - ka + 1,
            duration_bounds=(lo * frac, hi * frac))
        legs.append((xt, ut, T))
    # Equal segments: scale every leg to the same time step.
    h = sum(T for _, _, T in legs) / problem.num_segments
    ts, Xs, Us = [], [], []
    t0 = 0.0
    for (xt, ut, T), ka, kb in zip(legs, knots[:-1], knots[1:]):
        n = kb - ka
        for i in range(n + (1 if kb == problem.num_segments else 0)):
            tau = T * i / n
            ts.append(t0 + h * i)
            Xs.append(xt.value(tau).ravel())
            Us.append(ut.value(tau).ravel())
        t0 += h * n
    return (PiecewisePolynomial.FirstOrderHold(ts, np.array(Xs).T),
            PiecewisePolynomial.FirstOrderHold(ts, np.array(Us).T))


def _half_space(center, p_guess, radius, direction_hint):
    """Unit normal of the cylinder's supporting half-space facing p_guess."""
    d = np.asarray(p_guess[:2], float) - np.asarray(center, float)
    nrm = np.linalg.norm(d)
    if nrm < 1e-6 * max(radius, 1.0) or nrm < radius:
        # Guess inside: push out sideways of the direction of travel.
        t = np.asarray(direction_hint, float)
        if np.linalg.norm(t) < 1e-9:
            t = np.array([1.0, 0.0])
        t = t / np.linalg.norm(t)
        side = np.array([-t[1], t[0]])
        if nrm > 1e-9 and np.dot(d, side) < 0.0:
            side = -side
        return side
    return d / nrm


def _add_constraints(dc, prog, problem, config, x_guess_knots):
    n, N = problem.num_states, problem.num_knots
    x, u = dc.state(), dc.input()
    named = []

    def name(bindings, label):
        for k, b in enumerate(bindings):
            b.evaluator().set_description(f"{label} (knot {k})")
        named.extend(bindings)

    prog.AddBoundingBoxConstraint(
        problem.start, problem.start, dc.initial_state()
    ).evaluator().set_description("initial state")
    prog.AddBoundingBoxConstraint(
        problem.goal, problem.goal, dc.final_state()
    ).evaluator().set_description("final state")
    Minv, w2 = rotor_limit_matrix(config)
    w2 *= problem.rotor_limit_fraction
    if problem.model == "plant_a":
        # Rotor limits through the mixer (Eq 3.7): 0 <= M^-1 U <= W_max^2.
        name(dc.AddConstraintToAllKnotPoints(ge(Minv @ u, 0.0)),
             "rotor speed >= 0")
        name(dc.AddConstraintToAllKnotPoints(le(Minv @ u, w2)),
             "rotor speed <= max")
        name(dc.AddConstraintToAllKnotPoints(x[6] >= problem.min_altitude),
             "altitude >= min_altitude")
        for i in (0, 2):
            name(dc.AddConstraintToAllKnotPoints(
                x[i] <= problem.max_tilt), f"{'roll' if i == 0 else 'pitch'}"
                 " <= max_tilt")
            name(dc.AddConstraintToAllKnotPoints(
                x[i] >= -problem.max_tilt), f"{'roll' if i == 0 else 'pitch'}"
                 " >= -max_tilt")
        for w in problem.waypoints:
            xs = dc.state(w.knot)
            b = prog.AddBoundingBoxConstraint(
                w.position, w.position, [xs[8], xs[10], xs[6]])
            b.evaluator().set_description(f"waypoint (knot {w.knot})")
            if w.at_rest:
                b = prog.AddBoundingBoxConstraint(
                    np.zeros(6), np.zeros(6),
                    [xs[1], xs[3], xs[5], xs[7], xs[9], xs[11]])
                b.evaluator().set_description(
                    f"waypoint at rest (knot {w.knot})")
        travel = (np.array([problem.goal[8], problem.goal[10]])
                  - np.array([problem.start[8], problem.start[10]]))
        for j, cyl in enumerate(problem.cylinders):
            for k in range(N):
                pg = x_guess_knots[[8, 10], k]
                nvec = _half_space(cyl.center, pg, cyl.radius, travel)
                xs = dc.state(k)
                # n . (p - c) >= r: the knot stays on the guess's side.
                b = prog.AddLinearConstraint(
                    nvec[0] * xs[8] + nvec[1] * xs[10]
                    >= cyl.radius + nvec @ np.asarray(cyl.center))
                b.evaluator().set_description(
                    f"cylinder {j} keep-out (knot {k})")
        for j, box in enumerate(problem.boxes):
            lo, hi = np.array(box.lower), np.array(box.upper)
            for k in range(N):
                pg = x_guess_knots[[8, 10, 6], k]
                # Outside the face whose half-space the guess is deepest in.
                margins = np.concatenate([lo - pg, pg - hi])
                face = int(np.argmax(margins))
                xs = dc.state(k)
                p = [xs[8], xs[10], xs[6]]
                axis = face % 3
                if face < 3:
                    b = prog.AddLinearConstraint(p[axis] <= lo[axis])
                else:
                    b = prog.AddLinearConstraint(p[axis] >= hi[axis])
                b.evaluator().set_description(f"box {j} keep-out (knot {k})")
    else:
        lo, hi = channel_input_bounds(problem.model, config,
                                      problem.rotor_limit_fraction)
        name(dc.AddConstraintToAllKnotPoints(u[0] >= lo), "input >= min")
        name(dc.AddConstraintToAllKnotPoints(u[0] <= hi), "input <= max")
        if problem.model == "altitude":
            name(dc.AddConstraintToAllKnotPoints(
                x[0] >= problem.min_altitude), "altitude >= min_altitude")
        elif problem.model in ("roll", "pitch"):
            name(dc.AddConstraintToAllKnotPoints(x[0] <= problem.max_tilt),
                 "angle <= max_tilt")
            name(dc.AddConstraintToAllKnotPoints(x[0] >= -problem.max_tilt),
                 "angle >= -max_tilt")
    return named


def _solve_or_raise(prog, solver: str, solver_options):
    """Solves ``prog``; returns (result, status text, solve time [s]) or
    raises TrajectoryOptimizationError naming the solver's status and the
    violated constraints (never a trajectory from a failed solve)."""
    s, options = _solver_and_options(solver, solver_options)
    t0 = time.perf_counter()
    result = s.Solve(prog, None, options)
    solve_time = time.perf_counter() - t0
    status = result.get_solution_result().name
    details = result.get_solver_details()
    if solver == "ipopt":
        status = f"{status} ({details.ConvertStatusToString()})"
    else:
        status = f"{status} (SNOPT info {details.info})"
    if not result.is_success():
        names = result.GetInfeasibleConstraintNames(prog, tol=1e-5)
        raise TrajectoryOptimizationError(
            f"trajectory optimisation failed: {solver} returned {status}; "
            f"violated constraints: {names[:20] if names else 'none reported'}"
            f"{' ...' if len(names) > 20 else ''}",
            solver=solver, status=status, infeasible=names)
    return result, status, solve_time


def solve_trajectory(problem: TrajectoryProblem, *,
                     config: PlantConfig | None = None,
                     solver: str = DEFAULT_SOLVER,
                     initial_guess="flat",
                     dynamics: str = "symbolic",
                     solver_options: dict | None = None,
                     transcription: str = "auto") -> TrajectoryResult:
    """Solve ``problem`` by Hermite-Simpson direct collocation.

    Args:
      config: the plant (default Plant A without ground contact).
      solver: "auto" (default: "newton" for Plant A,
        falling back to IPOPT on the same NLP if it does not converge, and
        saying so in ``status``; "ipopt" otherwise), "newton" (the
        project's exact-Hessian interior-point method on the vectorised
        transcription, :mod:`drake_quad.planning.newton`; Plant A only;
        raises if it does not converge), "ipopt" or "snopt".
      solver_options: options of the solver that runs (IPOPT/SNOPT option
        names; for "newton" the fields of InteriorPointOptions).
      initial_guess: "flat" (closed-form flat-output manoeuvre, default),
        "straight_line", or a (state, input) PiecewisePolynomial pair, e.g.
        a previous solution (:func:`replan`) or a closed-loop simulation.
      dynamics: "symbolic" (Plant A as a C++ SymbolicVectorSystem built from
        quadrotor_dynamics) or "plant" (the QuadrotorPlant TemplateSystem);
        used by the "drake" transcription.
      transcription: "drake" (pydrake.planning.DirectCollocation),
        "vectorised" (Plant A only: the same Hermite-Simpson NLP with the
        defects evaluated for all segments at once with an exact analytic
        Jacobian, :mod:`drake_quad.planning.vectorised`) or "auto"
        (default: "vectorised" for Plant A with IPOPT, else "drake").
    Raises:
      ValueError: bad arguments, before any work.
      TrajectoryOptimizationError: the solver did not succeed.
    """
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError("solve_trajectory: problem must be a "
                         "TrajectoryProblem")
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r}; allowed values: "
                         f"{list(SOLVERS)}")
    config = _default_config() if config is None else config
    if config.model != "A" or config.ground_contact:
        raise ValueError("config must be Plant A without ground contact "
                         "(PlantConfig(model='A', ground_contact=False))")
    if transcription not in TRANSCRIPTIONS:
        raise ValueError(f"transcription = {transcription!r}; allowed "
                         f"values: {list(TRANSCRIPTIONS)}")
    use_newton = (solver in ("auto", "newton") and problem.model == "plant_a"
                  and dynamics == "symbolic"
                  and transcription in ("auto", "vectorised"))
    if solver == "newton" and not use_newton:
        raise ValueError("solver = 'newton' needs model = 'plant_a', "
                         "dynamics = 'symbolic' and transcription 'auto' or "
                         "'vectorised'; allowed otherwise: 'auto', "
                         "'ipopt', 'snopt'")
    if solver == "snopt" and not SnoptSolver().available():
        raise ValueError("solver = 'snopt' but this pydrake has no SNOPT; "
                         "allowed values here: 'auto', 'ipopt', 'newton'")
    if transcription == "vectorised" and problem.model != "plant_a":
        raise ValueError("transcription = 'vectorised' needs model = "
                         "'plant_a'; use 'drake' for the channels")
    explicit_newton = solver == "newton"
    if solver in ("auto", "newton"):
        solver = "ipopt"            # what runs unless the newton path does
    if transcription == "auto":
        # SNOPT on the vectorised program is fragile: 265 evaluations and
        # 4.3 s on the 51-knot benchmark (DirectCollocation 6.3 s) but 3197
        # evaluations and 4.9 s on a 10-segment hop (DirectCollocation
        # 0.2 s), so "auto" keeps SNOPT on DirectCollocation.
        transcription = ("vectorised" if problem.model == "plant_a"
                         and dynamics == "symbolic" and solver == "ipopt"
                         else "drake")
    t_build = time.perf_counter()
    if use_newton:
        try:
            return _solve_newton(problem, config, initial_guess,
                                 solver_options if explicit_newton else None,
                                 t_build)
        except TrajectoryOptimizationError as e:
            if explicit_newton:
                raise
            # "auto": the same NLP by IPOPT from the same guess; the result
            # (or IPOPT's error) says so.
            note = f"; the newton solver failed first ({e.status})"
            try:
                r = _solve_vectorised(problem, config, "ipopt",
                                      initial_guess, solver_options,
                                      time.perf_counter())
            except TrajectoryOptimizationError as e2:
                raise TrajectoryOptimizationError(
                    str(e2) + note, solver="ipopt", status=e2.status + note,
                    infeasible=e2.infeasible) from e2
            import dataclasses
            return dataclasses.replace(r, status=r.status + note)
    if transcription == "vectorised":
        return _solve_vectorised(problem, config, solver, initial_guess,
                                 solver_options, t_build)
    system = _make_system(problem, config, dynamics)
    N = problem.num_knots
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    h_lo, h_hi = lo / problem.num_segments, hi / problem.num_segments
    dc = DirectCollocation(system, system.CreateDefaultContext(), N,
                           h_lo, h_hi)
    prog = dc.prog()
    dc.AddEqualTimeIntervalsConstraints()
    x_traj, u_traj = _guess(problem, config, initial_guess)
    t_guess = np.linspace(x_traj.start_time(), x_traj.end_time(), N)
    x_guess = np.column_stack([x_traj.value(t).ravel() for t in t_guess])
    _add_constraints(dc, prog, problem, config, x_guess)
    u = dc.input()
    dc.AddRunningCost(u.dot(u) + 1.0)  # Eq 4.96
    dc.SetInitialTrajectory(u_traj, x_traj)
    if problem.duration is None:
        T_guess = x_traj.end_time() - x_traj.start_time()
        h0 = min(max(T_guess / problem.num_segments, h_lo), h_hi)
        prog.SetInitialGuess(dc.time_step(0), [h0])
    build_time = time.perf_counter() - t_build
    result, status, solve_time = _solve_or_raise(prog, solver, solver_options)
    xs = dc.ReconstructStateTrajectory(result)
    us = dc.ReconstructInputTrajectory(result)
    times = dc.GetSampleTimes(result)
    return TrajectoryResult(
        problem=problem, state_trajectory=xs, input_trajectory=us,
        knot_times=np.asarray(times),
        knot_states=dc.GetStateSamples(result),
        knot_inputs=dc.GetInputSamples(result),
        solver=solver, status=status, iterations=None,
        cost=float(result.get_optimal_cost()), final_time=float(times[-1]),
        solve_time=solve_time, build_time=build_time)


def replan(previous: TrajectoryResult, *, t_now: float, current_state,
           config: PlantConfig | None = None, solver: str = DEFAULT_SOLVER,
           **kwargs) -> TrajectoryResult:
    """Re-plan from ``current_state`` at time ``t_now`` of ``previous``,
    warm-started from ``previous`` shifted by ``t_now`` (remaining time)."""
    from drake_quad.planning.guess import shifted_guess
    xt, ut = shifted_guess(previous.state_trajectory,
                           previous.input_trajectory, t_now)
    import dataclasses
    p = previous.problem
    remaining = previous.final_time - t_now
    changes = {}
    if p.duration is not None:
        changes["duration"] = remaining
    else:
        lo, hi = p.duration_bounds
        changes["duration_bounds"] = (min(lo, 0.5 * remaining),
                                      max(hi - t_now, 1.5 * remaining))
    # Waypoints already passed are dropped; later ones keep their knot
    # relative to the remaining horizon.
    changes["waypoints"] = ()
    problem = p.with_start(current_state, **changes)
    return solve_trajectory(problem, config=config, solver=solver,
                            initial_guess=(xt, ut), **kwargs)


# IPOPT's linear solver in Drake is SPRAL; its default matching-based
# ordering and scaling redo the symbolic analysis at every factorisation
# (measured on the 51-knot problem: 0.93 s of a 5 s solve) and METIS
# ordering without scaling halves the solve time at the same optimum.
IPOPT_OPTIONS = {"tol": 1e-8, "max_iter": 3000, "print_level": 0,
                 "spral_order": "metis", "spral_scaling": "none",
                 "spral_pivot_method": "threshold", "spral_use_gpu": "no"}


def _solver_and_options(solver, solver_options):
    options = SolverOptions()
    if solver == "ipopt":
        s = IpoptSolver()
        defaults = IPOPT_OPTIONS
    else:
        s = SnoptSolver()
        defaults = {"Major iterations limit": 3000}
    for k, v in {**defaults, **(solver_options or {})}.items():
        options.SetOption(s.solver_id(), k, v)
    return s, options


def _solve_vectorised(problem, config, solver, initial_guess, solver_options,
                      t_build, chunk=None):
    """Plant A by the vectorised Hermite-Simpson transcription (same NLP as
    DirectCollocation: equal segments, trapezoidal running cost)."""
    from pydrake.solvers import MathematicalProgram

    from drake_quad.planning import vectorised as vec
    N, S = problem.num_knots, problem.num_segments
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    fj = vec.dynamics_and_jacobian(config)
    prog = MathematicalProgram()
    kp = vec.KnotProgram(prog, N)
    z = kp.decision_vector()
    prog.AddBoundingBoxConstraint(lo / S, hi / S, kp.h).evaluator() \
        .set_description("segment length bounds")
    cache = vec.DefectCache(N, fj)
    if solver == "snopt":
        # SNOPT reports each iterate to the callbacks before evaluating it
        # (IPOPT evaluates the constraints first, so there it would only
        # cost time).
        prog.AddVisualizationCallback(cache.update, z)
    chunk = vec.CHUNK if chunk is None else chunk
    for a in range(0, S, chunk):
        b = min(a + chunk, S)
        c = vec.CachedChunkDefect(a, b, fj, cache)
        vars_ = np.concatenate([kp.h, kp.X[:, a:b + 1].T.ravel(),
                                kp.U[:, a:b + 1].T.ravel()])
        binding = prog.AddConstraint(c, np.zeros(c.num_rows),
                                     np.zeros(c.num_rows), vars_,
                                     f"Hermite-Simpson defect (segments "
                                     f"{a}..{b - 1})")
        binding.evaluator().SetGradientSparsityPattern(c.sparsity())
    cost = vec.TrapezoidCost(N)
    prog.AddCost(cost, np.concatenate([kp.h, kp.U.T.ravel()]))  # Eq 4.96
    h0, Xg, Ug = _knot_guess(problem, config, initial_guess, lo, hi)
    _add_constraints(kp, prog, problem, config, Xg)
    prog.SetInitialGuess(kp.h, [h0])
    prog.SetInitialGuess(kp.X, Xg)
    prog.SetInitialGuess(kp.U, Ug)
    build_time = time.perf_counter() - t_build
    result, status, solve_time = _solve_or_raise(prog, solver, solver_options)
    h = float(result.GetSolution(kp.h)[0])
    X = result.GetSolution(kp.X)
    U = result.GetSolution(kp.U)
    times = h * np.arange(N)
    F, _ = fj(X, U)
    return TrajectoryResult(
        problem=problem,
        state_trajectory=PiecewisePolynomial.CubicHermite(times, X, F),
        input_trajectory=PiecewisePolynomial.FirstOrderHold(times, U),
        knot_times=times, knot_states=X, knot_inputs=U,
        solver=solver, status=status, iterations=None,
        cost=float(result.get_optimal_cost()), final_time=float(times[-1]),
        solve_time=solve_time, build_time=build_time,
        timing={"evaluations": cost.calls,
                "callbacks": cache.callback_time + cost.callback_time,
                "cache_hits": cache.hits, "cache_misses": cache.misses})


def _newton_bounds(problem, x_guess_knots):
    """(12, N) state bounds of the Newton path: the same constraints as
    _add_constraints (boxes, waypoints, start/goal, altitude, tilt) as
    bounds, intersected; None if they contradict each other."""
    n, N = 12, problem.num_knots
    lo = np.full((n, N), -np.inf)
    hi = np.full((n, N), np.inf)

    def fix(i, k, v):
        lo[i, k] = max(lo[i, k], v)
        hi[i, k] = min(hi[i, k], v)

    lo[6] = problem.min_altitude
    for i in (0, 2):
        lo[i], hi[i] = -problem.max_tilt, problem.max_tilt
    for i in range(n):
        fix(i, 0, problem.start[i])
        fix(i, N - 1, problem.goal[i])
    for w in problem.waypoints:
        for i, v in zip((8, 10, 6), w.position):
            fix(i, w.knot, v)
        if w.at_rest:
            for i in (1, 3, 5, 7, 9, 11):
                fix(i, w.knot, 0.0)
    for box in problem.boxes:
        blo, bhi = np.array(box.lower), np.array(box.upper)
        for k in range(N):
            pg = x_guess_knots[[8, 10, 6], k]
            face = int(np.argmax(np.concatenate([blo - pg, pg - bhi])))
            axis = face % 3
            i = (8, 10, 6)[axis]
            if face < 3:
                hi[i, k] = min(hi[i, k], blo[axis])
            else:
                lo[i, k] = max(lo[i, k], bhi[axis])
    if np.any(lo > hi):
        return None
    return lo, hi


def _solve_newton(problem, config, initial_guess, solver_options, t_build):
    """Plant A by the exact-Hessian interior-point method on the vectorised
    Hermite-Simpson NLP (:mod:`drake_quad.planning.newton`)."""
    N, S = problem.num_knots, problem.num_segments
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    h0, Xg, Ug = _knot_guess(problem, config, initial_guess, lo, hi)
    bounds = _newton_bounds(problem, Xg)
    if bounds is None:
        raise TrajectoryOptimizationError(
            "trajectory optimisation failed: newton: contradictory bounds "
            "(start/goal/waypoints against altitude, tilt or boxes)",
            solver="newton", status="contradictory bounds", infeasible=[])
    # Keep-out cylinders: the same guess-side half-spaces as
    # _add_constraints, n . (p_k - c) >= r.
    travel = (np.array([problem.goal[8], problem.goal[10]])
              - np.array([problem.start[8], problem.start[10]]))
    rows = []
    for cyl in problem.cylinders:
        for k in range(N):
            nvec = _half_space(cyl.center, Xg[[8, 10], k], cyl.radius,
                               travel)
            rows.append((k, {8: nvec[0], 10: nvec[1]},
                         cyl.radius + float(nvec @ np.asarray(cyl.center))))
    nlp = HermiteSimpsonNLP(config, N, (lo / S, hi / S), *bounds,
                            problem.rotor_limit_fraction, rows)
    z0 = nlp.pack(h0, Xg, nlp.omega(Ug))
    options = ip.InteriorPointOptions(**(solver_options or {}))
    build_time = time.perf_counter() - t_build
    t0 = time.perf_counter()
    try:
        r = ip.solve(nlp, z0, options)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as e:
        raise TrajectoryOptimizationError(
            f"trajectory optimisation failed: newton: {e}", solver="newton",
            status=f"newton: {type(e).__name__}", infeasible=[]) from e
    solve_time = time.perf_counter() - t0
    h, X, Om = nlp.unpack(r.x)
    U = nlp.inputs(Om)
    # Never a trajectory from a failed solve: the termination test, and
    # the unscaled defects and bounds checked again here.
    ok = r.success and r.constraint_violation <= 1e-6 and np.all(
        r.x >= nlp.x_lower) and np.all(r.x <= nlp.x_upper)
    status = (f"newton: {r.status}, {r.iterations} iterations, KKT error "
              f"{r.kkt_error:.1e}, max defect {r.constraint_violation:.1e}")
    if not ok:
        raise TrajectoryOptimizationError(
            f"trajectory optimisation failed: {status}", solver="newton",
            status=status, infeasible=[])
    times = h * np.arange(N)
    F, _ = nlp.fj(X, U)
    g = np.sum(U * U, axis=0) + 1.0
    cost = float(np.sum(0.5 * h * (g[:-1] + g[1:])))
    timing = dict(r.timing)
    return TrajectoryResult(
        problem=problem,
        state_trajectory=PiecewisePolynomial.CubicHermite(times, X, F),
        input_trajectory=PiecewisePolynomial.FirstOrderHold(times, U),
        knot_times=times, knot_states=X, knot_inputs=U,
        solver="newton", status=f"kSolutionFound ({status})",
        iterations=r.iterations, cost=cost, final_time=float(times[-1]),
        solve_time=solve_time, build_time=build_time, timing=timing)
