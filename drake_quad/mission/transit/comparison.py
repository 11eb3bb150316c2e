"""Optimised against set-point transit legs on one scenario (thesis
Section 7.3; ``drake-quad mission mission_transit
--transit-comparison``): the mission flown twice, ``transit.enabled`` true
and false, with the same seed, obstacles, wind, noise and faults (three
times when the scenario flies the online planner,
``transit.online_planner.enabled``: online, the legs planned before the
flight with re-planning, set-point); the
per-leg figures of :func:`drake_quad.mission.transit.report.transit_report`
side by side in transit_comparison.json and .md.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

from drake_quad.analysis.metrics import json_safe
from drake_quad.mission.run import simulate_mission
from drake_quad.mission.transit.report import transit_report


def _row(kind, leg):
    return {"reference": kind, **{k: leg.get(k) for k in (
        "mode", "flight_time_s", "arrival_time_s", "thrust_integral_Ns",
        "thrust_to_arrival_Ns",
        "peak_tilt_deg", "min_clearance_m", "min_body_clearance_m",
        "max_tracking_error_m", "replans", "failed_solves")}}


def variants(scenario) -> tuple:
    """(name, transit.enabled, transit.online_planner.enabled) of the
    variants compared on ``scenario``."""
    out = (("optimised", True, False), ("set-point", False, False))
    if scenario.transit.online_planner.enabled:
        out = (("online", False, True),) + out
    return out


def compare_transit(scenario, *, progress: bool = False) -> dict:
    """The scenario flown with each of :func:`variants` (same seed,
    obstacles and disturbances); per-leg rows and totals of each."""
    out = {}
    for kind, offline, online in variants(scenario):
        t = scenario.transit
        sc = dataclasses.replace(scenario, transit=dataclasses.replace(
            t, enabled=offline, online_planner=dataclasses.replace(
                t.online_planner, enabled=online)))
        run = simulate_mission(sc, progress=progress)
        rep = transit_report(run)
        mode = run.outcome.mode.name
        out[kind] = dict(final_mode=mode, mission_time=run.final_time,
                         legs=rep["legs"], planned=rep["planned"],
                         replans=rep["replans"],
                         failed_solves=rep["failed_solves"],
                         fault=run.fault, collisions=(
                             None if run.obstacles is None
                             else run.obstacles["collisions"]))
    rows = []
    for k in range(max(len(v["legs"]) for v in out.values())):
        for kind in out:
            legs = out[kind]["legs"]
            if k < len(legs):
                rows.append({"leg": k, **_row(kind, legs[k])})
    totals = {kind: dict(
        flight_time_s=sum(g["flight_time_s"] for g in v["legs"]),
        arrival_time_s=(None if any(g.get("arrival_time_s") is None
                                    for g in v["legs"]) else
                        sum(g["arrival_time_s"] for g in v["legs"])),
        thrust_to_arrival_Ns=(None if any(
            g.get("thrust_to_arrival_Ns") is None for g in v["legs"]) else
            sum(g["thrust_to_arrival_Ns"] for g in v["legs"])),
        min_body_clearance_m=min((g["min_body_clearance_m"]
                                  for g in v["legs"]
                                  if g.get("min_body_clearance_m")
                                  is not None), default=None),
        collisions=v["collisions"], fault=v["fault"],
        thrust_integral_Ns=sum(g["thrust_integral_Ns"] for g in v["legs"]),
        peak_tilt_deg=max((g["peak_tilt_deg"] for g in v["legs"]),
                          default=None),
        min_clearance_m=min((g["min_clearance_m"] for g in v["legs"]
                             if g["min_clearance_m"] is not None),
                            default=None),
        final_mode=v["final_mode"], mission_time=v["mission_time"],
        replans=v["replans"], failed_solves=v["failed_solves"])
        for kind, v in out.items()}
    return json_safe(dict(description=scenario.description,
                          seed=scenario.seed, rows=rows, totals=totals,
                          runs=out))


def _f(v, fmt):
    return "-" if v is None else format(v, fmt)


def comparison_markdown(cmp: dict) -> str:
    lines = ["| leg | mode | reference | flight time [s] | arrival [s] | "
             "thrust integral, leg / to arrival [N s] | peak tilt [deg] | "
             "min obstacle clearance, centre / body sphere [m] | max "
             "tracking error [m] | re-plans (failed solves) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in cmp["rows"]:
        lines.append(
            f"| {r['leg']} | {r['mode']} | {r['reference']} | "
            f"{_f(r['flight_time_s'], '.2f')} | "
            f"{_f(r.get('arrival_time_s'), '.2f')} | "
            f"{_f(r['thrust_integral_Ns'], '.1f')} / "
            f"{_f(r.get('thrust_to_arrival_Ns'), '.1f')} | "
            f"{_f(r['peak_tilt_deg'], '.1f')} | "
            f"{_f(r['min_clearance_m'], '.2f')} / "
            f"{_f(r.get('min_body_clearance_m'), '.2f')} | "
            f"{_f(r['max_tracking_error_m'], '.3f')} | {r['replans']} "
            f"({r['failed_solves']}) |")
    for kind, t in cmp["totals"].items():
        crash = (f", ended by {t['fault']}" if t.get("fault") else "")
        lines.append(
            f"| all | - | {kind} (final mode {t['final_mode']}, mission "
            f"{t['mission_time']:.1f} s, collisions "
            f"{_f(t.get('collisions'), 'd')}{crash}) | "
            f"{t['flight_time_s']:.2f} | "
            f"{_f(t.get('arrival_time_s'), '.2f')} | "
            f"{t['thrust_integral_Ns']:.1f} / "
            f"{_f(t.get('thrust_to_arrival_Ns'), '.1f')} | "
            f"{_f(t['peak_tilt_deg'], '.1f')} | "
            f"{_f(t['min_clearance_m'], '.2f')} / "
            f"{_f(t.get('min_body_clearance_m'), '.2f')} | - | "
            f"{t['replans']} ({t['failed_solves']}) |")
    return "\n".join(lines) + "\n"


def write_comparison(cmp: dict, out_dir: pathlib.Path) -> dict:
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pj, pm = out_dir / "transit_comparison.json", \
        out_dir / "transit_comparison.md"
    pj.write_text(json.dumps(cmp, indent=1, sort_keys=True))
    pm.write_text(comparison_markdown(cmp))
    return {"transit_comparison.json": pj, "transit_comparison.md": pm}


__all__ = ["compare_transit", "comparison_markdown", "write_comparison"]
