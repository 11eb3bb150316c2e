"""The receding-horizon problem of the online planner (thesis Section 7.3:
trajectory optimisation online, obstacles as convex constraints, the
dynamics simplified to a double integrator), a convex second-order-cone
program for Drake's MathematicalProgram.

The model is :mod:`drake_quad.planning.horizon_model`'s (the double
integrator with drag, wind and the attitude lag), discretised exactly.

Constraints:

- start: p_0, v_0, f_0, f'_0 given (the plan's own state now); end at
  rest (v_N = 0, f_N = -w, f'_N = 0, u_N-1 = (-w, 0): holding against the
  wind): the vehicle can always stop inside the corridors it holds, so
  the previous plan shifted one step (at rest for the added step) is
  feasible again while the wind stays as it was;
- thrust and tilt: the commanded specific force is (u_xy, u_z + g); its
  tilt from the vertical is at most ``max_tilt`` when
  ``|u_xy| <= (u_z + g) tan(max_tilt)`` (a second-order cone: the body
  axis's tilt is bounded, not roll and pitch one by one), and u_z + g
  lies in [min, max] thrust acceleration; the cone is written on
  w_k <= min(g, u_z + g) (an auxiliary variable, two linear rows), so that
  a climb never buys a larger horizontal force (the cost would otherwise
  trade altitude for speed on a level leg). The vertical drag k v_z is left
  out (the transit legs are level; in a climb it makes the bound
  conservative, in a 1.5 m/s descent the flown tilt's tangent may exceed
  the bound by k v_z / g = 6 %). The flown specific force f is a weighted mean of
  past commands (the lag's impulse response is positive when it is not
  underdamped), so it stays inside the same cone (the Table 6.2 pitch
  gains give a damping ratio of 0.992: an overshoot of 2e-11);
- jerk: ``|u_k,i - u_k-1,i| <= max_jerk h`` per axis (``u_-1`` the command
  flown now);
- speed: v_xy inside the regular 16-gon inscribed in the circle of radius
  ``max_speed`` (linear rows: never faster, at least 98 % of it in every
  direction), with the same exact-penalty slack as the corridors (the
  lag leaves the first knots' velocity to the force already building),
  ``|v_z| <= max_climb_speed``, ``p_z >= min_altitude``;
- obstacles: segment k (knots k and k + 1) lies in one convex corridor
  {A p_xy <= b} (:mod:`drake_quad.planning.corridors`), each knot up to a
  slack sigma_k >= 0 (A p_xy - sigma_k <= b) that the cost charges
  ``corridor_penalty`` per metre: zero whenever the corridors can be kept
  (an exact penalty), and a plan even when a change the warm start did
  not foresee (a wind gust, a trunk seen late) leaves none that keeps
  them; a convex set holds
  the chord between two of its points, and the path between knots leaves
  the chord by at most |f| h^2 / 8 (4.5 mm at 3.6 m/s^2 and h = 0.1 s),
  which the corridors' margin covers.

Cost: sum_k w_p |p_k,xy - c_k,xy|^2 + w_z (p_k,z - c_k,z)^2 (c_k the
target of knot k) + w_a |u_k|^2 + w_j |u_k - u_k-1|^2 / h^2.

The program is built anew for each solve (a MathematicalProgram is not
run-time state of a system); the structure that does not change
(dynamics rows, cost Hessian, cone matrices) is computed once by
:class:`HorizonProblem`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import scipy.sparse
from pydrake.solvers import (ClarabelSolver, MathematicalProgram,
                             SolverOptions)

from drake_quad.planning.horizon_model import (HorizonSettings,
                                               plan_state_at,
                                               step_matrices, wind_response)


@dataclasses.dataclass(frozen=True)
class HorizonSolution:
    """One solve: the plan over the horizon and how the solver did."""
    p: np.ndarray                    # [m] (N + 1, 3)
    v: np.ndarray                    # [m/s] (N + 1, 3)
    f: np.ndarray                    # [m/s^2] (N + 1, 2) specific force xy
    df: np.ndarray                   # [m/s^3] (N + 1, 2) its rate
    u: np.ndarray                    # [m/s^2] (N, 3) commands
    slack: np.ndarray                # [m] (N,) corridor slack, knots 1..N
    success: bool
    status: str                      # Drake's SolutionResult name
    iterations: int
    cost: float
    build_time: float                # [s] wall time to build the program
    solve_time: float                # [s] wall time of the solver call
    cpu_time: float                  # [s] process CPU time of both


class HorizonProblem:
    """The fixed structure of the horizon program for ``settings``, and
    :meth:`solve` for one start, target set and corridor assignment."""

    def __init__(self, settings: HorizonSettings):
        settings.check()
        self.settings = s = settings
        N, h = s.steps, s.step
        self.N = N
        # Variable layout: p (N+1, 3), v (N+1, 3), f (N+1, 2), df (N+1, 2),
        # u (N, 3).
        sizes = (3 * (N + 1), 3 * (N + 1), 2 * (N + 1), 2 * (N + 1), 3 * N,
                 N, N, N)
        off = np.concatenate([[0], np.cumsum(sizes)])
        self.n_vars = int(off[-1])
        self._iw = off[5] + np.arange(N)
        # Corridor slack of knots 1..N (an exact penalty: zero whenever
        # the corridors can be kept).
        self._is = off[6] + np.arange(N)
        # Speed slack of knots 1..N: the lag leaves the first knots'
        # velocity to the specific force already building, which a wind
        # change the plan did not foresee may carry over the bound.
        self._isv = off[7] + np.arange(N)
        self._ip = off[0] + np.arange(sizes[0]).reshape(N + 1, 3)
        self._iv = off[1] + np.arange(sizes[1]).reshape(N + 1, 3)
        self._if = off[2] + np.arange(sizes[2]).reshape(N + 1, 2)
        self._idf = off[3] + np.arange(sizes[3]).reshape(N + 1, 2)
        self._iu = off[4] + np.arange(sizes[4]).reshape(N, 3)
        self.step_xy = [step_matrices(s.drag, lag, h)
                        for lag in (s.lag_x, s.lag_y)]
        rows, cols, vals = [], [], []
        r = 0
        # Rows of the horizontal p and v steps, per axis: their right-hand
        # side is the wind's response (wind_response) times w.
        self._wind_rows = ([], [])
        for k in range(N):
            for axis in (0, 1):
                self._wind_rows[axis].append((r, r + 1))
                Phi, Gam = self.step_xy[axis]
                now = (self._ip[k, axis], self._iv[k, axis],
                       self._if[k, axis], self._idf[k, axis])
                nxt = (self._ip[k + 1, axis], self._iv[k + 1, axis],
                       self._if[k + 1, axis], self._idf[k + 1, axis])
                for i in range(4):
                    rows += [r] * 6
                    cols += [nxt[i], *now, self._iu[k, axis]]
                    vals += [1.0, *(-Phi[i]), -Gam[i]]
                    r += 1
            # Vertical: the double integrator.
            pz, vz, uz = self._ip[:, 2], self._iv[:, 2], self._iu[k, 2]
            rows += [r] * 4 + [r + 1] * 3
            cols += [pz[k + 1], pz[k], vz[k], uz, vz[k + 1], vz[k], uz]
            vals += [1.0, -1.0, -h, -0.5 * h * h, 1.0, -1.0, -h]
            r += 2
        self._A_dyn = scipy.sparse.csc_matrix(
            (vals, (rows, cols)), shape=(r, self.n_vars))
        self._wind_p, self._wind_v = wind_response(s.drag, h)
        # Cost Hessian (0.5 z' H z + g' z).
        H = np.zeros((self.n_vars, self.n_vars))
        self._wp = np.array([s.position_weight, s.position_weight,
                             s.vertical_weight])
        wa = 2.0 * s.acceleration_weight
        wj = 2.0 * s.jerk_weight / (h * h)
        for i in range(3):
            idx = self._ip[1:, i]
            H[idx, idx] += 2.0 * self._wp[i]
        iu = self._iu
        H[iu.ravel(), iu.ravel()] += wa + wj        # own term of each diff
        for k in range(1, N):
            for i in range(3):
                a, b = iu[k, i], iu[k - 1, i]
                H[b, b] += wj
                H[a, b] -= wj
                H[b, a] -= wj
        self._H = np.asfortranarray(H)
        t = math.tan(s.max_tilt)
        # [t w, u_x, u_y] in the Lorentz cone, on (u_x, u_y, w).
        self._tilt_A = np.array([[0.0, 0.0, t], [1.0, 0.0, 0.0],
                                 [0.0, 1.0, 0.0]])
        self._tilt_b = np.zeros(3)
        # Linear rows that do not change: jerk (per axis), w <= u_z + g,
        # the speed polygon; the first jerk rows' bounds hold u_prev.
        rows, cols, vals, lo, hi = [], [], [], [], []

        def row(entries, lower, upper):
            r = len(lo)
            for c, v in entries:
                rows.append(r)
                cols.append(c)
                vals.append(v)
            lo.append(lower)
            hi.append(upper)

        J = s.max_jerk * h
        for k in range(N):
            for i in range(3):
                if k:
                    row(((iu[k, i], 1.0), (iu[k - 1, i], -1.0)), -J, J)
                else:
                    row(((iu[0, i], 1.0),), -J, J)   # + u_prev, per solve
        for k in range(N):
            row(((self._iw[k], 1.0), (iu[k, 2], -1.0)), -np.inf, s.gravity)
        M = 16
        ang = 2.0 * math.pi * np.arange(M) / M
        apothem = s.max_speed * math.cos(math.pi / M)
        for k in range(1, N + 1):
            for a in ang:
                row(((self._iv[k, 0], math.cos(a)),
                     (self._iv[k, 1], math.sin(a)),
                     (self._isv[k - 1], -1.0)), -np.inf, apothem)
        self._lin_A = scipy.sparse.csc_matrix(
            (vals, (rows, cols)), shape=(len(lo), self.n_vars))
        self._lin_lo, self._lin_hi = np.array(lo), np.array(hi)
        self._solver = ClarabelSolver()
        self._options = SolverOptions()

    # ------------------------------------------------------------ layout
    def pack(self, p, v, f, df, u) -> np.ndarray:
        """The decision vector of a plan (shapes as HorizonSolution's)."""
        z = np.empty(self.n_vars)
        z[self._ip], z[self._iv], z[self._if] = p, v, f
        z[self._idf], z[self._iu] = df, u
        z[self._iw] = np.minimum(self.settings.gravity,
                                 np.asarray(u)[:, 2] + self.settings.gravity)
        z[self._is] = 0.0
        z[self._isv] = 0.0
        return z

    def unpack(self, z):
        """(p, v, f, df, u) of a decision vector."""
        return (z[self._ip], z[self._iv], z[self._if], z[self._idf],
                z[self._iu])

    # ------------------------------------------------------------- solve
    def build(self, start, u_prev, targets, corridors, wind=(0.0, 0.0)):
        """The MathematicalProgram and its decision vector. ``start``:
        (p (3), v (3), f (2), df (2)); ``u_prev`` (3): the command flown
        now; ``targets``: (N, 3) target of knots 1..N; ``corridors``: N
        corridors (objects with ``A`` (m, 2) and ``b`` (m,): A p_xy <= b),
        that of segment k (knots k and k + 1); ``wind`` (2) [m/s^2]: the
        horizontal wind acceleration, held."""
        s, N = self.settings, self.N
        if len(corridors) != N or np.shape(targets) != (N, 3):
            raise ValueError(f"HorizonProblem.build: need {N} corridors and"
                             f" ({N}, 3) targets; got {len(corridors)} and "
                             f"{np.shape(targets)}")
        prog = MathematicalProgram()
        z = prog.NewContinuousVariables(self.n_vars, "z")
        beq = np.zeros(self._A_dyn.shape[0])
        for axis in (0, 1):
            rows = np.array(self._wind_rows[axis])
            beq[rows[:, 0]] = self._wind_p * wind[axis]
            beq[rows[:, 1]] = self._wind_v * wind[axis]
        prog.AddLinearEqualityConstraint(self._A_dyn, beq, z)
        for index, value in zip((self._ip, self._iv, self._if, self._idf),
                                start):
            value = np.asarray(value, float)
            prog.AddBoundingBoxConstraint(value, value, z[index[0]])
        zero2, zero3 = np.zeros(2), np.zeros(3)
        hold = -np.asarray(wind, float)
        prog.AddBoundingBoxConstraint(zero3, zero3, z[self._iv[N]])
        prog.AddBoundingBoxConstraint(hold, hold, z[self._if[N]])
        prog.AddBoundingBoxConstraint(zero2, zero2, z[self._idf[N]])
        u_end = np.array([hold[0], hold[1], 0.0])
        prog.AddBoundingBoxConstraint(u_end, u_end, z[self._iu[N - 1]])
        prog.AddBoundingBoxConstraint(
            np.full(N, s.min_thrust_acceleration - s.gravity),
            np.full(N, s.max_thrust_acceleration - s.gravity),
            z[self._iu[:, 2]])
        vz = z[self._iv[1:, 2]]
        prog.AddBoundingBoxConstraint(np.full(N, -s.max_climb_speed),
                                      np.full(N, s.max_climb_speed), vz)
        pz = z[self._ip[1:, 2]]
        prog.AddBoundingBoxConstraint(np.full(N, s.min_altitude),
                                      np.full(N, np.inf), pz)
        prog.AddBoundingBoxConstraint(np.full(N, -np.inf),
                                      np.full(N, s.gravity), z[self._iw])
        u_prev = np.asarray(u_prev, float)
        lo, hi = self._lin_lo.copy(), self._lin_hi.copy()
        lo[:3] += u_prev
        hi[:3] += u_prev
        prog.AddLinearConstraint(self._lin_A, lo, hi, z)
        for k in range(N):
            prog.AddLorentzConeConstraint(
                self._tilt_A, self._tilt_b,
                np.array([z[self._iu[k, 0]], z[self._iu[k, 1]],
                          z[self._iw[k]]]))
        # Corridor rows: knots k and k + 1 of segment k (a knot shared by
        # two segments in one corridor is written once; p_0 is fixed).
        rows, cols, vals, ub = [], [], [], []
        r = 0
        seen = set()
        for k, c in enumerate(corridors):
            for knot in (k, k + 1):
                if knot == 0 or (knot, id(c)) in seen:
                    continue
                seen.add((knot, id(c)))
                m = len(c.b)
                rows.append(np.repeat(np.arange(r, r + m), 3))
                cols.append(np.tile([*self._ip[knot, :2],
                                     self._is[knot - 1]], m))
                vals.append(np.column_stack([np.asarray(c.A, float),
                                             -np.ones(m)]).ravel())
                ub.append(np.asarray(c.b, float))
                r += m
        if r:
            Aq = scipy.sparse.csc_matrix(
                (np.concatenate(vals), (np.concatenate(rows),
                                        np.concatenate(cols))),
                shape=(r, self.n_vars))
            prog.AddLinearConstraint(Aq, np.full(r, -np.inf),
                                     np.concatenate(ub), z)
        prog.AddBoundingBoxConstraint(np.zeros(2 * N), np.full(2 * N, np.inf),
                                      np.concatenate([z[self._is],
                                                      z[self._isv]]))
        # Linear cost term of the targets, the command flown now and the
        # corridor slack.
        lin = np.zeros(self.n_vars)
        lin[self._is] = s.corridor_penalty
        lin[self._isv] = s.corridor_penalty
        lin[self._ip[1:]] = -2.0 * self._wp * np.asarray(targets, float)
        lin[self._iu[0]] = -2.0 * s.jerk_weight / (s.step ** 2) * u_prev
        prog.AddQuadraticCost(self._H, lin, z, is_convex=True)
        return prog, z

    def solve(self, start, u_prev, targets, corridors, guess=None,
              wind=(0.0, 0.0)) -> HorizonSolution:
        """Build and solve with Clarabel (``guess``: a decision vector,
        e.g. the last plan shifted; Clarabel, an interior-point method,
        starts from its own point and ignores it)."""
        c0, t0 = time.process_time(), time.perf_counter()
        prog, z = self.build(start, u_prev, targets, corridors, wind)
        t1 = time.perf_counter()
        result = self._solver.Solve(prog, guess, self._options)
        t2, c2 = time.perf_counter(), time.process_time()
        x = np.asarray(result.GetSolution(z), float)
        p, v, f, df, u = self.unpack(x)
        details = result.get_solver_details()
        return HorizonSolution(
            p=p.copy(), v=v.copy(), f=f.copy(), df=df.copy(), u=u.copy(),
            slack=np.maximum(x[self._is], 0.0), success=bool(result.is_success()),
            status=result.get_solution_result().name,
            iterations=int(getattr(details, "iterations", -1)),
            cost=float(result.get_optimal_cost()), build_time=t1 - t0,
            solve_time=t2 - t1, cpu_time=c2 - c0)

    def state_at(self, plan, tau: float, wind=(0.0, 0.0)):
        """:func:`~drake_quad.planning.horizon_model.plan_state_at` of this
        problem's settings."""
        return plan_state_at(self.settings, plan, tau, wind)


__all__ = ["HorizonProblem", "HorizonSolution"]
