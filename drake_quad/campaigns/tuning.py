"""Gain tuning by SQP against piecewise-linear response bounds (thesis 4.6).

The thesis tuned its gains with Simulink Design Optimization ("Response
Optimization"): design requirements are piecewise-linear bounds on signals,
the decision variables are controller gains with bounds, the solver is
gradient-descent SQP, and the simulations run on MATLAB's parallel pool.
This module is that loop on Drake:

- requirements: a step-response envelope (rise, overshoot, settling and
  undershoot, exactly SDO's ``StepResponseEnvelope``) plus any extra
  piecewise-linear upper/lower bounds, and bounds on the control effort; each
  becomes one inequality per sample time, ``margin_i >= 0``, in units
  normalised by the step height (response) or by the effort bound (effort);
- decision variables: gains between lower and upper bounds, optimised in
  log-scaled coordinates x in [0, 1] (ESO gains span 10..3000);
- objective: the normalised integral of squared tracking error (plus an
  optional effort term), so the problem has one answer inside the envelope;
- solver: ``scipy.optimize.minimize(method="SLSQP")``; every gradient is a
  forward-difference batch of n + 1 simulations evaluated in parallel
  worker processes (:class:`~drake_quad.campaigns.runner.CampaignPool`).

Closed loops (``problem`` in the YAML) are registered in :data:`PROBLEMS`:
each maps ``(gains, setup) -> (t, y, u)`` with fixed-step integration so that
responses are smooth in the gains (finite differences need that).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drake_quad.campaigns.tuning_problems import (  # noqa: F401 (re-exported)
    EffortRequirement, GainVariable, PROBLEMS, ProblemSpec, SolverOptions,
    StepRequirement, TuningProblem, bound_values, response_margins,
    simulate_double_integrator_pd, simulate_step_task, step_metrics)

# --------------------------------------------------------------------------
# SQP


@dataclass
class TuningResult:
    gains: dict
    initial_gains: dict
    success: bool              # every bound met at the final gains
    solver_message: str
    iterations: int
    simulations: int
    wall_time: float
    history: list              # per iteration: objective, worst margin, gains
    initial_response: dict
    final_response: dict
    table_response: dict | None
    metrics: dict              # "initial"/"final"/"table" -> step_metrics

    def to_json(self) -> dict:
        return {k: getattr(self, k) for k in (
            "gains", "initial_gains", "success", "solver_message",
            "iterations", "simulations", "wall_time", "history", "metrics")}


class _Evaluator:
    """Caches simulations by decision vector; runs gradient batches in
    parallel through the pool."""

    def __init__(self, problem: TuningProblem, pool):
        self.problem, self.pool = problem, pool
        names = problem.names
        self.lo = np.log([problem.gains[n].lower for n in names])
        self.hi = np.log([problem.gains[n].upper for n in names])
        self.cache: dict = {}
        self.simulations = 0
        ts = problem.sample_times()
        n_log = int(round(problem.duration / self.log_interval())) + 1
        self.n_margins = 2 * len(ts) + n_log * (
            bool(problem.effort.upper) + bool(problem.effort.lower))

    def log_interval(self) -> float:
        p = self.problem
        return min(p.sample_interval, p.simulator["max_step_size"] * 10)

    def gains_of(self, x) -> dict:
        g = np.exp(self.lo + np.clip(x, 0.0, 1.0) * (self.hi - self.lo))
        out = dict(self.problem.fixed)
        out.update({n: float(v) for n, v in zip(self.problem.names, g)})
        return out

    def x_of(self, gains: dict) -> np.ndarray:
        g = np.log([gains[n] for n in self.problem.names])
        return (g - self.lo) / (self.hi - self.lo)

    def _payload(self, x):
        p = self.problem
        return {"problem": p.problem, "gains": self.gains_of(x),
                "setup": {"duration": p.duration, "simulator": p.simulator,
                          "sample_interval": self.log_interval(),
                          "initial": p.initial, "final": p.final}}

    def run(self, xs: list) -> None:
        todo = [x for x in xs if tuple(x) not in self.cache]
        if not todo:
            return
        results = self.pool.map(simulate_step_task,
                                [self._payload(x) for x in todo])
        self.simulations += len(todo)
        for x, r in zip(todo, results):
            if r.get("failure"):
                # A failed run violates every bound by a large margin.
                m = np.full(self.n_margins, -10.0)
                self.cache[tuple(x)] = (10.0, m, r)
            else:
                J, m = response_margins(self.problem, r["t"], r["y"], r["u"])
                self.n_margins = len(m)
                self.cache[tuple(x)] = (J, m, r)

    def get(self, x):
        x = np.asarray(x, float)
        self.run([x])
        return self.cache[tuple(x)]

    def gradient(self, x, which):
        x = np.asarray(x, float)
        h = self.problem.solver.finite_difference_step
        pts = [x]
        for j in range(len(x)):
            e = np.zeros(len(x))
            # Forward step, backward at the upper edge of the box.
            e[j] = h if x[j] + h <= 1.0 else -h
            pts.append(x + e)
        self.run(pts)
        f0 = self.cache[tuple(x)][which]
        cols = []
        for j, p in enumerate(pts[1:]):
            cols.append((np.asarray(self.cache[tuple(p)][which]) - f0)
                        / (p[j] - x[j]))
        return np.array(cols).T


_INNER_MARGIN = 1e-3


def tune(problem: TuningProblem, *, pool, progress=None,
         table_gains: dict | None = None) -> TuningResult:
    """Runs SLSQP from the initial gains. ``pool`` is an open
    :class:`~drake_quad.campaigns.runner.CampaignPool`; ``progress(it, J,
    worst_margin, gains)`` is called once per iteration."""
    from scipy.optimize import minimize
    ev = _Evaluator(problem, pool)
    x0 = ev.x_of({n: g.initial for n, g in problem.gains.items()})
    history = []
    t_start = time.perf_counter()

    def record(x):
        J, m, _ = ev.get(x)
        history.append({"iteration": len(history), "objective": J,
                        "worst_margin": float(np.min(m)),
                        "gains": {n: ev.gains_of(x)[n] for n in problem.names},
                        "simulations": ev.simulations})
        if progress:
            progress(len(history) - 1, J, float(np.min(m)), history[-1]["gains"])

    def record_and_stop(x):
        # SLSQP with finite-difference gradients can keep re-trying line
        # searches at a converged point: stop when an iteration no longer
        # moves the gains (relative change < tolerance) at a feasible point.
        previous = history[-1]["gains"]
        record(x)
        current = history[-1]["gains"]
        moved = max(abs(current[n] / previous[n] - 1.0) for n in current)
        if moved < problem.solver.tolerance and history[-1]["worst_margin"] >= 0:
            raise StopIteration

    record(x0)
    messages = []
    x = x0
    maxiter = problem.solver.max_iterations
    worst = float(np.min(ev.get(x0)[1]))
    if worst < 0:
        # Phase 1 (elastic, as SDO's gradient descent does from an infeasible
        # start): minimise the worst violation s subject to m(x) + s >= 0,
        # down to a small positive margin.
        n = len(x0)
        goal = 0.005
        res1 = minimize(
            lambda z: z[-1], np.append(x0, -worst + 0.01), method="SLSQP",
            jac=lambda z: np.append(np.zeros(n), 1.0),
            bounds=[(0.0, 1.0)] * n + [(-goal, -worst + 1.0)],
            constraints=[{
                "type": "ineq",
                "fun": lambda z: ev.get(z[:n])[1] + z[-1],
                "jac": lambda z: np.hstack([ev.gradient(z[:n], 1),
                                            np.ones((len(ev.get(z[:n])[1]),
                                                     1))])}],
            callback=lambda z: record(z[:n]),
            options={"maxiter": maxiter, "ftol": 1e-6})
        x = np.clip(res1.x[:n], 0.0, 1.0)
        messages.append(f"phase 1 (feasibility): {res1.message}")
    if problem.solver.objective == "feasibility":
        xr = x
        if float(np.min(ev.get(x)[1])) < 0:
            messages.append("no feasible gains found")
    elif float(np.min(ev.get(x)[1])) >= 0:
        res = minimize(
            lambda x: ev.get(x)[0], x, method="SLSQP",
            jac=lambda x: ev.gradient(x, 0).ravel(),
            bounds=[(0.0, 1.0)] * len(x0),
            # A small inner margin keeps SLSQP's slightly infeasible end
            # points (its constraints are linearised) inside the envelope.
            constraints=[{"type": "ineq",
                          "fun": lambda x: ev.get(x)[1] - _INNER_MARGIN,
                          "jac": lambda x: ev.gradient(x, 1)}],
            callback=record_and_stop,
            options={"maxiter": maxiter, "ftol": problem.solver.tolerance})
        msg = ("converged (gains stopped moving)" if "StopIteration" in
               str(res.message) else str(res.message))
        messages.append(f"phase 2 (objective): {msg}")
        # SLSQP may end on a slightly infeasible point: keep the best
        # feasible point it visited.
        feasible = [k for k, (J_, m_, r_) in ev.cache.items()
                    if np.min(m_) >= 0 and not r_.get("failure")]
        xr = np.clip(res.x, 0.0, 1.0)
        if np.min(ev.get(xr)[1]) < 0 and feasible:
            xr = np.array(min(feasible, key=lambda k: ev.cache[k][0]))
    else:
        messages.append("phase 2 skipped: no feasible gains found")
        xr = x

    message, n_iterations = "; ".join(messages), len(history) - 1
    x_best = np.clip(xr, 0.0, 1.0)
    J, m, r_final = ev.get(x_best)
    _, _, r_init = ev.get(x0)
    table_resp = None
    if table_gains:
        tg = dict(problem.fixed)
        tg.update(table_gains)
        table_resp = pool.map(simulate_step_task, [{
            **ev._payload(x0), "gains": tg}])[0]
    st = problem.step

    def metrics(r):
        if r is None or r.get("failure"):
            return None if r is None else {"failure": r["failure"]}
        return step_metrics(r["t"], r["y"], initial=problem.initial,
                            final=problem.final, rise_percent=st.rise_percent,
                            settling_percent=st.settling_percent)

    return TuningResult(
        gains={n: ev.gains_of(x_best)[n] for n in problem.names},
        initial_gains={n: problem.gains[n].initial for n in problem.names},
        success=bool(np.min(m) >= -1e-6 and not r_final.get("failure")),
        solver_message=message, iterations=int(n_iterations),
        simulations=ev.simulations,
        wall_time=time.perf_counter() - t_start, history=history,
        initial_response=r_init, final_response=r_final,
        table_response=table_resp,
        metrics={"initial": metrics(r_init), "final": metrics(r_final),
                 "table": metrics(table_resp)})
