"""``drake-quad trajopt diagrams/<name>.yaml [--solver auto|newton|ipopt|snopt] --out DIR``

Solves the scenario's Hermite-Simpson problem, writes ``solution.json``
(knot times, states, inputs, cost, solver, status, solve time, tracking
metrics), the Section 6.5 plots, and runs the tracking simulations.
"""

from __future__ import annotations

import json
import pathlib


def add_arguments(parser):
    parser.add_argument("scenario", help="diagrams/trajopt_*.yaml")
    from drake_quad.planning.problem import SOLVERS
    parser.add_argument("--solver", choices=list(SOLVERS), default=None,
                        help="override the scenario's solver")
    parser.add_argument("--scenario_text", default=None,
                        help="YAML overrides, e.g. '{num_segments: 20}'")
    parser.add_argument("--out", default="out/trajopt",
                        help="output directory")


def run(args) -> int:
    from drake_quad.planning.collocation import solve_trajectory
    from drake_quad.planning.plots import plot_channel, plot_full
    from drake_quad.planning.scenario import load_scenario, to_problem
    from drake_quad.planning.tracking import simulate_tracking

    scenario = load_scenario(args.scenario, args.scenario_text)
    problem = to_problem(scenario)
    solver = args.solver or scenario.solver
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = solve_trajectory(problem, solver=solver,
                              initial_guess=scenario.initial_guess)
    runs = [simulate_tracking(result, mode=m) for m in scenario.tracking]
    data = result.to_dict()
    data["scenario"] = str(args.scenario)
    data["tracking"] = [
        {k: v for k, v in r.items() if k not in ("times", "states", "inputs")}
        for r in runs]
    (out / "solution.json").write_text(json.dumps(data, indent=1))
    plots = (plot_full if problem.model == "plant_a" else plot_channel)(
        result, out, runs)
    print(f"{problem.model}: {result.status}, cost {result.cost:.6g}, "
          f"T {result.final_time:.4f} s, solve {result.solve_time:.3f} s "
          f"({solver})")
    for r in data["tracking"]:
        print(f"  tracking {r['mode']}: rms {r['rms_error']:.3g} "
              f"{r['error_unit']}, max {r['max_error']:.3g}, "
              f"effort {r['control_effort']:.4g}")
    print(f"wrote {out / 'solution.json'} and "
          f"{', '.join(p.name for p in plots)}")
    return 0
