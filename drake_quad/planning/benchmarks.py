"""Speed of the 12-state, 51-knot, free-time problem (issue 4, section 4).

The project's default path (:func:`solve_trajectory`: solver "auto", i.e.
the exact-Hessian interior-point method of
:mod:`drake_quad.planning.interior_point` on the vectorised
Hermite-Simpson NLP of :mod:`drake_quad.planning.newton`, flat-output
guess), the same solver from the straight-line guess, and the IPOPT/SNOPT
paths (vectorised and Drake's DirectCollocation), against the same
Hermite-Simpson transcription written by hand in CasADi + IPOPT (exact
Hessian, MUMPS) from the straight-line guess. Both use Drake's
DirectCollocation conventions (compressed Hermite-Simpson, first-order-hold
input, trapezoidal running cost, equal segments) and the same right-hand
side: the CasADi expressions are translated from the Drake symbolic
expressions of :func:`plant_a_dynamics`, so the equations exist once.
CasADi is an optional extra ([bench]); only this module imports it.
"""

from __future__ import annotations

import time

import numpy as np

from drake_quad.planning.collocation import (DEFAULT_SOLVER,
                                             rotor_limit_matrix,
                                             solve_trajectory)
from drake_quad.planning.problem import TrajectoryProblem
from drake_quad.plants.quadrotor import PlantConfig, hover_state


def benchmark_problem() -> TrajectoryProblem:
    """Hover at 1 m -> rest at the survey point (5, 5, 5) m, free time."""
    return TrajectoryProblem(
        model="plant_a", start=tuple(hover_state(1.0)),
        goal=tuple(hover_state(5.0, 5.0, 5.0)), num_segments=50,
        duration_bounds=(1.0, 25.0))


def _to_casadi(e, env, ca):
    """Drake symbolic Expression -> CasADi SX (``env``: Variable id -> SX)."""
    from pydrake.symbolic import Expression, ExpressionKind as K
    if not isinstance(e, Expression):
        e = Expression(e)
    kind = e.get_kind()
    if kind == K.Constant:
        return float(e.Evaluate())
    if kind == K.Var:
        return env[list(e.GetVariables())[0].get_id()]
    _, args = e.Unapply()
    a = [(float(x) if isinstance(x, (int, float)) else
          _to_casadi(x, env, ca)) for x in args]
    if kind == K.Add:
        return sum(a[1:], a[0])
    if kind == K.Mul:
        out = a[0]
        for v in a[1:]:
            out = out * v
        return out
    unary = {K.Sin: ca.sin, K.Cos: ca.cos, K.Sqrt: ca.sqrt, K.Tan: ca.tan,
             K.Exp: ca.exp, K.Log: ca.log, K.Abs: ca.fabs,
             K.Asin: ca.asin, K.Acos: ca.acos, K.Atan: ca.atan}
    if kind in unary:
        return unary[kind](a[0])
    if kind == K.Div:
        return a[0] / a[1]
    if kind == K.Pow:
        return a[0] ** a[1]
    raise NotImplementedError(f"no CasADi translation for {kind}")


