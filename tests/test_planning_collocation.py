"""Trajectory optimisation by residuals and known optima (no stored
trajectories): a bang-bang minimum-time double integrator, the quadrotor
solutions' boundary conditions, bounds and dynamics defects measured by
integrating the reconstructed input through the plant with Drake's
Simulator, the clear failure error, and the keep-out constraint."""

import math

import numpy as np
import pytest
from pydrake.planning import DirectCollocation
from pydrake.solvers import IpoptSolver
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning import (CylinderObstacle, TrajectoryOptimizationError,
                                 TrajectoryProblem, replan, solve_trajectory)
from drake_quad.planning.collocation import (channel_input_bounds,
                                             rotor_limit_matrix)
from drake_quad.planning.dynamics import ChannelPlant
from drake_quad.planning.tracking import simulate_tracking
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant, hover_state

CONFIG = PlantConfig(model="A", ground_contact=False)


def test_minimum_time_double_integrator_is_bang_bang():
    # x'' = u, |u| <= 1, rest at 0 -> rest at d: T* = 2 sqrt(d), u = +1 then
    # -1 with the switch at T*/2 (Pontryagin).
    d = 1.0
    sys = LinearSystem(A=[[0, 1], [0, 0]], B=[[0], [1]], C=np.eye(2),
                       D=np.zeros((2, 1)))
    N = 41
    dc = DirectCollocation(sys, sys.CreateDefaultContext(), N, 0.01, 0.5)
    dc.AddEqualTimeIntervalsConstraints()
    prog = dc.prog()
    u = dc.input()
    dc.AddConstraintToAllKnotPoints(u[0] <= 1.0)
    dc.AddConstraintToAllKnotPoints(u[0] >= -1.0)
    prog.AddBoundingBoxConstraint([0, 0], [0, 0], dc.initial_state())
    prog.AddBoundingBoxConstraint([d, 0], [d, 0], dc.final_state())
    dc.AddFinalCost(dc.time()[0])
    dc.SetInitialTrajectory(
        PiecewisePolynomial(), PiecewisePolynomial.FirstOrderHold(
            [0, 1], np.array([[0, d], [0, 0]])))
    r = IpoptSolver().Solve(prog)
    assert r.is_success()
    t = dc.GetSampleTimes(r)
    U = dc.GetInputSamples(r)[0]
    T = t[-1]
    assert T == pytest.approx(2 * math.sqrt(d), rel=2e-3)
    first, second = t < 0.45 * T, t > 0.55 * T
    np.testing.assert_allclose(U[first], 1.0, atol=1e-3)
    np.testing.assert_allclose(U[second], -1.0, atol=1e-3)


class _OpenLoop:
    """plant <- TrajectorySource(u), integrated by Drake's Simulator."""

    def __init__(self, plant, u_traj):
        builder = DiagramBuilder()
        self.plant = builder.AddSystem(plant)
        src = builder.AddSystem(TrajectorySource(u_traj))
        builder.Connect(src.get_output_port(), self.plant.get_input_port(0))
        self.sim = Simulator(builder.Build())
        self.sim.get_mutable_integrator().set_target_accuracy(1e-9)

    def __call__(self, x0, t0, t1):
        """x(t1) from x(t0) = x0."""
        ctx = self.sim.get_mutable_context()
        ctx.SetTime(t0)
        pc = self.plant.GetMyMutableContextFromRoot(ctx)
        pc.SetContinuousState(x0)
        self.sim.Initialize()
        self.sim.AdvanceTo(t1)
        return pc.get_continuous_state_vector().CopyToVector()


@pytest.fixture(scope="module")
def hop():
    # A short Plant A manoeuvre, 20 segments (the thesis's 50 run in the CLI
    # and the benchmark).
    p = TrajectoryProblem(start=tuple(hover_state(1.0)),
                          goal=tuple(hover_state(2.0, 1.0, 2.0, yaw=0.3)),
                          num_segments=20, duration_bounds=(0.5, 10.0),
                          max_tilt=math.radians(30))
    return solve_trajectory(p)


