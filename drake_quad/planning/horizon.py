"""The receding-horizon problem of the online planner (thesis Section 7.3:
trajectory optimisation online, obstacles as convex constraints, the
dynamics simplified to a double integrator), a convex second-order-cone
program for Drake's MathematicalProgram.

The model, per world axis, over N steps of h seconds (inputs held over a
step, discretised exactly with the matrix exponential):

- vertical: the double integrator p_z' = v_z, v_z' = u_z (the altitude
  law of the flight controller turns a commanded vertical acceleration
  into thrust at once, drag included);
- horizontal: p' = v, v' = f - k v + w, where f is the horizontal
  specific force of the thrust, k the translational drag per unit mass
  (Eq 3.18) and w the wind's acceleration (Eq 3.26, the flight
  controller knows it, Section 4.2.5), held at its value now over the
  horizon; f follows the commanded one, u, through the attitude loop:
  f'' = c0 (u - f) - c1 f' (the backstepping attitude error dynamics
  s^2 + (pa + pb) s + (1 + pa pb) with a set-point tilt of zero rate,
  thesis Eq 4.18-4.22: c1 = pa + pb, c0 = 1 + pa pb). With c0 = c1 = 0
  the lag is off and f = u exactly (a double integrator with drag).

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
- jerk: ``|u_k,i - u_k-1,i| <= max_jerk h`` per axis (u_-1 the command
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
import functools
import math
import time

import numpy as np
import scipy.linalg
import scipy.sparse
from pydrake.solvers import (ClarabelSolver, MathematicalProgram,
                             SolverOptions)

from drake_quad.scenario.checks import check_int, check_range

GRAVITY = 9.81


@dataclasses.dataclass(frozen=True, kw_only=True)
class HorizonSettings:
    """The receding-horizon problem's constants."""
    # [s] knot spacing h, which is also the re-plan period (the last plan
    # shifted one knot is then the next problem's warm start).
    step: float = 0.1
    # [-] steps N over the horizon (N h = 2.5 s: more than the 0.9 s a
    # 3 m/s cruise needs to stop at the 20 deg tilt bound).
    steps: int = 25
    # [rad] bound on the body axis's tilt from the vertical (the position
    # loop's 20 deg of thesis Section 4.2.4).
    max_tilt: float = math.radians(20.0)
    # [1/s] translational drag per unit mass (Table 6.1 row 4: 0.3729 for
    # Plant B; 0: none).
    drag: float = 0.0
    # Attitude lag f'' = c0 (u - f) - c1 f' on world x and y: (c1 [1/s],
    # c0 [1/s^2]) each; (0, 0): no lag.
    lag_x: tuple = (0.0, 0.0)
    lag_y: tuple = (0.0, 0.0)
    # [m/s^2] bounds on the vertical specific force u_z + k v_z + g (0.6 g
    # .. 1.3 g; the rotors give about 2.4 g at the 90 % rotor limit of the
    # campaigns with the capsule on board).
    min_thrust_acceleration: float = 0.6 * GRAVITY
    max_thrust_acceleration: float = 1.3 * GRAVITY
    # [m/s^3] bound on the change of the command per second.
    max_jerk: float = 20.0
    # [m/s] horizontal speed bound (the mission's cruise speed).
    max_speed: float = 3.0
    # [m/s] vertical speed bound (the mission's climb speed).
    max_climb_speed: float = 1.5
    # [m] lowest planned altitude.
    min_altitude: float = 1.0
    # Weights: [1/m^2] horizontal and vertical position error to each
    # knot's target, [s^4/m^2] command, [s^6/m^2] jerk (command change per
    # step / h). The vertical one is higher: a climb would buy horizontal
    # acceleration inside the tilt cone (u_z + g larger) at the price of
    # an altitude excursion the leg does not want.
    position_weight: float = 1.0
    vertical_weight: float = 10.0
    # [1/m] cost per metre a knot leaves its corridor (an exact penalty:
    # far above the largest pull of the targets, 2 w_p |p - c| < 200 for
    # a target 100 m away, so a knot leaves only when no plan keeps them
    # all in; the solve then still gives a plan, the least outside).
    corridor_penalty: float = 1e4
    acceleration_weight: float = 0.05
    jerk_weight: float = 0.01
    gravity: float = GRAVITY

    def check(self, path: str = "horizon") -> None:
        """Raises ValueError naming the first bad field under ``path``."""
        check_range(f"{path}.step", self.step, 0.01, 1.0, unit="s")
        check_int(f"{path}.steps", self.steps, 3, 200)
        check_range(f"{path}.max_tilt", self.max_tilt, 0.0, math.radians(60),
                    lo_open=True, unit="rad")
        check_range(f"{path}.drag", self.drag, 0.0, 10.0, unit="1/s")
        for name in ("lag_x", "lag_y"):
            lag = getattr(self, name)
            if len(lag) != 2:
                raise ValueError(f"{path}.{name} = {lag!r}; allowed: "
                                 "(c1, c0)")
            check_range(f"{path}.{name}[0]", lag[0], 0.0, 1e3, unit="1/s")
            check_range(f"{path}.{name}[1]", lag[1], 0.0, 1e5,
                        unit="1/s^2")
            if (lag[1] > 0.0) != (lag[0] > 0.0) or \
                    lag[0] * lag[0] < 4.0 * 0.81 * lag[1]:
                raise ValueError(f"{path}.{name} = {lag!r}; allowed: "
                                 "(0, 0) or c1 >= 2 (0.9) sqrt(c0) > 0 (a "
                                 "damping ratio of at least 0.9)")
        check_range(f"{path}.min_thrust_acceleration",
                    self.min_thrust_acceleration, 0.0, self.gravity,
                    lo_open=True, unit="m/s^2")
        check_range(f"{path}.max_thrust_acceleration",
                    self.max_thrust_acceleration, self.gravity,
                    5.0 * self.gravity, lo_open=True, unit="m/s^2")
        check_range(f"{path}.max_jerk", self.max_jerk, 0.0, 1000.0,
                    lo_open=True, unit="m/s^3")
        check_range(f"{path}.max_speed", self.max_speed, 0.0, 30.0,
                    lo_open=True, unit="m/s")
        check_range(f"{path}.max_climb_speed", self.max_climb_speed, 0.0,
                    10.0, lo_open=True, unit="m/s")
        check_range(f"{path}.min_altitude", self.min_altitude, 0.0, 100.0,
                    unit="m")
        for name in ("position_weight", "vertical_weight",
                     "acceleration_weight", "jerk_weight"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0, 1e4)
        check_range(f"{path}.corridor_penalty", self.corridor_penalty, 1.0,
                    1e7, unit="1/m")
        if self.position_weight <= 0.0 or self.vertical_weight <= 0.0:
            raise ValueError(f"{path}.position_weight and vertical_weight "
                             "must be > 0")


