"""The online planner's model (thesis Section 7.3: the dynamics simplified
to a double integrator), its constants and its exact discretisation.

Per world axis, with the input held over a step:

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

:func:`step_matrices` and :func:`wind_response` give a step exactly
(matrix exponential, closed form); :func:`plan_state_at` evaluates a plan
between its knots; :func:`shifted` is a plan one knot on (the warm start).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import scipy.linalg

from drake_quad.checks.ranges import check_int, check_range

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


def plan_state_at(settings, plan, tau: float, wind=(0.0, 0.0)):
    """(p (3), v (3), f (2), df (2), u (3)) of ``plan`` (p (N+1, 3), v,
    f (N+1, 2), df, u (N, 3), made with ``settings`` and ``wind``)
    ``tau`` [s] after its first knot, exactly (held commands; at rest
    after the last knot)."""
    p, v, f, df, u = plan
    N, h = len(u), settings.step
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
        lag = (settings.lag_x, settings.lag_y)[axis]
        Phi, Gam = step_matrices(settings.drag, lag, s)
        x = Phi @ np.array([pk[axis], vk[axis], f[k, axis],
                            df[k, axis]]) + Gam * uk[axis]
        wp, wv = wind_response(settings.drag, s)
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


__all__ = ["GRAVITY", "HorizonSettings", "axis_model", "plan_state_at",
           "shifted", "step_matrices", "wind_response"]
