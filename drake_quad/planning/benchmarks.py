"""Speed of trajectory optimisation, one run.

- ``trajopt_full`` (the shipped trajopt_full.yaml: pad -> survey point at
  rest -> pad, one keep-out cylinder, free time) with mesh refinement to
  its tolerance (1 mm, 1 mrad per segment), by the default solver (IPOPT
  with the exact Hessian through CasADi) and by Drake's IPOPT
  (limited-memory Hessian) on DirectCollocation: wall time of the whole
  :func:`solve_trajectory` (guess, builds, solves and the accuracy checks),
  segments, refinements and the largest segment error.
- The 51-knot free-time problem without refinement, the project's default
  path against a bare hand-written CasADi Hermite-Simpson + IPOPT of the
  same NLP (same dynamics Function, equal segments, straight-line guess):
  the project's overhead over calling CasADi directly.
- ``online planner solve time``: the receding-horizon step (build + solve
  of the horizon problem, Clarabel) at 10 Hz in the standalone planner
  loop (planning.planner_loop: Plant B, mixer, backstepping, the Eq 3.26
  wind and light Dryden turbulence) through a seeded forest with a trunk
  not on the map: median, P95 and max per step, wall (what the step took
  on this shared machine) with the CPU time in the note; the loop's
  real-time factor.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from drake_quad.planning import casadi_transcription
from drake_quad.planning.casadi_transcription import casadi_dynamics
from drake_quad.planning.collocation import solve_trajectory
from drake_quad.planning.constraints import rotor_limit_matrix
from drake_quad.planning.problem import TrajectoryProblem
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.plants.quadrotor import PlantConfig, hover_state

_FULL = "trajopt_full"


def benchmark_problem() -> TrajectoryProblem:
    """Hover at 1 m -> rest at the survey point (5, 5, 5) m, free time."""
    return TrajectoryProblem(
        model="plant_a", start=tuple(hover_state(1.0)),
        goal=tuple(hover_state(5.0, 5.0, 5.0)), num_segments=50,
        duration_bounds=(1.0, 25.0))


def casadi_reference(problem: TrajectoryProblem,
                     config: PlantConfig | None = None) -> dict:
    """Bare CasADi Hermite-Simpson + IPOPT (exact Hessian), equal
    segments, straight-line guess, no refinement: the floor the project's
    default path is measured against. Bounds as the project's (start/goal,
    rotor limits through Eq 3.7, altitude, tilt, T in duration_bounds; no
    waypoints/obstacles: the benchmark problem has none)."""
    config = PlantConfig(model="A", ground_contact=False) \
        if config is None else config
    t0 = time.perf_counter()
    f = casadi_dynamics("plant_a", config)
    N = problem.num_knots
    X, U, T = ca.MX.sym("X", 12, N), ca.MX.sym("U", 4, N), ca.MX.sym("T")
    h = T / (N - 1)
    F = f.map(N)(X, U)
    Xc = 0.5 * (X[:, :-1] + X[:, 1:]) + h / 8 * (F[:, :-1] - F[:, 1:])
    Fc = f.map(N - 1)(Xc, 0.5 * (U[:, :-1] + U[:, 1:]))
    defect = 1.5 * (X[:, 1:] - X[:, :-1]) / h \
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


def _timed(problem, **kwargs):
    """(wall time of solve_trajectory, result or the error's text); the
    CasADi dynamics Functions are rebuilt inside the timing."""
    casadi_transcription._CACHE.clear()
    t0 = time.perf_counter()
    try:
        r = solve_trajectory(problem, **kwargs)
    except Exception as e:  # noqa: BLE001 (reported, not hidden)
        return time.perf_counter() - t0, f"failed: {str(e)[:120]}"
    return time.perf_counter() - t0, r


def _note(r) -> str:
    if isinstance(r, str):
        return r
    acc = r.accuracy
    return (f"{r.solver_description}: {r.status}; cost {r.cost:.6f}, T "
            f"{r.final_time:.4f} s; {r.num_segments} segments after "
            f"{r.refinements} refinements (segments per solve "
            f"{[h['segments'] for h in r.history]}); largest segment error "
            f"{acc.position_error.max():.2e} m, {acc.attitude_error.max():.2e}"
            f" rad (tolerance {'met' if acc.met else 'NOT met'}); solver "
            f"time {r.solve_time:.3f} s, build {r.build_time:.3f} s, rest "
            f"(guess, accuracy checks) "
            f"{r.timing['total_s'] - r.solve_time - r.build_time:.3f} s")


def online_planner_rows(quick: bool) -> list[dict]:
    """The online planner's step times and its loop's real-time factor
    (see the module doc)."""
    from drake_quad.control.gains import BacksteppingGains
    from drake_quad.planning.forest import (ForestSection, PopupSection,
                                            make_forest)
    from drake_quad.planning.online_settings import (OnlinePlannerSection,
                                                     attitude_lag)
    from drake_quad.planning.planner_loop import (PlannerLoop,
                                                  fly_planner_loop)
    from drake_quad.plants import QuadrotorParams, WindParams
    from drake_quad.plants.turbulence import DrydenParams
    q = QuadrotorParams()
    lag_x, lag_y = attitude_lag(BacksteppingGains())
    settings = OnlinePlannerSection(enabled=True).resolve(
        cruise_speed=3.0, climb_speed=1.5,
        body_radius=q.arm_length + q.rotor_radius,
        drag=q.drag_translation, lag_x=lag_x, lag_y=lag_y)
    goal = (25.0, 15.0, 5.0)
    forest = make_forest(ForestSection(density=2.0, popups=[PopupSection()]),
                         [(0.0, 0.0), goal[:2]], seed=3,
                         inflation=settings.inflation)
    cpu0 = time.process_time()
    r = fly_planner_loop(PlannerLoop(
        settings=settings, obstacles=forest.obstacles, known=forest.known,
        goal=goal, duration=8.0 if quick else 16.0, wind=WindParams(),
        dryden=DrydenParams(heading=0.7), seed=1))
    cpu = time.process_time() - cpu0
    st = r["statistics"]
    note = (f"{int(st['solves'])} steps (Clarabel), {int(st['failures'])} "
            f"failed; {len(forest.obstacles)} trunks, routes "
            f"{int(st['routes'] + st['reroutes'])} (max "
            f"{1e3 * st['max_route_time']:.0f} ms); histogram bins of "
            f"0.5 ms; CPU: the process's CPU time for the step, wall: what "
            f"it took on the (shared) machine")
    rows = []
    for clock, key in (("CPU", "cpu"), ("wall", "time")):
        for label, stat, target in (("median", "median", None),
                                    ("P95", "p95", "<= 20"),
                                    ("max", "max", None)):
            rows.append(dict(
                name=f"online planner solve time, {label} ({clock} per "
                f"step)", value=1e3 * st[f"{stat}_step_{key}"], unit="ms",
                target=target, note=note))
    rows.append(dict(
        name="online planner loop real-time factor", value=r["final_time"]
        / r["wall_time"], unit="x", target=None, note=(
            f"{r['final_time']:.1f} s simulated, {r['wall_time']:.1f} s wall"
            f", {cpu:.1f} s CPU ({r['final_time'] / cpu:.2f}x per CPU "
            f"second); collisions {r['monitor']['collisions']}, min "
            f"clearance {r['monitor']['min_clearance']:.2f} m")))
    return rows


def bench_rows(quick: bool) -> list[dict]:
    """trajopt_full with refinement: default vs Drake IPOPT (not in quick
    mode); 51 knots without refinement: default vs bare CasADi; the online
    planner's step times."""
    rows = online_planner_rows(quick)
    s = load_scenario(_FULL)
    full = to_problem(s)
    t_def, r_def = _timed(full, initial_guess=s.initial_guess)
    runs = [("default (casadi_ipopt, exact Hessian)", t_def, r_def)]
    if not quick:
        runs.append(("Drake IPOPT on DirectCollocation", *_timed(
            full, solver="drake_ipopt", initial_guess=s.initial_guess)))
    for label, t, r in runs:
        rows.append({"name": f"trajopt_full with refinement: {label}, "
                     f"wall time", "value": t, "unit": "s", "target": None,
                     "note": _note(r)})
        if not isinstance(r, str):
            rows.append({"name": f"trajopt_full with refinement: {label}, "
                         f"refinements", "value": r.refinements, "unit": "-",
                         "target": None,
                         "note": f"{r.num_segments} segments"})
            rows.append({"name": f"trajopt_full with refinement: {label}, "
                         f"largest segment error / tolerance",
                         "value": float(r.accuracy.ratio.max()), "unit": "-",
                         "target": "<= 1", "note": ""})
    if len(runs) > 1 and not isinstance(runs[1][2], str):
        rows.append({"name": "trajopt_full time ratio Drake IPOPT/default",
                     "value": runs[1][1] / t_def, "unit": "-",
                     "target": None, "note": "same refinement, same run"})
    bench = benchmark_problem()
    t_once, r_once = _timed(bench, initial_guess="straight_line",
                            refine=False)
    casadi_transcription._CACHE.clear()     # both sides build f
    c = casadi_reference(bench)
    total = c["build_time"] + c["solve_time"]
    rows.append({"name": "trajopt 12-state 51-knot free-time, no refinement:"
                 " project default, straight-line guess, wall time",
                 "value": t_once, "unit": "s", "target": None,
                 "note": _note(r_once)})
    rows.append({"name": "trajopt same problem: bare CasADi HS + IPOPT "
                 "(exact Hessian), build+solve", "value": total, "unit": "s",
                 "target": None,
                 "note": f"{c['status']}, {c['iterations']} it, cost "
                 f"{c['cost']:.6f}, T {c['final_time']:.4f} s, build "
                 f"{c['build_time']:.3f} s, solve {c['solve_time']:.3f} s"})
    rows.append({"name": "trajopt time ratio project default/bare CasADi",
                 "value": t_once / total, "unit": "-", "target": "<= 1.5",
                 "note": "the project's side includes its guess, constraint "
                 "arrays and the accuracy check"})
    if not isinstance(r_once, str):
        rows.append({"name": "trajopt cost relative difference project "
                     "default vs bare CasADi",
                     "value": abs(r_once.cost - c["cost"]) / abs(c["cost"]),
                     "unit": "-", "target": "<= 1e-6", "note": ""})
    return rows