def axis_model(drag: float, lag) -> tuple:
    """(A (4, 4), B (4,)) of one horizontal axis, state (p, v, f, f'),
    input u: p' = v, v' = f - k v, f'' = c0 (u - f) - c1 f'. Without a lag
    (c0 = 0) f follows u at once: the model is then (p, v) with v' = u - k v
    padded with f = u, f' = 0 (see :func:`step_matrices`)."""
    c1, c0 = lag
    A = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, -drag, 1.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -c0, -c1]])
    return A, np.array([0.0, 0.0, 0.0, c0])


def wind_response(drag: float, tau: float) -> tuple:
    """(p, v) after ``tau`` seconds of a unit wind acceleration from rest
    (v' = -k v + 1): v = (1 - e^-k tau) / k, p = (tau - v) / k; tau^2 / 2
    and tau without drag."""
    if drag <= 0.0:
        return 0.5 * tau * tau, tau
    v = -math.expm1(-drag * tau) / drag
    return (tau - v) / drag, v


def step_matrices(drag: float, lag, tau: float):
    """(Phi (4, 4), Gamma (4,)), read-only: the horizontal state (p, v, f,
    f') after ``tau`` seconds of a held input u is Phi s + Gamma u. Without
    a lag the f, f' rows give f = u, f' = 0. A pure function of its
    arguments, kept for the last 256 (the planner's output asks for the
    same few tau, the flight controller's sample times, at every tick)."""
    return _step_matrices(float(drag), tuple(float(c) for c in lag),
                          round(float(tau), 9))


@functools.lru_cache(maxsize=256)
def _step_matrices(drag: float, lag: tuple, tau: float):
    c1, c0 = lag
    if c0 > 0.0:
        A, B = axis_model(drag, lag)
    else:
        A = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, -drag, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
        B = np.array([0.0, 1.0, 0.0, 0.0])
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = A, B
    E = scipy.linalg.expm(M * tau)
    Phi, Gamma = E[:4, :4], E[:4, 4].copy()
    if not c0 > 0.0:
        Phi[2:, :] = 0.0
        Gamma[2:] = (1.0, 0.0)
    Phi.setflags(write=False)
    Gamma.setflags(write=False)
    return Phi, Gamma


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
        self._n_plan = int(off[-2])       # the plan's own variables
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
        """(p (3), v (3), f (2), df (2), u (3)) of ``plan`` (p, v, f, df,
        u as in HorizonSolution, made with ``wind``) ``tau`` [s] after its
        first knot, exactly (held commands; at rest after the last
        knot)."""
        p, v, f, df, u = plan
        N, h = self.N, self.settings.step
        k = int(math.floor(tau / h + 1e-9))
        if k >= N:
            w = np.asarray(wind, float)
            return p[-1].copy(), np.zeros(3), -w, np.zeros(2), \
                np.array([-w[0], -w[1], 0.0])
        k = max(k, 0)
        s = tau - k * h
        pk, vk, uk = p[k], v[k], u[k]
        P, V = np.empty(3), np.empty(3)
        F, DF = np.empty(2), np.empty(2)
        for axis in (0, 1):
            lag = (self.settings.lag_x, self.settings.lag_y)[axis]
            Phi, Gam = step_matrices(self.settings.drag, lag, s)
            x = Phi @ np.array([pk[axis], vk[axis], f[k, axis],
                                df[k, axis]]) + Gam * uk[axis]
            wp, wv = wind_response(self.settings.drag, s)
            x[0] += wp * wind[axis]
            x[1] += wv * wind[axis]
            P[axis], V[axis], F[axis], DF[axis] = x
        P[2] = pk[2] + vk[2] * s + 0.5 * uk[2] * s * s
        V[2] = vk[2] + uk[2] * s
        return P, V, F, DF, uk.copy()


def shifted(p, v, f, df, u, wind=(0.0, 0.0)):
    """A plan shifted one knot: knots 1..N, then one more step at rest at
    the last knot, holding against ``wind`` (the warm start that the next
    problem admits)."""
    w = np.asarray(wind, float)
    return (np.vstack([p[1:], p[-1:]]), np.vstack([v[1:], np.zeros((1, 3))]),
            np.vstack([f[1:], -w[None]]),
            np.vstack([df[1:], np.zeros((1, 2))]),
            np.vstack([u[1:], [[-w[0], -w[1], 0.0]]]))


__all__ = ["GRAVITY", "HorizonProblem", "HorizonSettings",
           "HorizonSolution", "axis_model", "shifted", "step_matrices",
           "wind_response"]