def casadi_hermite_simpson(problem: TrajectoryProblem,
                           config: PlantConfig | None = None) -> dict:
    """Hand-written Hermite-Simpson + IPOPT (CasADi), straight-line guess.

    Bounds as the project's: fixed start/goal, rotor limits through Eq 3.7,
    altitude >= min_altitude, |roll|, |pitch| <= max_tilt, T in
    duration_bounds. (No waypoints/obstacles: the benchmark has none.)
    """
    import casadi as ca
    from pydrake.symbolic import MakeVectorContinuousVariable

    from drake_quad.planning.dynamics import plant_a_dynamics
    config = PlantConfig(model="A", ground_contact=False) \
        if config is None else config
    t0 = time.perf_counter()
    xv = MakeVectorContinuousVariable(12, "x")
    uv = MakeVectorContinuousVariable(4, "u")
    f_sym = plant_a_dynamics(xv, uv, config)
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", 4)
    env = {v.get_id(): xs[i] for i, v in enumerate(xv)}
    env.update({v.get_id(): us[i] for i, v in enumerate(uv)})
    f = ca.Function("f", [xs, us],
                    [ca.vertcat(*[_to_casadi(e, env, ca) for e in f_sym])])
    N = problem.num_knots
    X, U, T = ca.MX.sym("X", 12, N), ca.MX.sym("U", 4, N), ca.MX.sym("T")
    h = T / (N - 1)
    F = f.map(N)(X, U)
    Xc = 0.5 * (X[:, :-1] + X[:, 1:]) + h / 8 * (F[:, :-1] - F[:, 1:])
    Fc = f.map(N - 1)(Xc, 0.5 * (U[:, :-1] + U[:, 1:]))
    defect = -1.5 * (X[:, :-1] - X[:, 1:]) / h \
        - 0.25 * (F[:, :-1] + F[:, 1:]) - Fc
    Minv, w2 = rotor_limit_matrix(config)
    w2 *= problem.rotor_limit_fraction
    g = ca.vertcat(ca.vec(defect), ca.vec(ca.mtimes(ca.DM(Minv), U)))
    L = ca.sum1(U ** 2).T + 1.0
    J = h / 2 * ca.sum1(L[:-1] + L[1:])
    z = ca.vertcat(ca.vec(X), ca.vec(U), T)
    lbx, ubx = -np.inf * np.ones((12, N)), np.inf * np.ones((12, N))
    lbx[6, :] = problem.min_altitude
    for i in (0, 2):
        lbx[i, :], ubx[i, :] = -problem.max_tilt, problem.max_tilt
    lbx[:, 0] = ubx[:, 0] = problem.start
    lbx[:, -1] = ubx[:, -1] = problem.goal
    lo, hi = problem.duration_bounds
    lbz = np.concatenate([lbx.ravel("F"), -np.inf * np.ones(4 * N), [lo]])
    ubz = np.concatenate([ubx.ravel("F"), np.inf * np.ones(4 * N), [hi]])
    lbg = np.zeros(12 * (N - 1) + 4 * N)
    ubg = np.concatenate([np.zeros(12 * (N - 1)), w2 * np.ones(4 * N)])
    solver = ca.nlpsol("hs", "ipopt", {"x": z, "f": J, "g": g},
                       {"ipopt.print_level": 0, "print_time": 0,
                        "ipopt.sb": "yes", "ipopt.tol": 1e-8})
    # Straight-line guess, inputs at hover, T = 4 s (as the project's).
    x0, xf = np.array(problem.start), np.array(problem.goal)
    Xg = np.column_stack([x0 + (xf - x0) * s for s in np.linspace(0, 1, N)])
    Ug = np.tile([[config.hover_thrust()], [0.0], [0.0], [0.0]], (1, N))
    zg = np.concatenate([Xg.ravel("F"), Ug.ravel("F"), [4.0]])
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol = solver(x0=zg, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg)
    solve = time.perf_counter() - t1
    st = solver.stats()
    return {"status": st["return_status"], "success": st["success"],
            "iterations": st["iter_count"], "cost": float(sol["f"]),
            "final_time": float(sol["x"][-1]), "solve_time": solve,
            "build_time": build}


def _timed(**kwargs):
    """(wall time of build + solve, result or the error's text). The
    generated dynamics/Hessian code is dropped first, so every project
    figure includes generating it (as CasADi's includes building its
    expression graph); module imports are excluded on both sides."""
    from drake_quad.planning import vectorised
    vectorised._CACHE.clear()
    vectorised._HCACHE.clear()
    t0 = time.perf_counter()
    try:
        r = solve_trajectory(benchmark_problem(), **kwargs)
    except Exception as e:  # noqa: BLE001 (reported, not hidden)
        return time.perf_counter() - t0, f"failed: {str(e)[:120]}"
    return time.perf_counter() - t0, r


def _note(r, casadi_cost=None) -> str:
    if isinstance(r, str):
        return r
    note = (f"{r.solver}, cost {r.cost:.6f}, T {r.final_time:.4f} s, build "
            f"{r.build_time:.3f} s, solve {r.solve_time:.3f} s")
    t = r.timing
    if r.solver == "newton":
        rest = r.solve_time - sum(t[k] for k in ("evaluate", "hessian",
                                                  "factorise", "backsolve"))
        note += (f" ({r.iterations} it, {t['evaluations']} evaluations "
                 f"{t['evaluate']:.3f} s, exact Hessian {t['hessian']:.3f} "
                 f"s, {t['factorisations']} KKT factorisations "
                 f"{t['factorise']:.3f} s, backsolves {t['backsolve']:.3f} "
                 f"s, interior-point bookkeeping {rest:.3f} s)")
    elif t:
        cb = t["callbacks"]
        note += (f" (Python callbacks {cb:.3f} s over "
                 f"{t['evaluations']} evaluations, cache "
                 f"{t['cache_hits']}/{t['cache_misses']} "
                 f"hit/miss; solver + linear algebra + pydrake AutoDiff "
                 f"conversion {r.solve_time - cb:.3f} s)")
    if "failed first" in r.status:
        note += f"; {r.status}"
    if casadi_cost is not None:
        note += (f", cost rel. diff vs CasADi "
                 f"{abs(r.cost - casadi_cost) / abs(casadi_cost):.1e}")
    return note


