"""``drake-quad simulate SCENARIO``: one closed loop of Chapter 6.

Writes to the output folder: ``log.npz`` and ``log.csv`` (time,
true/measured/estimated state, ESO total-disturbance estimate and the true
one, U, rotor speeds, saturation, ...), one PNG per thesis figure the
scenario lists (named after it, e.g. ``fig6_24_altitude_adrc.png``),
``metrics.json``, the diagram graph as ``diagram.dot`` and ``diagram.svg``
(with graphviz's ``dot``), and ``scenario.yaml`` (the scenario as run, with
every default filled in). The scenario is loaded and validated before
anything is built or written: a bad one exits with code 2 and a message
naming the field; a run stopped by a numerical fault exits with code 3.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from drake_quad.cli.grammar import add_out, add_scenario, add_scenario_text

EXAMPLES = """
drake-quad simulate adrc_plant_b_wind --out out/adrc_wind
drake-quad simulate adrc_landing --scenario-text '{duration: 2.0}'
drake-quad simulate my_scenario.yaml --no-plots
drake-quad scenarios --kind closed-loop
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario(parser, "closed-loop")
    add_out(parser, "out/simulate/<name>")
    add_scenario_text(parser, "{duration: 2.0}")
    parser.add_argument("--no-plots", dest="plots", action="store_false",
                        help="skip the PNG figures")


def write_graph(diagram, out_dir: pathlib.Path) -> list[pathlib.Path]:
    """diagram.dot (GetGraphvizString) and, with graphviz's ``dot``,
    diagram.svg."""
    from drake_quad.analysis.graphviz import dot_to_svg
    dot = out_dir / "diagram.dot"
    dot.write_text(diagram.GetGraphvizString(max_depth=1))
    written = [dot]
    svg = dot_to_svg(dot.read_text(), out_dir / "diagram.svg")
    if svg is not None:
        written.append(svg)
    return written


def simulate_to(scenario, out_dir: pathlib.Path, *, name: str,
                plots: bool = True) -> dict:
    """Runs ``scenario`` and writes every artefact to ``out_dir``.
    Returns the metrics dict."""
    from pydrake.common.yaml import yaml_dump_typed

    from drake_quad.analysis.metrics import closed_loop_metrics
    from drake_quad.analysis.plots import plot_figures
    from drake_quad.analysis.simulation import run_scenario
    from drake_quad.experiments import Scenario

    result = run_scenario(scenario)
    log = result.log
    if scenario.arm is not None:
        log.meta["arm_reference"] = scenario.arm.reference
    metrics = closed_loop_metrics(log)
    metrics["run"] = {"scenario": name, "section": scenario.section,
                      "duration": scenario.duration,
                      "wall_time": result.wall_time,
                      "realtime_factor": log.meta["realtime_factor"],
                      "fault": result.fault,
                      "fault_time": result.fault_time}
    out_dir.mkdir(parents=True, exist_ok=True)
    log.save_npz(out_dir / "log.npz")
    log.save_csv(out_dir / "log.csv")
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
    (out_dir / "scenario.yaml").write_text(
        yaml_dump_typed(scenario, schema=Scenario))
    write_graph(result.diagram, out_dir)
    if plots:
        plot_figures(scenario.figures, log, out_dir)
    return metrics


def run(args) -> int:
    from drake_quad.cli.kinds import check_kind
    from drake_quad.experiments import load_scenario
    # Load and validate first: nothing is built or written on bad input.
    path = check_kind(args.scenario, "closed-loop")
    scenario = load_scenario(path, scenario_text=args.scenario_text)
    out = pathlib.Path(str(args.out).replace("<name>", path.stem))
    metrics = simulate_to(scenario, out, name=path.stem, plots=args.plots)
    ch = metrics["channels"]
    print(f"{path.stem}: {metrics['run']['duration']:g} s simulated in "
          f"{metrics['run']['wall_time']:.2f} s "
          f"({metrics['run']['realtime_factor']:.1f}x real time) -> {out}")
    for c in ("z", "x", "y", "psi"):
        m = ch[c]
        print(f"  {c:5s} rise {m['rise_time']}  settle {m['settling_time']}"
              f"  overshoot% {m['overshoot_percent']}  "
              f"sse {m['steady_state_error']:.4g}", file=sys.stdout)
    if metrics["run"]["fault"] is not None:
        # The run went wrong, not the input: exit code 3 (bad input is 2).
        print(f"drake-quad simulate: run stopped: {metrics['run']['fault']} "
              f"at t = {metrics['run']['fault_time']:.3f} s (outputs up to "
              f"then are in {out})", file=sys.stderr)
        return 3
    return 0
