"""``drake-quad mission``: the deploy-and-retrieve mission of thesis Chapter 5.

Loads the mission scenario strictly (the embedded default when no
``--scenario`` is given: deploy one capsule at (15, 20), then retrieve it),
runs it with a progress bar and writes mission.json, timing.json, plots,
diagram.svg, camera frames and a self-contained Meshcat replay (replay.html)
into ``--out``. Bad input raises ValueError naming the field before any
output is written. ``--print-config`` prints the resolved configuration
(drake_quad.mission.resolve) as a mission YAML and flies nothing.
"""

from __future__ import annotations

import argparse
import pathlib


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario_file", nargs="?", type=pathlib.Path,
                        default=None, metavar="SCENARIO",
                        help="mission YAML (the same as --scenario)")
    parser.add_argument("--scenario", type=pathlib.Path, default=None,
                        help="mission YAML (default: the embedded default "
                             "mission; see diagrams/mission.yaml)")
    parser.add_argument("--scenario_text", default=None,
                        help="YAML merged over the scenario, e.g. "
                             "'{duration: 60}'")
    parser.add_argument("--seed", type=int, default=None,
                        help="random seed (overrides the scenario's)")
    parser.add_argument("--out", type=pathlib.Path,
                        default=pathlib.Path("out/mission"),
                        help="output directory (default: out/mission)")
    parser.add_argument("--no-meshcat", action="store_true",
                        help="skip the Meshcat HTML replay")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar")
    parser.add_argument("--transit-comparison", action="store_true",
                        help="fly the scenario twice, transit enabled and "
                             "not (optimised vs set-point legs), and write "
                             "transit_comparison.json/.md")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved configuration as a "
                             "mission YAML (that --scenario accepts) and "
                             "exit without flying")


def run(args: argparse.Namespace) -> int:
    from drake_quad.mission.resolve import (print_config_yaml,
                                            resolve_mission)
    from drake_quad.mission.scenario import load_mission
    if args.scenario_file is not None:
        if args.scenario is not None:
            raise ValueError("give the mission YAML once: as SCENARIO or "
                             "as --scenario")
        args.scenario = args.scenario_file
    scenario = load_mission(args.scenario, overrides=args.scenario_text,
                            seed=args.seed)
    resolve_mission(scenario)  # every check, before any output
    if args.print_config:
        print(print_config_yaml(scenario), end="")
        return 0
    if args.transit_comparison:
        from drake_quad.mission.transit_comparison import (
            compare_transit, comparison_markdown, write_comparison)
        cmp = compare_transit(scenario, progress=not args.no_progress)
        paths = write_comparison(cmp, args.out)
        print(comparison_markdown(cmp), end="")
        print(f"wrote {len(paths)} files to {args.out}")
        return 0
    from drake_quad.mission.run import simulate_mission, write_mission_outputs
    meshcat = None
    if not args.no_meshcat and scenario.meshcat_period > 0:
        from pydrake.geometry import StartMeshcat
        meshcat = StartMeshcat()
    result = simulate_mission(scenario, progress=not args.no_progress,
                              meshcat=meshcat)
    paths = write_mission_outputs(result, args.out)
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
    print(f"wrote {len(paths)} files to {args.out}")
    return 0
