"""Figs 6.60-6.67 (Section 6.5): the four channel problems of
diagrams/trajopt_*.yaml solved by Hermite-Simpson collocation (50
segments, cost integral of (u^2 + 1) dt), each figure judged from the
solver's typed outcome (:mod:`~drake_quad.reproduce.solver_outcome`) and
the optimum's own numbers.
"""

from __future__ import annotations

import functools
import pathlib

import numpy as np

from drake_quad.experiments import diagrams_dir
from drake_quad.planning.collocation import solve_trajectory
from drake_quad.planning.constraints import channel_input_bounds
from drake_quad.planning.plots import FIGURES, plot_channel
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase
from drake_quad.reproduce.solver_outcome import SolverOutcome, outcome_of

CHANNELS = ("altitude", "yaw", "roll", "pitch")
# [-] the goal reached: final-state error against the goal (the solver's
# constraint tolerance is 1e-8; 1e-6 leaves rounding of the knots).
GOAL_ERROR = 1e-6

_S651 = "6.5.1"
_OPTIMAL = ThesisPhrase(
    "The results presented shows the ability of the technique to achieve "
    "optimal performance given system bounds and optimization criteria",
    _S651, 2514)

SOLUTION = register("trajopt_channel_solution", Rule(
    _OPTIMAL,
    agree=(Bound("outcome", "==", SolverOutcome.SOLVED),
           Bound("final_state_error", "<=", GOAL_ERROR),
           Bound("segment_accuracy_met", "==", True)),
    interval="every knot of the optimum (final state; each segment's "
             "input integrated through the plant against the next knot)",
    why="the solver's own status, mapped member by member"))
BOUNDS = register("trajopt_channel_bounds", Rule(
    ThesisPhrase("The control signal shows the optimal characteristics in "
                 "terms of minimization of control effort and time", _S651,
                 2514),
    agree=(Bound("outcome", "==", SolverOutcome.SOLVED),
           Bound("bound_violation", "<=", 0.0)),
    interval="every knot input",
    why="optimal (the solver's status) within the rotor bounds of Eq 3.7 "
        "(violation: how far the worst knot input lies outside them, "
        "relative to their span, minus 1e-9 for rounding)"))
ALL = register("trajopt_optimal", Rule(
    _OPTIMAL,
    agree=(Bound("channels_solved", ">=", 4),
           Bound("max_final_state_error", "<=", GOAL_ERROR),
           Bound("max_bound_violation", "<=", 0.0)),
    interval="the four channel problems of Figs 6.60-6.67",
    why="each solver status SOLVED, the goal reached, the inputs within "
        "the rotor bounds",
    echoes=(ThesisPhrase("gives time and control-optimal performance",
                         "7.1", 2606),
            ThesisPhrase("Application of Trajectory optimization control "
                         "using Hermite-Simpson collocation method to a "
                         "quadrotor system", "7.2", 2613),
            ThesisPhrase("It provides an optimal solution with respect to an "
                         "objective function", "6.6.3", 2530))))


@functools.lru_cache(maxsize=2)
def solutions(quick: bool) -> dict:
    """channel -> TrajectoryResult of diagrams/trajopt_<channel>.yaml."""
    out = {}
    for ch in CHANNELS:
        s = load_scenario(diagrams_dir() / f"trajopt_{ch}.yaml",
                          "{num_segments: 20}" if quick else None)
        out[ch] = solve_trajectory(to_problem(s), solver=s.solver,
                                   transcription=s.transcription,
                                   initial_guess=s.initial_guess)
    return out


def channel_values(ch: str, r) -> dict:
    config = PlantConfig(model="A", ground_contact=False)
    lo, hi = channel_input_bounds(ch, config)
    u = np.asarray(r.knot_inputs, float)
    span = hi - lo
    violation = max(float(lo - u.min()), float(u.max() - hi)) / span - 1e-9
    return {
        "outcome": outcome_of(r.solver, r.status),
        "final_state_error": float(np.max(np.abs(
            r.knot_states[:, -1] - np.array(r.problem.goal)))),
        "segment_accuracy_met": bool(r.accuracy is not None
                                     and r.accuracy.met),
        "bound_violation": violation,
        "u_min": float(u.min()), "u_max": float(u.max()),
        "bound_low": float(lo), "bound_high": float(hi),
    }


def optimal_claim(quick: bool) -> Claim:
    sols = solutions(quick)
    vals = {ch: channel_values(ch, r) for ch, r in sols.items()}
    v = {"channels_solved": sum(x["outcome"] is SolverOutcome.SOLVED
                                for x in vals.values()),
         "max_final_state_error": max(x["final_state_error"]
                                      for x in vals.values()),
         "max_bound_violation": max(x["bound_violation"]
                                    for x in vals.values())}
    return Claim("trajopt_optimal", "6.5.1 (Figs 6.60-6.67)", "Hermite-"
                 "Simpson collocation gives the optimum of integral (u^2 + 1) "
                 "dt within the rotor bounds", v,
                 "; ".join(f"{ch}: {sols[ch].solver} {sols[ch].status}, T = "
                           f"{fmt(sols[ch].final_time, '.4g')} s, cost "
                           f"{fmt(sols[ch].cost, '.5g')}"
                           for ch in CHANNELS))


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    out = pathlib.Path(out_dir) / "trajopt"
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    for ch, r in solutions(quick).items():
        dyn, inp = plot_channel(r, out)
        v = channel_values(ch, r)
        f_dyn, f_in = FIGURES[ch]
        text = (f"{r.solver} {r.status} -> {v['outcome'].name}; T = "
                f"{r.final_time:.4f} s; final-state error "
                f"{v['final_state_error']:.2e}; cost {r.cost:.5g}; "
                f"{r.num_segments} segments")
        entries.append({
            "figure": f_dyn, "file": f"trajopt/{dyn.name}",
            "claim": f"{ch}: the reference reached at rest with optimal "
                     "effort and time",
            "check": text, "rule": SOLUTION, "values": v,
            "phrase": figure_phrase(f_dyn.split()[1])})
        entries.append({
            "figure": f_in, "file": f"trajopt/{inp.name}",
            "claim": f"{ch}: the input minimises effort plus time within the "
                     "rotor limits",
            "check": f"u in [{v['u_min']:.4g}, {v['u_max']:.4g}], rotor "
                     f"bounds [{v['bound_low']:.4g}, {v['bound_high']:.4g}]",
            "rule": BOUNDS, "values": v,
            "phrase": figure_phrase(f_in.split()[1])})
    return entries