def test_plant_a_solution_meets_boundary_conditions_and_bounds(hop):
    # The result names the solver that produced it, with IPOPT's own status.
    assert hop.solver == "casadi_ipopt" and hop.status == "Solve_Succeeded"
    assert "CasADi" in hop.solver_description
    np.testing.assert_allclose(hop.knot_states[:, 0], hop.problem.start,
                               atol=1e-7)
    np.testing.assert_allclose(hop.knot_states[:, -1], hop.problem.goal,
                               atol=1e-7)
    Minv, w2 = rotor_limit_matrix(CONFIG)
    W2 = Minv @ hop.knot_inputs
    assert W2.min() >= -1e-4 * w2 and W2.max() <= w2 * (1 + 1e-6)
    assert hop.knot_states[6].min() >= 0.15 - 1e-7
    assert np.abs(hop.knot_states[[0, 2]]).max() <= math.radians(30) + 1e-7
    # cost = trapezoid of (u'u + 1) on the knots
    g = np.sum(hop.knot_inputs ** 2, axis=0) + 1
    assert hop.cost == pytest.approx(
        np.sum(0.5 * np.diff(hop.knot_times) * (g[:-1] + g[1:])), rel=1e-9)


def test_plant_a_defect_when_input_integrated_through_the_plant(hop):
    # Integrate the reconstructed u(t) through QuadrotorPlant (Python
    # TemplateSystem, Eq 3.8 Omega_r) from each knot to the next: after
    # mesh refinement every segment meets the default 1 mm / 1 mrad.
    assert hop.refinements >= 1 and hop.accuracy.met
    integrate = _OpenLoop(QuadrotorPlant(CONFIG), hop.input_trajectory)
    t, X = hop.knot_times, hop.knot_states
    pos = att = 0.0
    for k in range(len(t) - 1):
        e = integrate(X[:, k], t[k], t[k + 1]) - X[:, k + 1]
        pos = max(pos, np.linalg.norm(e[[8, 10, 6]]))
        att = max(att, np.max(np.abs(e[[0, 2, 4]])))
    assert pos <= 1e-3 and att <= 1e-3, (pos, att)
    # and over the whole horizon the TV-LQR tracks it to within a few mm.
    m = simulate_tracking(hop, mode="lqr")
    assert m["max_error"] < 0.01


def test_channel_solution_matches_integrated_plant_and_bounds():
    p = TrajectoryProblem(model="altitude", start=(0.15, 0.0),
                          goal=(5.0, 0.0), num_segments=50,
                          duration_bounds=(0.5, 10.0))
    r = solve_trajectory(p)
    lo, hi = channel_input_bounds("altitude", CONFIG)
    assert hi == pytest.approx(4 * CONFIG.quad.k_f
                               * CONFIG.quad.max_rotor_speed ** 2)
    assert r.knot_inputs.min() >= lo - 1e-6
    assert r.knot_inputs.max() <= hi + 1e-6
    # Whole-horizon open-loop integration (double integrator: stable enough)
    x_end = _OpenLoop(ChannelPlant("altitude", CONFIG), r.input_trajectory)(
        np.array(p.start), 0.0, r.final_time)
    np.testing.assert_allclose(x_end, p.goal, atol=1e-4)


def test_all_three_solvers_reach_the_same_yaw_optimum():
    p = TrajectoryProblem(model="yaw", start=(0.0, 0.0),
                          goal=(math.radians(5), 0.0), num_segments=20,
                          duration_bounds=(0.05, 5.0))
    a = solve_trajectory(p, solver="casadi_ipopt")
    b = solve_trajectory(p, solver="drake_ipopt")
    c = solve_trajectory(p, solver="drake_snopt")
    assert b.status.startswith("kSolutionFound") and "SNOPT" in c.status
    assert a.cost == pytest.approx(b.cost, rel=1e-6)
    assert a.cost == pytest.approx(c.cost, rel=1e-4)


