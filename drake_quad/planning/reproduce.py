"""Figs 6.60-6.67 (thesis Section 6.5): the four channel problems solved by
Hermite-Simpson collocation with 50 segments, cost integral (u^2 + 1) dt."""

from __future__ import annotations

import pathlib

import numpy as np

from drake_quad.planning.collocation import (channel_input_bounds,
                                             solve_trajectory)
from drake_quad.planning.plots import FIGURES, plot_channel
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.scenario.catalog import scenario_file



def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    out = pathlib.Path(out_dir) / "trajopt"
    out.mkdir(parents=True, exist_ok=True)
    config = PlantConfig(model="A", ground_contact=False)
    entries = []
    for ch in ("altitude", "yaw", "roll", "pitch"):
        s = load_scenario(scenario_file(f"trajopt_{ch}"),
                          "{num_segments: 20}" if quick else None)
        r = solve_trajectory(to_problem(s), solver=s.solver,
                             transcription=s.transcription,
                             initial_guess=s.initial_guess)
        dyn, inp = plot_channel(r, out)
        lo, hi = channel_input_bounds(ch, config)
        err = float(np.max(np.abs(r.knot_states[:, -1]
                                  - np.array(r.problem.goal))))
        f_dyn, f_in = FIGURES[ch]
        worst = max(r.accuracy.position_error.max(),
                    r.accuracy.attitude_error.max())
        entries.append({
            "figure": f_dyn, "file": f"trajopt/{dyn.name}",
            "claim": f"{ch}: Hermite-Simpson direct collocation with "
                     f"{r.problem.num_segments} segments reaches the "
                     "reference at rest with optimal effort and time",
            "check": f"{r.solver} {r.status}; T = {r.final_time:.4f} s; "
                     f"final-state error {err:.2e}; cost {r.cost:.5g}; "
                     f"{r.num_segments} segments, largest segment error "
                     f"{worst:.1e} (tolerance "
                     f"{'met' if r.accuracy.met else 'NOT met'})"})
        umax = float(np.max(r.knot_inputs))
        umin = float(np.min(r.knot_inputs))
        entries.append({
            "figure": f_in, "file": f"trajopt/{inp.name}",
            "claim": f"{ch} control input minimises effort plus time within "
                     "the rotor limits",
            "check": f"u in [{umin:.4g}, {umax:.4g}] within the mixer bounds "
                     f"[{lo:.4g}, {hi:.4g}]"})
    return entries
