"""``drake-quad mission [SCENARIO]``: the deploy-and-retrieve mission of
thesis Chapter 5.

Loads the mission scenario strictly (the embedded default when no SCENARIO
is given: deploy one capsule at (15, 20), then retrieve it; the same as the
shipped ``mission``), flies it with a progress bar and writes
``mission.json``, ``timing.json``, plots, ``diagram.svg``, camera frames and
a self-contained Meshcat replay (``replay.html``) into the output folder.
Bad input exits with code 2 naming the field before any output is written.
``--print-config`` prints the resolved configuration
(drake_quad.mission.resolve) as a mission YAML and flies nothing.
"""

from __future__ import annotations

import argparse
import pathlib

from drake_quad.cli.grammar import add_out, add_scenario, add_scenario_text

EXAMPLES = """
drake-quad mission --out out/mission
drake-quad mission mission_transit --out out/transit
drake-quad mission mission_transit --transit-comparison --out out/transit_cmp
drake-quad mission --print-config --seed 3 > my_mission.yaml
drake-quad mission my_mission.yaml --scenario-text '{duration: 60}'
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario(parser, "mission",
                 optional_text="left out: the default mission")
    parser.add_argument("--scenario", dest="scenario_flag",
                        type=pathlib.Path, default=None,
                        help=argparse.SUPPRESS)
    add_out(parser, "out/mission")
    add_scenario_text(parser, "{duration: 60}")
    parser.add_argument("--seed", type=int, default=None,
                        help="random seed (default: the scenario's)")
    parser.add_argument("--no-meshcat", action="store_true",
                        help="skip the Meshcat HTML replay")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar")
    parser.add_argument("--transit-comparison", action="store_true",
                        help="fly the scenario twice, transit enabled and "
                             "not (optimised against set-point legs), and "
                             "write transit_comparison.json/.md")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved configuration as a "
                             "mission YAML (that SCENARIO accepts back) and "
                             "exit without flying")


def run(args: argparse.Namespace) -> int:
    from drake_quad.mission.resolve import (print_config_yaml,
                                            resolve_mission)
    from drake_quad.mission.scenario import load_mission
    from drake_quad.cli.grammar import flag_errors
    from drake_quad.cli.kinds import check_kind
    if args.scenario_flag is not None:
        if args.scenario is not None:
            raise ValueError("give the mission scenario once: as SCENARIO "
                             "or as --scenario")
        args.scenario = args.scenario_flag
    path = None if args.scenario is None else check_kind(args.scenario,
                                                         "mission")
    with flag_errors({"mission.seed": "--seed"}):
        scenario = load_mission(path, overrides=args.scenario_text,
                                seed=args.seed)
        resolve_mission(scenario)  # every check, before any output
    out = pathlib.Path(args.out)
    if args.print_config:
        print(print_config_yaml(scenario), end="")
        return 0
    if args.transit_comparison:
        from drake_quad.mission.transit.comparison import (
            compare_transit, comparison_markdown, write_comparison)
        cmp = compare_transit(scenario, progress=not args.no_progress)
        paths = write_comparison(cmp, out)
        print(comparison_markdown(cmp), end="")
        print(f"wrote {len(paths)} files to {out}")
        return 0
    from drake_quad.mission.run import simulate_mission, write_mission_outputs
    meshcat = None
    if not args.no_meshcat and scenario.meshcat_period > 0:
        from pydrake.geometry import StartMeshcat
        meshcat = StartMeshcat()
    result = simulate_mission(scenario, progress=not args.no_progress,
                              meshcat=meshcat)
    paths = write_mission_outputs(result, out)
    import json
    report = json.loads(paths["mission.json"].read_text())
    print(f"mission {'succeeded' if report['success'] else 'FAILED'} in "
          f"{report['mission_time']:.1f} s simulated ({result.wall_time:.1f} s"
          f" wall, {report['mission_time'] / result.wall_time:.1f}x real "
          f"time); final mode {report['final_mode']}")
    if not report["success"]:
        print(f"reason: {report['reason']}")
    for c in report["capsules"]:
        bits = [f"capsule {c['index']}:"]
        if c.get("impact_error") is not None:
            bits.append(f"impact error {c['impact_error']:.3f} m, "
                        f"{c['impact_energy']:.2f} J")
        if c.get("landing_error") is not None:
            bits.append(f"landing error over it {c['landing_error']:.3f} m")
        if "retrieved" in c:
            bits.append("retrieved" if c["retrieved"] else "NOT retrieved")
        print(" ".join(bits))
    sm = report.get("summary") or {}
    if sm.get("points", 1) > 1:
        le = sm.get("landing_error") or {}
        print(f"spread: {sm['points']} points, {sm['sorties']} sorties, "
              f"deployed {sm.get('deployed')}, retrieved "
              f"{sm.get('retrieved')}, landing error max "
              f"{le.get('max', float('nan')):.3f} m, all grasps in the zone "
              f"of reach: {sm.get('all_grasps_in_zone_of_reach')}")
    print(f"wrote {len(paths)} files to {out}")
    return 0
