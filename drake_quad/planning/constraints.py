"""The constraints of a :class:`TrajectoryProblem` as plain arrays, written
once and handed to every transcription (CasADi and Drake's
DirectCollocation):

- :func:`state_bounds` : (n, N) lower/upper state bounds per knot (start
  and goal, altitude above the skids, tilt, waypoints, keep-out boxes);
- :func:`keep_out_rows` : linear half-space rows ``a . x_k >= b`` that keep
  each knot outside a vertical keep-out cylinder, on the side the initial
  guess passes it;
- :func:`input_rows` : ``lo <= A u <= hi`` at every input sample (rotor
  limits through the mixer, Eq 3.7, or the channel's input interval);
- :func:`body_tilt_bound` : with ``tilt_bound = "body_axis"`` the lower
  bound cos(max_tilt) of cos(phi_k) cos(theta_k) at every knot: the body z
  axis tilts at most max_tilt from the vertical (the per-axis box bounds
  alone let a diagonal leg tilt it to acos(cos^2 max_tilt)).
"""

from __future__ import annotations

import math

import numpy as np

from drake_quad.planning.dynamics import CHANNELS
from drake_quad.planning.problem import TrajectoryProblem
from drake_quad.planning.result import TrajectoryOptimizationError
from drake_quad.plants.mixer import mixer_matrix
from drake_quad.plants.quadrotor import PlantConfig

# State indices of the world position (x, y, z) and attitude (phi, theta,
# psi) in the thesis's 12-state order.
POSITION_ROWS = (8, 10, 6)
ATTITUDE_ROWS = (0, 2, 4)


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


def input_rows(problem: TrajectoryProblem, config: PlantConfig):
    """(A (r, m), lo (r,), hi (r,), label): lo <= A u <= hi."""
    if problem.model == "plant_a":
        Minv, w2 = rotor_limit_matrix(config)
        return (Minv, np.zeros(4),
                np.full(4, w2 * problem.rotor_limit_fraction),
                "rotor speed^2 within [0, fraction W_max^2]")
    lo, hi = channel_input_bounds(problem.model, config,
                                  problem.rotor_limit_fraction)
    return np.eye(1), np.array([lo]), np.array([hi]), "input within rotor limits"


def state_bounds(problem: TrajectoryProblem, x_guess_knots):
    """(lo, hi), each (n, N): every bound-type constraint of ``problem``
    intersected; keep-out boxes become a bound on the axis of the face the
    guess is deepest outside of. Raises TrajectoryOptimizationError if the
    bounds contradict each other."""
    n, N = problem.num_states, problem.num_knots
    lo = np.full((n, N), -np.inf)
    hi = np.full((n, N), np.inf)

    def fix(i, k, v):
        lo[i, k] = max(lo[i, k], v)
        hi[i, k] = min(hi[i, k], v)

    if problem.model in ("plant_a", "altitude"):
        lo[6 if problem.model == "plant_a" else 0] = problem.min_altitude
    tilt = (0, 2) if problem.model == "plant_a" else (
        (0,) if problem.model in ("roll", "pitch") else ())
    for i in tilt:
        lo[i], hi[i] = -problem.max_tilt, problem.max_tilt
    for i in range(n):
        fix(i, 0, problem.start[i])
        fix(i, N - 1, problem.goal[i])
    for w in problem.waypoints:
        for i, v in zip(POSITION_ROWS, w.position):
            fix(i, w.knot, v)
        if w.at_rest:
            for i in (1, 3, 5, 7, 9, 11):
                fix(i, w.knot, 0.0)
    for box in problem.boxes:
        blo, bhi = np.array(box.lower), np.array(box.upper)
        for k in range(N):
            pg = x_guess_knots[list(POSITION_ROWS), k]
            face = int(np.argmax(np.concatenate([blo - pg, pg - bhi])))
            axis = face % 3
            i = POSITION_ROWS[axis]
            if face < 3:
                hi[i, k] = min(hi[i, k], blo[axis])
            else:
                lo[i, k] = max(lo[i, k], bhi[axis])
    if np.any(lo > hi):
        raise TrajectoryOptimizationError(
            "trajectory optimisation: contradictory bounds (start/goal/"
            "waypoints against altitude, tilt or boxes)", solver="none",
            status="contradictory bounds", infeasible=[])
    return lo, hi


def body_tilt_bound(problem: TrajectoryProblem):
    """cos(max_tilt), the lower bound of cos(phi) cos(theta) at every knot,
    or None when the tilt is bounded per axis only (or the model has no
    roll and pitch)."""
    if problem.model != "plant_a" or problem.tilt_bound != "body_axis":
        return None
    return math.cos(problem.max_tilt)


def tilt_of(x) -> float:
    """[rad] The body axis's tilt from the vertical of a 12-state (or of
    (12, N) knots: an array): acos(cos phi cos theta)."""
    return np.arccos(np.clip(np.cos(np.asarray(x)[0]) * np.cos(
        np.asarray(x)[2]), -1.0, 1.0))


def half_space(center, p_guess, radius, direction_hint):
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


def keep_out_rows(problem: TrajectoryProblem, x_guess_knots):
    """[(knot, a (n,), b, label)]: a . x_knot >= b keeps the knot outside a
    cylinder, n . (p - c) >= r with n the guess-side normal. The first and
    last knots, fixed at the start and the goal, get none (a re-plan may
    start next to a cylinder, on the far side of the guess's half-space)."""
    rows = []
    if not problem.cylinders:
        return rows
    travel = (np.array([problem.goal[8], problem.goal[10]])
              - np.array([problem.start[8], problem.start[10]]))
    for j, cyl in enumerate(problem.cylinders):
        for k in range(1, problem.num_knots - 1):
            nvec = half_space(cyl.center, x_guess_knots[[8, 10], k],
                              cyl.radius, travel)
            a = np.zeros(problem.num_states)
            a[8], a[10] = nvec
            rows.append((k, a, cyl.radius + float(nvec @ np.asarray(
                cyl.center)), f"cylinder {j} keep-out (knot {k})"))
    return rows
