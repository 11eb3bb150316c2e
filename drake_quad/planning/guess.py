"""Initial guesses for the collocation problems.

- :func:`straight_line_guess` : states linear in time from start to goal,
  inputs at hover (the textbook cold start).
- :func:`flat_output_guess` : a closed-form rest-to-rest manoeuvre from the
  quadrotor's differential flatness (position and yaw as smooth septic
  polynomials; attitude from the thrust direction; U1 = m |a + g e_z|;
  U2..U4 from the angular accelerations), with the duration picked by a
  cheap 1-D search of the trapezoidal cost. It is nearly dynamically
  feasible, so the NLP starts close to its optimum.
  Around keep-out cylinders that the straight line crosses, the flat
  manoeuvre goes leg by leg through the corners of the shortest route
  around them (:func:`drake_quad.planning.corridors.shortest_route`), so
  the keep-out half-spaces, taken on the guess's side of each cylinder,
  follow that route.
- :func:`shifted_guess` : a previous solution re-timed from a current time
  (re-planning warm start).
"""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.checks.ranges import check_range
from drake_quad.plants.mixer import mixer_matrix
from drake_quad.plants.quadrotor import PlantConfig


def straight_line_guess(x_start, x_goal, duration: float, *, u_guess):
    """(state PiecewisePolynomial, input PiecewisePolynomial) on [0, T]."""
    x_start, x_goal = np.asarray(x_start, float), np.asarray(x_goal, float)
    u = np.asarray(u_guess, float).reshape(-1, 1)
    x_traj = PiecewisePolynomial.FirstOrderHold(
        [0.0, duration], np.column_stack([x_start, x_goal]))
    u_traj = PiecewisePolynomial.ZeroOrderHold(
        [0.0, duration], np.hstack([u, u]))
    return x_traj, u_traj


def _smoothstep7(tau):
    """Septic rest-to-rest profile s(tau) and its first four derivatives
    (zero velocity, acceleration and jerk at both ends)."""
    t = np.clip(tau, 0.0, 1.0)
    s = 35 * t**4 - 84 * t**5 + 70 * t**6 - 20 * t**7
    s1 = 140 * t**3 - 420 * t**4 + 420 * t**5 - 140 * t**6
    s2 = 420 * t**2 - 1680 * t**3 + 2100 * t**4 - 840 * t**5
    s3 = 840 * t - 5040 * t**2 + 8400 * t**3 - 4200 * t**4
    s4 = 840 - 10080 * t + 25200 * t**2 - 16800 * t**3
    return s, s1, s2, s3, s4


def _quintic5(tau):
    """Quintic (minimum-jerk) rest-to-rest profile, as the mission's
    set-point transfers, and its first four derivatives."""
    t = np.clip(tau, 0.0, 1.0)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    s1 = 30 * t**2 - 60 * t**3 + 30 * t**4
    s2 = 60 * t - 180 * t**2 + 120 * t**3
    s3 = 60 - 360 * t + 360 * t**2
    s4 = -360 + 720 * t
    return s, s1, s2, s3, s4


def _flat_samples(x_start, x_goal, duration, times, config: PlantConfig,
                  profile=_smoothstep7):
    """States (12, n) and inputs (4, n) of the flat rest-to-rest manoeuvre
    along ``profile`` (septic by default)."""
    q = config.quad
    m, g = q.mass, q.gravity
    T = duration
    tau = times / T
    s, s1, s2, s3, s4 = profile(tau)
    p0 = np.array([x_start[8], x_start[10], x_start[6]])  # x, y, z
    p1 = np.array([x_goal[8], x_goal[10], x_goal[6]])
    d = (p1 - p0)[:, None]
    pos = p0[:, None] + d * s
    vel, acc = d * s1 / T, d * s2 / T**2
    jerk, snap = d * s3 / T**3, d * s4 / T**4
    psi0, psi1 = x_start[4], x_goal[4]
    psi = psi0 + (psi1 - psi0) * s
    dpsi = (psi1 - psi0) * s1 / T
    ddpsi = (psi1 - psi0) * s2 / T**2
    # Thrust vector per unit mass, world frame (z-up convention).
    tw = acc + np.array([[0.0], [0.0], [g]])
    U1 = m * np.linalg.norm(tw, axis=0)
    b3 = tw / np.linalg.norm(tw, axis=0)
    # In the yaw-aligned frame b' = Rz(-psi) b3 = [cphi sth, -sphi, cphi cth].
    c, sn = np.cos(psi), np.sin(psi)
    bx = c * b3[0] + sn * b3[1]
    by = -sn * b3[0] + c * b3[1]
    phi = -np.arcsin(np.clip(by, -1.0, 1.0))
    theta = np.arctan2(bx, b3[2])
    # Angle rates/accelerations: differentiate the angle samples (dense,
    # smooth samples; central differences are ample for a guess).
    dphi = np.gradient(phi, times, edge_order=2)
    dth = np.gradient(theta, times, edge_order=2)
    ddphi = np.gradient(dphi, times, edge_order=2)
    ddth = np.gradient(dth, times, edge_order=2)
    del jerk, snap
    # Rotational rows of Eq 3.12 inverted, gyroscopic term neglected.
    l = q.arm_length
    U2 = (q.Ixx / l) * (ddphi - ((q.Iyy - q.Izz) / q.Ixx) * dth * dpsi)
    U3 = (q.Iyy / l) * (ddth - ((q.Izz - q.Ixx) / q.Iyy) * dphi * dpsi)
    U4 = q.Izz * (ddpsi - ((q.Ixx - q.Iyy) / q.Izz) * dphi * dth)
    X = np.vstack([phi, dphi, theta, dth, psi, dpsi, pos[2], vel[2],
                   pos[0], vel[0], pos[1], vel[1]])
    U = np.vstack([U1, U2, U3, U4])
    return X, U


