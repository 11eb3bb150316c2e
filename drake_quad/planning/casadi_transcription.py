"""Hermite-Simpson collocation (thesis Section 4.4.5, Eq 4.92-4.94) on a
non-uniform mesh, solved by IPOPT with its exact Hessian through CasADi.

The right-hand side is Plant A's (or a channel's) one implementation,
:func:`drake_quad.planning.dynamics.plant_a_dynamics` /
:func:`channel_dynamics`, evaluated on Drake symbolic variables and
translated node by node into a CasADi expression (:func:`casadi_dynamics`;
the plant's scalar helpers dispatch on pydrake types, so CasADi symbols
cannot go through them directly).

Mesh: segment k has length h_k = T s_k with fixed fractions s (sum 1) and
the final time T a decision variable (or fixed). Compressed Hermite-Simpson
with the defect in Drake's derivative form (Eq 4.93)::

    x_c = (x_k + x_k+1)/2 + h_k/8 (f_k - f_k+1)
    d_k = 1.5 (x_k+1 - x_k)/h_k - (f_k + f_k+1)/4 - f(x_c, u_c) = 0

Transcriptions:

- ``"first_order_hold"`` (Drake's DirectCollocation NLP): u_c = (u_k +
  u_k+1)/2, cost by the trapezoidal rule on the knots;
- ``"thesis"``: u_c are decision variables (Eq 4.94) and the cost is
  Simpson's rule h_k/6 (L_k + 4 L_c + L_k+1) (Eq 4.92); the input between
  knots is the quadratic through u_k, u_c, u_k+1.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
from pydrake.symbolic import Expression, ExpressionKind as K
from pydrake.symbolic import MakeVectorContinuousVariable

from drake_quad.planning.constraints import (body_tilt_bound, input_rows,
                                             keep_out_rows, state_bounds)
from drake_quad.planning.dynamics import channel_dynamics, plant_a_dynamics
from drake_quad.planning.result import TrajectoryOptimizationError

IPOPT_OPTIONS = {"ipopt.tol": 1e-8, "ipopt.max_iter": 3000,
                 "ipopt.print_level": 0, "ipopt.sb": "yes",
                 "print_time": 0}
_UNARY = {K.Sin: ca.sin, K.Cos: ca.cos, K.Sqrt: ca.sqrt, K.Tan: ca.tan,
          K.Exp: ca.exp, K.Log: ca.log, K.Abs: ca.fabs, K.Asin: ca.asin,
          K.Acos: ca.acos, K.Atan: ca.atan}
_CACHE: dict = {}
# Build the NLP on MX with the dynamics Function mapped over the knots and
# midpoints (0.2 s to build for 75 knots) instead of expanding it to SX
# (1.2 s to build, the solve about twice as fast): across a refinement the
# build dominates.
EXPAND = False
# Re-solves after a refinement start next to the previous optimum: a small
# initial barrier parameter and bound push keep IPOPT there (measured on
# trajopt_full: 101 instead of 151 iterations over the three re-solves).
WARM = {"mu_init": 1e-4, "bound_push": 1e-6, "bound_frac": 1e-6}


def _to_casadi(e, env, memo):
    """Drake symbolic Expression -> CasADi SX (``env``: Variable id -> SX);
    shared subexpressions are translated once (``memo``)."""
    if not isinstance(e, Expression):
        e = Expression(e)
    kind = e.get_kind()
    if kind == K.Constant:
        return float(e.Evaluate())
    if kind == K.Var:
        return env[list(e.GetVariables())[0].get_id()]
    key = e.to_string()
    if key in memo:
        return memo[key]
    _, args = e.Unapply()
    a = [float(x) if isinstance(x, (int, float)) else
         _to_casadi(x, env, memo) for x in args]
    if kind == K.Add:
        out = sum(a[1:], a[0])
    elif kind == K.Mul:
        out = a[0]
        for v in a[1:]:
            out = out * v
    elif kind in _UNARY:
        out = _UNARY[kind](a[0])
    elif kind == K.Div:
        out = a[0] / a[1]
    elif kind == K.Pow:
        out = a[0] ** a[1]
    else:
        raise ValueError(f"no CasADi translation for the expression kind "
                         f"{kind}")
    memo[key] = out
    return out


def casadi_dynamics(model: str, config, drag: float = 0.0) -> ca.Function:
    """f(x, u) of ``model`` ("plant_a" or a channel) as a CasADi Function,
    translated from the Drake symbolic expressions of the plant's one
    implementation of the equations (``drag``: plant_a_dynamics')."""
    key = (model, tuple(config.parameter_vector()), float(drag))
    if key in _CACHE:
        return _CACHE[key]
    n, m = (12, 4) if model == "plant_a" else (2, 1)
    xv = MakeVectorContinuousVariable(n, "x")
    uv = MakeVectorContinuousVariable(m, "u")
    f = (plant_a_dynamics(xv, uv, config, drag=drag) if model == "plant_a"
         else channel_dynamics(model, xv, uv, config))
    xs, us = ca.SX.sym("x", n), ca.SX.sym("u", m)
    env = {v.get_id(): xs[i] for i, v in enumerate(xv)}
    env.update({v.get_id(): us[i] for i, v in enumerate(uv)})
    memo = {}
    fn = ca.Function("f", [xs, us],
                     [ca.vertcat(*[_to_casadi(e, env, memo) for e in f])])
    _CACHE[key] = fn
    return fn


def solver_description() -> str:
    return (f"IPOPT through CasADi {ca.__version__} (exact Hessian of the "
            f"Lagrangian by algorithmic differentiation, MUMPS)")


def solve_on_mesh(problem, config, mesh, T0, Xg, Ug, Ucg, *,
                  transcription: str, solver_options=None,
                  warm: bool = False) -> dict:
    """Solve ``problem`` on the segment fractions ``mesh`` from the knot
    guess (T0, Xg (n, N), Ug (m, N), Ucg (m, S) midpoint inputs).

    Returns a dict: T, X, U, Uc (midpoint inputs actually used), F (knot
    derivatives), cost, status, iterations, build_time, solve_time.
    Raises TrajectoryOptimizationError naming IPOPT's status and the
    violated constraints.
    """
    t_build = time.perf_counter()
    n, m = problem.num_states, problem.num_inputs
    N, S = problem.num_knots, problem.num_segments
    f = casadi_dynamics(problem.model, config, problem.drag)
    thesis = transcription == "thesis"
    T = ca.MX.sym("T")
    X = ca.MX.sym("X", n, N)
    U = ca.MX.sym("U", m, N)
    Uc_var = ca.MX.sym("Uc", m, S) if thesis else None
    h = T * ca.DM(np.asarray(mesh, float)).T   # (1, S) segment lengths
    H = ca.repmat(h, n, 1)
    F = f.map(N)(X, U)
    Xc = 0.5 * (X[:, :-1] + X[:, 1:]) + H / 8 * (F[:, :-1] - F[:, 1:])
    Uc = Uc_var if thesis else 0.5 * (U[:, :-1] + U[:, 1:])
    defect = 1.5 * (X[:, 1:] - X[:, :-1]) / H \
        - 0.25 * (F[:, :-1] + F[:, 1:]) - f.map(S)(Xc, Uc)
    L = ca.sum1(U ** 2) + 1.0                  # (1, N), Eq 4.96
    if thesis:                                 # Eq 4.92, Simpson
        cost = ca.sum2(h / 6 * (L[:, :-1] + 4 * (ca.sum1(Uc ** 2) + 1.0)
                                + L[:, 1:]))
    else:                                      # trapezoid, as Drake's
        cost = ca.sum2(h / 2 * (L[:, :-1] + L[:, 1:]))
    # Constraints: defects, input rows at knots (and midpoints), keep-out.
    A, alo, ahi, alabel = input_rows(problem, config)
    g, lbg, ubg, labels = [ca.vec(defect)], [np.zeros(n * S)], \
        [np.zeros(n * S)], [f"Hermite-Simpson defect (segment {k})"
                            for k in range(S) for _ in range(n)]
    samples = [("knot", U)] + ([("midpoint", Uc_var)] if thesis else [])
    for where, V in samples:
        cols = V.shape[1]
        g.append(ca.vec(ca.mtimes(ca.DM(A), V)))
        lbg.append(np.tile(alo, cols))
        ubg.append(np.tile(ahi, cols))
        labels += [f"{alabel} ({where} {k})" for k in range(cols)
                   for _ in range(len(alo))]
    c_tilt = body_tilt_bound(problem)
    if c_tilt is not None:
        g.append(ca.vec(ca.cos(X[0, :]) * ca.cos(X[2, :])))
        lbg.append(np.full(N, c_tilt))
        ubg.append(np.ones(N))
        labels += [f"body-axis tilt (knot {k})" for k in range(N)]
    for k, a, b, label in keep_out_rows(problem, Xg):
        g.append(ca.mtimes(ca.DM(a).T, X[:, k]))
        lbg.append([b])
        ubg.append([np.inf])
        labels.append(label)
    xlo, xhi = state_bounds(problem, Xg)
    lo, hi = problem.duration_bounds
    if problem.duration is not None:
        lo = hi = problem.duration
    parts = [T, ca.vec(X), ca.vec(U)] + ([ca.vec(Uc_var)] if thesis else [])
    z = ca.vertcat(*parts)
    free = np.full(m * N + (m * S if thesis else 0), np.inf)
    lbz = np.concatenate([[lo], xlo.ravel("F"), -free])
    ubz = np.concatenate([[hi], xhi.ravel("F"), free])
    z0 = np.concatenate([[min(max(T0, lo), hi)], Xg.ravel("F"),
                         Ug.ravel("F")]
                        + ([Ucg.ravel("F")] if thesis else []))
    nlp = {"x": z, "f": cost, "g": ca.vertcat(*g)}
    opts = dict(IPOPT_OPTIONS)
    if warm:
        opts.update({f"ipopt.{k}": v for k, v in WARM.items()})
    opts.update({f"ipopt.{k}": v for k, v in (solver_options or {}).items()})
    solver = ca.nlpsol("hermite_simpson", "ipopt", nlp,
                       {**opts, "expand": EXPAND})
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    build_time = time.perf_counter() - t_build
    t0 = time.perf_counter()
    sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg)
    solve_time = time.perf_counter() - t0
    stats = solver.stats()
    status = stats["return_status"]
    zs = np.asarray(sol["x"]).ravel()
    if not stats["success"]:
        gv = np.asarray(sol["g"]).ravel()
        bad = [labels[i] for i in np.flatnonzero(
            (gv < lbg - 1e-5) | (gv > ubg + 1e-5))]
        bad = list(dict.fromkeys(bad))
        raise TrajectoryOptimizationError(
            f"trajectory optimisation failed: IPOPT (CasADi) returned "
            f"{status} after {stats['iter_count']} iterations; violated "
            f"constraints: {bad[:20] if bad else 'none reported'}"
            f"{' ...' if len(bad) > 20 else ''}",
            solver="casadi_ipopt", status=status, infeasible=bad)
    Ts = float(zs[0])
    Xs = zs[1:1 + n * N].reshape((n, N), order="F")
    Us = zs[1 + n * N:1 + (n + m) * N].reshape((m, N), order="F")
    Ucs = (zs[1 + (n + m) * N:].reshape((m, S), order="F") if thesis
           else 0.5 * (Us[:, :-1] + Us[:, 1:]))
    Fs = np.asarray(f.map(N)(Xs, Us))
    return {"T": Ts, "X": Xs, "U": Us, "Uc": Ucs, "F": Fs,
            "cost": float(sol["f"]), "status": status,
            "iterations": int(stats["iter_count"]),
            "build_time": build_time, "solve_time": solve_time}
