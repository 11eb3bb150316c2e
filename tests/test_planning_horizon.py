"""The online planner's convex horizon problem (planning.horizon): every
constraint holds at every knot (checked here from its own definition, knot
by knot), the plan keeps out of the obstacles between the knots too, the
unconstrained case equals the optimum of the same quadratic program solved
independently (KKT system by numpy), the attitude lag integrates as an
independent ODE solver does, and the last plan shifted one knot is
feasible for the next problem (the warm start)."""

import math

import numpy as np
import pytest
import scipy.integrate

from drake_quad.planning.corridors import Corridor, keep_out_discs, plan_route
from drake_quad.planning.horizon import HorizonProblem
from drake_quad.planning.horizon_model import (HorizonSettings, shifted,
                                               step_matrices)
from drake_quad.planning.route_following import (assign_corridors,
                                                 knot_targets)
from drake_quad.planning.transit_settings import Obstacle

G = 9.81
LAG_X, LAG_Y = (15.5, 61.0), (19.92, 97.77)
OBSTACLES = (Obstacle(center=(6.0, 3.5), radius=0.5, height=10.0),
             Obstacle(center=(11.0, 6.0), radius=0.3, height=10.0))
INFLATION = 0.94


def _settings(**changes):
    base = dict(drag=0.3729, lag_x=LAG_X, lag_y=LAG_Y, max_speed=3.0,
                steps=20)
    base.update(changes)
    return HorizonSettings(**base)


def _solve_along_route(settings, p0=(0.0, 0.0, 5.0), v0=(0.0, 0.0, 0.0)):
    hp = HorizonProblem(settings)
    discs = keep_out_discs(OBSTACLES, INFLATION)
    route = plan_route(p0, (15.0, 8.0), discs, route_clearance=0.3,
                       reach=5.0)
    q = np.tile(np.asarray(p0, float), (hp.N + 1, 1))
    asg = assign_corridors(route, q[:, :2], 0)
    targets = knot_targets(route, asg, 5.0)
    corridors = [route.corridors[j] for j in asg]
    sol = hp.solve((np.array(p0, float), np.array(v0, float), np.zeros(2),
                    np.zeros(2)), np.zeros(3), targets, corridors)
    return hp, route, corridors, sol


def test_every_constraint_holds_at_every_knot():
    s = _settings()
    hp, route, corridors, sol = _solve_along_route(s, v0=(1.0, 0.5, 0.0))
    assert sol.success, sol.status
    N, h, t = hp.N, s.step, math.tan(s.max_tilt)
    tol = 1e-6
    np.testing.assert_allclose(sol.p[0], [0, 0, 5], atol=tol)
    np.testing.assert_allclose(sol.v[0], [1.0, 0.5, 0], atol=tol)
    for k in range(N):
        u = sol.u[k]
        # Dynamics, horizontal: the exact step of (p, v, f, f').
        for axis, lag in ((0, s.lag_x), (1, s.lag_y)):
            Phi, Gam = step_matrices(s.drag, lag, h)
            x0 = [sol.p[k, axis], sol.v[k, axis], sol.f[k, axis],
                  sol.df[k, axis]]
            x1 = Phi @ x0 + Gam * u[axis]
            np.testing.assert_allclose(
                x1, [sol.p[k + 1, axis], sol.v[k + 1, axis],
                     sol.f[k + 1, axis], sol.df[k + 1, axis]], atol=1e-6,
                err_msg=f"horizontal dynamics, step {k}, axis {axis}")
        # Vertical: the double integrator.
        assert sol.p[k + 1, 2] == pytest.approx(
            sol.p[k, 2] + h * sol.v[k, 2] + 0.5 * h * h * u[2], abs=1e-6)
        assert sol.v[k + 1, 2] == pytest.approx(sol.v[k, 2] + h * u[2],
                                                abs=1e-6)
        # The body-axis tilt cone, and no tilt bought by a climb.
        horizontal = math.hypot(u[0], u[1])
        assert horizontal <= t * (u[2] + G) + tol, f"tilt cone, step {k}"
        assert horizontal <= t * G + tol, f"tilt disc, step {k}"
        assert s.min_thrust_acceleration - tol <= u[2] + G \
            <= s.max_thrust_acceleration + tol, f"thrust, step {k}"
        prev = sol.u[k - 1] if k else np.zeros(3)
        assert np.all(np.abs(u - prev) <= s.max_jerk * h + tol), \
            f"jerk, step {k}"
        for knot in (k, k + 1):
            c = corridors[k]
            assert np.all(c.A @ sol.p[knot, :2] <= c.b + tol), \
                f"corridor of step {k}, knot {knot}"
    for k in range(1, N + 1):
        assert math.hypot(*sol.v[k, :2]) <= s.max_speed + tol, f"speed {k}"
        assert abs(sol.v[k, 2]) <= s.max_climb_speed + tol
        assert sol.p[k, 2] >= s.min_altitude - tol
    # Ends at rest.
    np.testing.assert_allclose(sol.v[N], 0.0, atol=tol)
    np.testing.assert_allclose(sol.f[N], 0.0, atol=tol)
    np.testing.assert_allclose(sol.u[N - 1], 0.0, atol=tol)
    # It moves towards its targets at the tilt bound at first.
    assert math.hypot(*sol.u[3, :2]) == pytest.approx(t * G, rel=1e-3)