def trapezoid_cost(times, U):
    """Trapezoidal integral of (u'u + 1), the cost DirectCollocation uses."""
    g = np.sum(U * U, axis=0) + 1.0
    return float(np.sum(0.5 * np.diff(times) * (g[:-1] + g[1:])))


def flat_output_guess(x_start, x_goal, *, config: PlantConfig,
                      num_knots: int, duration_bounds: tuple[float, float],
                      duration: float | None = None):
    """Closed-form flat rest-to-rest guess.

    Returns (state PiecewisePolynomial, input PiecewisePolynomial, T). With
    ``duration`` None, T minimises the trapezoidal cost among durations in
    ``duration_bounds`` whose rotor speeds stay within the mixer limits
    (golden-section search over vectorised samples).
    """
    lo, hi = duration_bounds
    Minv = np.linalg.inv(mixer_matrix(config.quad.k_f, config.quad.k_m))
    w2 = config.quad.max_rotor_speed ** 2
    dense = 4 * (num_knots - 1) + 1

    def cost(T):
        t = np.linspace(0.0, T, dense)
        X, U = _flat_samples(x_start, x_goal, T, t, config)
        W = Minv @ U
        violation = np.sum(np.maximum(-W, 0.0) + np.maximum(W - w2, 0.0))
        return trapezoid_cost(t, U) + 1e3 * violation / w2, X, U, t

    if duration is None:
        a, b = lo, hi
        r = (np.sqrt(5.0) - 1.0) / 2.0
        c1, c2 = b - r * (b - a), a + r * (b - a)
        f1, f2 = cost(c1)[0], cost(c2)[0]
        for _ in range(30):
            if f1 < f2:
                b, c2, f2 = c2, c1, f1
                c1 = b - r * (b - a)
                f1 = cost(c1)[0]
            else:
                a, c1, f1 = c1, c2, f2
                c2 = a + r * (b - a)
                f2 = cost(c2)[0]
            if b - a < 1e-3 * (hi - lo):
                break
        duration = 0.5 * (a + b)
    _, X, U, t = cost(duration)
    idx = slice(0, dense, 4)
    tk = t[idx]
    x_traj = PiecewisePolynomial.FirstOrderHold(tk, X[:, idx])
    u_traj = PiecewisePolynomial.FirstOrderHold(tk, U[:, idx])
    return x_traj, u_traj, float(duration)


def quintic_flat_trajectory(x_start, x_goal, duration: float,
                            config: PlantConfig, samples: int = 201):
    """(state, input) PiecewisePolynomials of the straight-line quintic
    transfer x_start -> x_goal over ``duration`` with the differentially
    flat attitude and inputs (the set-point legs' reference)."""
    t = np.linspace(0.0, duration, samples)
    X, U = _flat_samples(x_start, x_goal, duration, t, config,
                         profile=_quintic5)
    return (PiecewisePolynomial.FirstOrderHold(t, X),
            PiecewisePolynomial.FirstOrderHold(t, U))


def shifted_guess(x_traj, u_traj, t_now: float):
    """A previous solution re-timed to start at ``t_now`` (re-planning)."""
    t_end = x_traj.end_time()
    check_range("shifted_guess.t_now", t_now, x_traj.start_time(), t_end,
                hi_open=True, unit="s")
    n = max(len(x_traj.get_segment_times()), 2)
    ts = np.linspace(t_now, t_end, n)
    X = np.column_stack([x_traj.value(t).ravel() for t in ts])
    U = np.column_stack([u_traj.value(t).ravel() for t in ts])
    ts0 = ts - t_now
    return (PiecewisePolynomial.FirstOrderHold(ts0, X),
            PiecewisePolynomial.FirstOrderHold(ts0, U))


