"""The thesis's transcription against the first-order hold on the Figs
6.60-6.67 channel problems, with the closed-form optimum as the referee.

Each channel with the other states at rest is a double integrator
q'' = b u + c (altitude: b = 1/m, c = -g; roll/pitch: b = l/I; yaw:
b = 1/Izz). Rest to rest over a distance d in a time T, the least
integral of u^2 has q'' linear in time, q'' = 6 d / T^2 (1 - 2 t/T), so the
cost of Eq 4.96 is, with u = (q'' - c)/b,

    J(T) = (12 d^2 / T^3 + c^2 T) / b^2 + T,

minimised at T* = (36 d^2 / (c^2 + b^2))^(1/4) -- valid while the rotor
limits stay inactive (checked: :func:`channel_optimum` returns None
otherwise).
"""

from __future__ import annotations

import math

from drake_quad.planning.collocation import solve_trajectory
from drake_quad.planning.constraints import channel_input_bounds
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.scenario.catalog import scenario_file

CHANNEL_NAMES = ("altitude", "roll", "pitch", "yaw")


def channel_optimum(problem, config: PlantConfig):
    """(T*, J*) of a rest-to-rest channel problem in closed form, or None
    if the unconstrained optimum would violate the input bounds or the
    duration bounds."""
    q = config.quad
    ch = problem.model
    b, c = {"altitude": (1.0 / q.mass, -q.gravity),
            "roll": (q.arm_length / q.Ixx, 0.0),
            "pitch": (q.arm_length / q.Iyy, 0.0),
            "yaw": (1.0 / q.Izz, 0.0)}[ch]
    if problem.start[1] != 0.0 or problem.goal[1] != 0.0:
        return None
    d = problem.goal[0] - problem.start[0]
    T = (36.0 * d * d / (c * c + b * b)) ** 0.25
    if problem.duration is not None:
        T = problem.duration
    lo, hi = problem.duration_bounds
    if not lo <= T <= hi:
        return None
    a0 = 6.0 * abs(d) / T ** 2            # |q''| at both ends
    ulo, uhi = channel_input_bounds(ch, config, problem.rotor_limit_fraction)
    if max((a0 - c) / b, (-a0 - c) / b) > uhi or \
            min((a0 - c) / b, (-a0 - c) / b) < ulo:
        return None
    J = (12.0 * d * d / T ** 3 + c * c * T) / b ** 2 + T
    return T, J


def compare_transcriptions(channels=CHANNEL_NAMES, overrides=None,
                           config: PlantConfig | None = None) -> list[dict]:
    """One row per channel scenario (drake_quad/scenarios/trajopt_<channel>.yaml) and
    transcription: cost, final time, relative cost error against the
    closed form, segments, refinements and the largest segment error."""
    config = (PlantConfig(model="A", ground_contact=False)
              if config is None else config)
    rows = []
    for ch in channels:
        s = load_scenario(scenario_file(f"trajopt_{ch}"), overrides)
        problem = to_problem(s)
        best = channel_optimum(problem, config)
        for tr in ("first_order_hold", "thesis"):
            r = solve_trajectory(problem, config=config, solver="casadi_ipopt",
                                 transcription=tr,
                                 initial_guess=s.initial_guess)
            acc = r.accuracy
            rows.append({
                "channel": ch, "transcription": tr, "status": r.status,
                "cost": r.cost, "final_time": r.final_time,
                "closed_form_cost": None if best is None else best[1],
                "closed_form_time": None if best is None else best[0],
                "cost_error": (math.nan if best is None
                               else abs(r.cost - best[1]) / best[1]),
                "segments": r.num_segments, "refinements": r.refinements,
                "max_error": float(max(acc.position_error.max(),
                                       acc.attitude_error.max())),
                "error_unit": "m" if ch == "altitude" else "rad",
                "tolerance_met": acc.met, "iterations": r.iterations})
    return rows


def markdown_table(rows) -> str:
    """The README table of :func:`compare_transcriptions` rows."""
    lines = ["| channel | transcription | cost | closed form | rel. error "
             "| T [s] | segments | largest segment error |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cf = r["closed_form_cost"]
        lines.append(
            f"| {r['channel']} | {r['transcription']} | {r['cost']:.6g} | "
            f"{'-' if cf is None else f'{cf:.6g}'} | {r['cost_error']:.1e} "
            f"| {r['final_time']:.4f} | {r['segments']} | "
            f"{r['max_error']:.1e} {r['error_unit']} |")
    return "\n".join(lines)