def test_the_plan_keeps_out_of_the_obstacles_between_the_knots():
    s = _settings()
    hp, route, _, sol = _solve_along_route(s)
    plan = (sol.p, sol.v, sol.f, sol.df, sol.u)
    for tau in np.linspace(0.0, hp.N * s.step, 400):
        p = hp.state_at(plan, tau)[0]
        for o in OBSTACLES:
            d = math.hypot(p[0] - o.center[0], p[1] - o.center[1]) \
                - o.radius
            # The corridors keep INFLATION at the knots; between them the
            # path leaves the chord by < |f| h^2 / 8 (4.5 mm).
            assert d >= INFLATION - 5e-3, (tau, o)


def test_an_unconstrained_case_equals_its_kkt_solution():
    """No lag, no drag, a target 0.5 m away inside a large box: no
    inequality is active, so the optimum is that of the equality-
    constrained QP, written here from the double integrator itself."""
    s = HorizonSettings(steps=8, step=0.1, max_jerk=1000.0,
                        acceleration_weight=0.2, jerk_weight=0.05)
    hp = HorizonProblem(s)
    N, h = s.steps, s.step
    box = Corridor(np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0],
                             [0.0, -1.0]]), np.full(4, 50.0))
    target = np.array([0.4, -0.3, 5.1])
    p0 = np.array([0.0, 0.0, 5.0])
    sol = hp.solve((p0, np.zeros(3), np.zeros(2), np.zeros(2)), np.zeros(3),
                   np.tile(target, (N, 1)), [box] * N)
    assert sol.success
    # Per axis: variables u_0..u_N-1; p_k = sum_j<k h^2/2 u_j + h (k-1-j)
    # h u_j; v_k = h sum_j<k u_j. Constraints v_N = 0, u_N-1 = 0.
    for axis in range(3):
        w = s.vertical_weight if axis == 2 else s.position_weight
        P = np.zeros((N, N))           # rows: knots 1..N
        for k in range(1, N + 1):
            for j in range(k):
                P[k - 1, j] = 0.5 * h * h + h * h * (k - 1 - j)
        D = np.eye(N) - np.eye(N, k=-1)
        H = 2 * w * P.T @ P + 2 * s.acceleration_weight * np.eye(N) \
            + 2 * s.jerk_weight / h ** 2 * D.T @ D
        g = -2 * w * P.T @ np.full(N, target[axis] - p0[axis])
        A = np.vstack([np.full(N, h), np.eye(N)[-1]])
        K = np.block([[H, A.T], [A, np.zeros((2, 2))]])
        u = np.linalg.solve(K, np.concatenate([-g, [0.0, 0.0]]))[:N]
        np.testing.assert_allclose(sol.u[:, axis], u, atol=1e-5,
                                   err_msg=f"axis {axis}")


def test_the_attitude_lag_integrates_as_an_ode():
    lag, drag, u = LAG_X, 0.3729, 2.0
    x0 = np.array([1.0, 0.5, 0.3, -0.2])

    def rhs(t, x):
        p, v, f, df = x
        return [v, f - drag * v, df, lag[1] * (u - f) - lag[0] * df]
    ode = scipy.integrate.solve_ivp(rhs, (0.0, 0.37), x0, rtol=1e-11,
                                    atol=1e-12).y[:, -1]
    Phi, Gam = step_matrices(drag, lag, 0.37)
    np.testing.assert_allclose(Phi @ x0 + Gam * u, ode, atol=1e-8)
    # Without a lag f is the command at once: p, v of v' = u - k v.
    Phi, Gam = step_matrices(drag, (0.0, 0.0), 0.37)
    v1 = 0.5 * math.exp(-drag * 0.37) + u / drag * (1 - math.exp(
        -drag * 0.37))
    assert (Phi @ x0 + Gam * u)[1] == pytest.approx(v1, rel=1e-12)
    assert (Phi @ x0 + Gam * u)[2] == u


def test_the_last_plan_shifted_is_feasible_for_the_next_problem():
    s = _settings()
    hp, route, _, sol = _solve_along_route(s, v0=(1.0, 0.5, 0.0))
    warm = shifted(sol.p, sol.v, sol.f, sol.df, sol.u)
    asg = assign_corridors(route, warm[0][:, :2], 0)
    prog, z = hp.build((warm[0][0], warm[1][0], warm[2][0], warm[3][0]),
                       sol.u[0], knot_targets(route, asg, 5.0),
                       [route.corridors[j] for j in asg])
    guess = hp.pack(*warm)
    assert prog.CheckSatisfied(prog.GetAllConstraints(), guess, 1e-6)
    # Clarabel (an interior-point method) starts from its own point: the
    # guess does not change its iterations (measured, docs/online_planner.md).
    from pydrake.solvers import ClarabelSolver
    a = ClarabelSolver().Solve(prog, None, None)
    b = ClarabelSolver().Solve(prog, guess, None)
    assert a.is_success() and b.is_success()
    assert a.get_solver_details().iterations == \
        b.get_solver_details().iterations


@pytest.mark.parametrize("changes, match", [
    (dict(step=0.0), r"horizon\.step = 0\.0 is outside"),
    (dict(steps=2), r"horizon\.steps = 2 is outside \[3, 200\]"),
    (dict(max_tilt=1.2), r"horizon\.max_tilt = 1\.2 is outside"),
    (dict(lag_x=(1.0, 10.0)), r"horizon\.lag_x = \(1\.0, 10\.0\); "
     r"allowed: \(0, 0\) or c1 >= 2 \(0\.9\) sqrt\(c0\)"),
    (dict(max_thrust_acceleration=5.0), r"max_thrust_acceleration = 5\.0"),
    (dict(position_weight=0.0), r"position_weight and vertical_weight"),
])
def test_bad_settings_name_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        HorizonProblem(HorizonSettings(**changes))