def problem_guess(problem, config: PlantConfig, initial_guess):
    """(state PiecewisePolynomial, input PiecewisePolynomial) of a
    :class:`TrajectoryProblem`: "flat" (Plant A: the flat manoeuvre, leg by
    leg through the waypoints; channels: straight line), "straight_line",
    or an explicit (x_traj, u_traj) pair passed through."""
    if not isinstance(initial_guess, str):
        return initial_guess
    x0, xf = np.array(problem.start), np.array(problem.goal)
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    if problem.model == "plant_a":
        u_hover = [config.hover_thrust(), 0.0, 0.0, 0.0]
        corners = route_corners(problem) if initial_guess == "flat" \
            and not problem.waypoints else []
        if corners:
            return _flat_through(problem, config, corners, lo, hi)
        if initial_guess == "flat" and not problem.waypoints:
            xt, ut, _ = flat_output_guess(
                x0, xf, config=config, num_knots=problem.num_knots,
                duration_bounds=(lo, hi), duration=problem.duration)
            return xt, ut
        if initial_guess == "flat":
            return _flat_with_waypoints(problem, config, lo, hi)
        T = problem.duration or min(max(4.0, lo), hi)
        return straight_line_guess(x0, xf, T, u_guess=u_hover)
    u = [config.hover_thrust() if problem.model == "altitude" else 0.0]
    T = problem.duration or min(max(2.0, lo), hi)
    return straight_line_guess(x0, xf, T, u_guess=u)


#: [m] the guess's route keeps this much more than the keep-out radii.
ROUTE_CLEARANCE = 0.2


def route_corners(problem) -> list:
    """[(x, y), ...] the corners of the shortest route start -> goal around
    the problem's keep-out cylinders (radius + ROUTE_CLEARANCE) when the
    straight line crosses one; [] when it crosses none (or no route
    exists)."""
    from drake_quad.planning.corridors import (Discs, segment_clearance,
                                               shortest_route)
    if not problem.cylinders:
        return []
    discs = Discs(np.array([c.center for c in problem.cylinders], float),
                  np.array([c.radius for c in problem.cylinders], float))
    a = (problem.start[8], problem.start[10])
    b = (problem.goal[8], problem.goal[10])
    if segment_clearance(a, b, discs) > 0.0:
        return []
    wp = shortest_route(a, b, Discs(discs.centers,
                                    discs.radii + ROUTE_CLEARANCE),
                        end_discs=discs)
    return [] if wp is None else [tuple(p) for p in wp[1:-1]]


def _flat_through(problem, config, corners, lo, hi):
    """Flat legs start -> corners -> goal (altitude and yaw linear along
    the way), the knots shared in proportion to the legs' lengths."""
    x0, xf = np.array(problem.start), np.array(problem.goal)
    xy = np.array([[x0[8], x0[10]], *corners, [xf[8], xf[10]]])
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(
        np.diff(xy, axis=0), axis=1))])
    S = problem.num_segments
    knots = [0]
    for c in cum[1:-1] / cum[-1]:
        knots.append(min(max(int(round(S * c)), knots[-1] + 1),
                         S - (len(cum) - 1 - len(knots))))
    knots.append(S)
    points = [x0]
    for (x, y), c in zip(corners, cum[1:-1] / cum[-1]):
        p = np.zeros(12)
        p[4] = x0[4] + c * (xf[4] - x0[4])
        p[6] = x0[6] + c * (xf[6] - x0[6])
        p[8], p[10] = x, y
        points.append(p)
    points.append(xf)
    return _flat_legs(problem, config, points, knots, lo, hi)


def _flat_with_waypoints(problem, config, lo, hi):
    """Flat legs start -> waypoint(s) -> goal, concatenated, each leg's
    duration in proportion to its share of the knots."""
    points, knots = [np.array(problem.start)], [0]
    for w in sorted(problem.waypoints, key=lambda w: w.knot):
        s = np.zeros(12)
        s[4] = problem.start[4]
        s[8], s[10], s[6] = w.position
        points.append(s)
        knots.append(w.knot)
    points.append(np.array(problem.goal))
    knots.append(problem.num_segments)
    return _flat_legs(problem, config, points, knots, lo, hi)


def _flat_legs(problem, config, points, knots, lo, hi):
    """Flat rest-to-rest legs between ``points`` at ``knots``,
    concatenated."""
    ts, Xs, Us, t0 = [], [], [], 0.0
    for a, b, ka, kb in zip(points[:-1], points[1:], knots[:-1], knots[1:]):
        frac = (kb - ka) / problem.num_segments
        xt, ut, T = flat_output_guess(
            a, b, config=config, num_knots=kb - ka + 1,
            duration_bounds=(lo * frac, hi * frac))
        last = kb == problem.num_segments
        for tau in np.linspace(0.0, T, kb - ka + 1)[:None if last else -1]:
            ts.append(t0 + tau)
            Xs.append(xt.value(tau).ravel())
            Us.append(ut.value(tau).ravel())
        t0 += T
    return (PiecewisePolynomial.FirstOrderHold(ts, np.array(Xs).T),
            PiecewisePolynomial.FirstOrderHold(ts, np.array(Us).T))