def test_casadi_and_drake_direct_collocation_solve_the_same_nlp(hop):
    # The CasADi transcription is Drake's DirectCollocation NLP: on the
    # same (refined, non-uniform) mesh from the same guess both reach the
    # same optimum (this problem has several nearby local optima, hence
    # the common guess).
    guess = (hop.state_trajectory, hop.input_trajectory)
    c = solve_trajectory(hop.problem, refine=False, initial_guess=guess)
    d = solve_trajectory(hop.problem, solver="drake_ipopt", refine=False,
                         initial_guess=guess)
    assert d.solver == "drake_ipopt" and "DirectCollocation" in \
        d.solver_description
    assert d.num_segments == c.num_segments == hop.num_segments
    assert d.cost == pytest.approx(c.cost, rel=1e-7)
    np.testing.assert_allclose(d.knot_times, c.knot_times, atol=1e-6)
    np.testing.assert_allclose(d.knot_states, c.knot_states, atol=1e-4)


def test_infeasible_problem_raises_clear_error():
    # 5 m up in 0.3 s is beyond the rotors (max thrust 58.8 N).
    p = TrajectoryProblem(model="altitude", start=(0.15, 0.0),
                          goal=(5.0, 0.0), num_segments=10, duration=0.3)
    with pytest.raises(TrajectoryOptimizationError) as e:
        solve_trajectory(p)
    msg = str(e.value)
    assert "IPOPT (CasADi)" in msg and "Infeasible_Problem_Detected" in msg
    assert e.value.solver == "casadi_ipopt"
    assert "Hermite-Simpson defect (segment 0)" in e.value.infeasible
    with pytest.raises(TrajectoryOptimizationError) as e:
        solve_trajectory(p, solver="drake_ipopt")
    assert "kInfeasibleConstraints" in str(e.value) and e.value.infeasible


def test_cylinder_keep_out_and_replanning():
    cyl = CylinderObstacle(center=(1.5, 0.0), radius=0.5)
    p = TrajectoryProblem(start=tuple(hover_state(1.0)),
                          goal=tuple(hover_state(1.0, 3.0, 0.0)),
                          num_segments=20, duration_bounds=(0.5, 10.0),
                          cylinders=(cyl,))
    r = solve_trajectory(p)
    d = np.hypot(r.knot_states[8] - 1.5, r.knot_states[10])
    assert d.min() >= 0.5 - 1e-6
    # The straight line would pass through the axis: the path went round.
    assert np.abs(r.knot_states[10]).max() > 0.4
    # Re-plan from a perturbed mid-course state, warm-started.
    t_now = 0.5 * r.final_time
    x_now = r.state_trajectory.value(t_now).ravel() + 0.02
    # The optimum grazes the keep-out there: the position is perturbed
    # away from the axis, so the re-plan starts outside it.
    out = x_now[[8, 10]] - 0.02 - np.array(cyl.center)
    x_now[[8, 10]] = np.array(cyl.center) + out * (1.0 + 0.02 / np.hypot(
        *out))
    r2 = replan(r, t_now=t_now, current_state=x_now)
    np.testing.assert_allclose(r2.knot_states[:, 0], x_now, atol=1e-7)
    np.testing.assert_allclose(r2.knot_states[:, -1], p.goal, atol=1e-7)
    d2 = np.hypot(r2.knot_states[8] - 1.5, r2.knot_states[10])
    assert d2.min() >= 0.5 - 1e-6


def test_bad_problem_is_rejected_naming_the_field():
    with pytest.raises(ValueError, match="num_segments"):
        TrajectoryProblem(model="altitude", start=(0, 0), goal=(1, 0),
                          num_segments=1)
    with pytest.raises(ValueError, match="model"):
        TrajectoryProblem(model="rol", start=(0, 0), goal=(1, 0))
    with pytest.raises(ValueError, match="solver"):
        solve_trajectory(TrajectoryProblem(model="yaw", start=(0, 0),
                                           goal=(0.1, 0)), solver="fmincon")
