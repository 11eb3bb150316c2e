"""``drake-quad trajopt SCENARIO``: Hermite-Simpson trajectory optimisation.

Solves the scenario's Hermite-Simpson problem with mesh refinement to the
scenario's tolerance, writes ``solution.json`` (knot times, states,
inputs, cost, the solver in plain words and its own status, solve time,
segments, refinements, the per-segment error of integrating the input
through the plant, tracking metrics), the Section 6.5 plots and
``<model>_accuracy.png``, and runs the tracking simulations. Exit status 1
if the refined solution still misses the tolerance.

With ``--transit`` (a transit scenario, e.g. ``trajopt_transit``): both
transit legs planned around the scenario's obstacles and flown by TV-LQR on
Plant B under wind and noise, against the set-point legs; writes
``transit.json``, ``transit.md`` (the comparison table),
``transit_paths.png`` and ``transit_obstacles.png`` (the obstacles rendered
by RenderEngineVtk).
"""

from __future__ import annotations

import json
import pathlib

from drake_quad.cli.grammar import add_out, add_scenario, add_scenario_text

EXAMPLES = """
drake-quad trajopt trajopt_altitude --out out/trajopt_altitude
drake-quad trajopt trajopt_full --solver drake_ipopt --out out/trajopt_full
drake-quad trajopt trajopt_roll --transcription thesis --scenario-text '{num_segments: 20}'
drake-quad trajopt trajopt_transit --transit --out out/transit
"""


def add_arguments(parser):
    from drake_quad.planning.problem import SOLVERS, TRANSCRIPTIONS
    add_scenario(parser, "trajopt")
    add_out(parser, "out/trajopt")
    parser.add_argument("--solver", choices=list(SOLVERS), default=None,
                        help="the solver (default: the scenario's solver)")
    parser.add_argument("--transcription", choices=list(TRANSCRIPTIONS),
                        default=None,
                        help="the transcription (default: the scenario's "
                             "transcription)")
    add_scenario_text(parser, "{num_segments: 20}")
    parser.add_argument("--transit", action="store_true",
                        help="SCENARIO is a transit scenario (e.g. "
                             "trajopt_transit): plan both legs around its "
                             "obstacles, fly them and the set-point legs "
                             "under wind and noise")


def run_transit(args) -> int:
    from drake_quad.planning.obstacle_scene import RenderObstacleView
    from drake_quad.planning.plots import plot_transit
    from drake_quad.planning.transit import fly_transit, markdown_table
    from drake_quad.planning.transit_scenario import (load_transit,
                                                      to_settings)
    if args.solver or args.transcription:
        raise ValueError("--transit uses the default solver and "
                         "transcription; drop --solver/--transcription")
    from drake_quad.cli.kinds import check_kind
    path = check_kind(args.scenario, "transit")
    settings = to_settings(load_transit(path, args.scenario_text))
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    flown = fly_transit(settings)
    data = {"scenario": str(path), "legs": flown["legs"],
            "plans": [p.to_dict() for p in flown["plans"]]}
    (out / "transit.json").write_text(json.dumps(data, indent=1))
    table = markdown_table(flown["legs"])
    (out / "transit.md").write_text(table + "\n")
    plot_transit(flown, settings, out)
    RenderObstacleView(settings.obstacles,
                       [settings.base, settings.survey_point],
                       out / "transit_obstacles.png")
    print(table)
    met = all(p.accuracy.met for p in flown["plans"])
    print(f"wrote {out / 'transit.json'}, transit.md, transit_paths.png, "
          f"transit_obstacles.png; plans {'meet' if met else 'MISS'} the "
          f"tolerance")
    return 0 if met else 1


def run(args) -> int:
    if args.transit:
        return run_transit(args)
    from drake_quad.planning.collocation import solve_trajectory
    from drake_quad.planning.plots import (plot_accuracy, plot_channel,
                                           plot_full)
    from drake_quad.planning.scenario import load_scenario, to_problem
    from drake_quad.planning.tracking import simulate_tracking

    from drake_quad.cli.kinds import check_kind
    path = check_kind(args.scenario, "trajopt")
    scenario = load_scenario(path, args.scenario_text)
    problem = to_problem(scenario)
    solver = args.solver or scenario.solver
    transcription = args.transcription or scenario.transcription
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = solve_trajectory(problem, solver=solver,
                              transcription=transcription,
                              initial_guess=scenario.initial_guess)
    runs = [simulate_tracking(result, mode=m) for m in scenario.tracking]
    data = result.to_dict()
    data["scenario"] = str(path)
    data["tracking"] = [
        {k: v for k, v in r.items() if k not in ("times", "states", "inputs")}
        for r in runs]
    (out / "solution.json").write_text(json.dumps(data, indent=1))
    plots = (plot_full if problem.model == "plant_a" else plot_channel)(
        result, out, runs) + [plot_accuracy(result, out)]
    acc = data["accuracy"]
    print(f"{problem.model}: {result.solver_description}: {result.status}, "
          f"cost {result.cost:.6g}, T {result.final_time:.4f} s, solve "
          f"{result.solve_time:.3f} s ({transcription})")
    print(f"  {result.num_segments} segments after {result.refinements} "
          f"refinements; largest segment error {acc['max_position_error_m']:.3g}"
          f" m, {acc['max_attitude_error_rad']:.3g} rad (tolerance "
          f"{acc['position_tolerance_m']:.3g} m, "
          f"{acc['attitude_tolerance_rad']:.3g} rad: "
          f"{'met' if acc['tolerance_met'] else 'NOT MET'})")
    for r in data["tracking"]:
        print(f"  tracking {r['mode']}: rms {r['rms_error']:.3g} "
              f"{r['error_unit']}, max {r['max_error']:.3g}, "
              f"effort {r['control_effort']:.4g}")
    print(f"wrote {out / 'solution.json'} and "
          f"{', '.join(p.name for p in plots)}")
    return 0 if acc["tolerance_met"] else 1