def bench_rows(quick: bool) -> list[dict]:
    """Project default (``solve_trajectory(benchmark_problem())``: solver
    "auto" = the exact-Hessian interior-point "newton" path, flat-output
    guess) and the project's default solver from CasADi's straight-line
    guess, against CasADi; the IPOPT/SNOPT paths for comparison (not in
    quick mode). One run each."""
    rows = []
    project, r = _timed()
    straight, rs = _timed(initial_guess="straight_line")
    others = []
    if not quick:
        for label, kw in (
                ("vectorised ipopt, straight-line guess",
                 dict(solver="ipopt", initial_guess="straight_line",
                      transcription="vectorised")),
                ("vectorised ipopt, flat guess",
                 dict(solver="ipopt", initial_guess="flat",
                      transcription="vectorised")),
                ("Drake DirectCollocation ipopt, straight-line guess",
                 dict(solver="ipopt", initial_guess="straight_line",
                      transcription="drake")),
                ("Drake DirectCollocation snopt, straight-line guess",
                 dict(solver="snopt", initial_guess="straight_line",
                      transcription="drake"))):
            others.append((label, *_timed(**kw)))
    try:
        c = casadi_hermite_simpson(benchmark_problem())
    except ImportError:
        c = None
    cc = None if c is None else c["cost"]
    rows.append({"name": "trajopt 12-state 51-knot free-time: project "
                 f"default (solver {DEFAULT_SOLVER}, flat guess), "
                 "build+solve", "value": project, "unit": "s",
                 "target": None, "note": _note(r, cc)})
    rows.append({"name": "trajopt same problem: project default solver "
                 f"({DEFAULT_SOLVER}), straight-line guess, build+solve",
                 "value": straight, "unit": "s", "target": None,
                 "note": _note(rs, cc)})
    for label, t, rr in others:
        rows.append({"name": f"trajopt same problem: {label}, build+solve",
                     "value": t, "unit": "s", "target": None,
                     "note": _note(rr, cc)})
    if c is None:
        rows.append({"name": "trajopt CasADi reference", "value": float("nan"),
                     "unit": "s", "target": None,
                     "note": "casadi not installed (pip install .[bench])"})
        return rows
    total = c["build_time"] + c["solve_time"]
    rows.append({"name": "trajopt same problem: CasADi hand-written HS + "
                 "IPOPT (exact Hessian), straight-line guess, build+solve",
                 "value": total, "unit": "s", "target": None,
                 "note": f"{c['status']}, {c['iterations']} it, cost "
                 f"{c['cost']:.6f}, T {c['final_time']:.4f} s, build "
                 f"{c['build_time']:.3f} s, solve {c['solve_time']:.3f} s"})
    rows.append({"name": "trajopt time ratio project default/CasADi",
                 "value": project / total, "unit": "-", "target": "<= 1.0",
                 "note": f"build+solve both sides: {project:.3f} s vs "
                 f"{total:.3f} s (project: flat guess)"})
    rows.append({"name": "trajopt time ratio project default solver, "
                 "straight-line guess/CasADi (same guess)",
                 "value": straight / total, "unit": "-", "target": "<= 1.0",
                 "note": f"build+solve both sides: {straight:.3f} s vs "
                 f"{total:.3f} s"})
    for label, t, rr in others:
        if not isinstance(rr, str):
            rows.append({"name": f"trajopt time ratio {label}/CasADi",
                         "value": t / total, "unit": "-", "target": None,
                         "note": "for comparison"})
    for label, rr in (("project default", r),
                      ("project default solver, straight-line guess", rs)):
        if not isinstance(rr, str):
            rows.append({"name": f"trajopt cost relative difference "
                         f"{label} vs CasADi",
                         "value": abs(rr.cost - c["cost"]) / abs(c["cost"]),
                         "unit": "-", "target": "<= 1e-3", "note": ""})
    return rows
