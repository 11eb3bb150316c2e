"""The transit legs of a flown mission, measured from its logs (thesis
Section 7.3): mission.json's ``transit``. The comparison of optimised
against set-point legs is :mod:`drake_quad.mission.transit.comparison`.

A leg is one stay in a MODE_SPEC transit mode (FLY_TO_SURVEY,
RETURN_TO_BASE, FLY_TO_STORED). Per leg:

- ``flight_time_s``: the time in the mode (entry to the arrival guard,
  which needs ``arrive_dwell`` at the goal: the same in both variants);
- ``thrust_integral_Ns``: the integral of the applied U1 (mixer output,
  the sum of the four rotor thrusts sum F_i) over the mode, in N s;
- ``peak_tilt_deg``: the largest tilt of the body z axis from the
  vertical, acos(cos phi cos theta), of the true state;
- ``min_clearance_m``: the closest approach of the vehicle's centre to an
  obstacle's surface, horizontal distance to the axis minus the physical
  radius, counted where the centre is below the obstacle's top (negative:
  through it; none: no obstacle);
- ``min_body_clearance_m``: the same for the body sphere (radius
  ``transit.body_radius``) against the solid cylinders
  (planning.obstacle_monitor.trajectory_clearance; negative: a contact);
- ``arrival_time_s``: from the mode's entry to the first time the vehicle
  is within 0.5 m (horizontally) of the leg's end and slower than 0.2 m/s
  (the supervisor then waits out the rest of its transfer time and its
  dwell; ``flight_time_s`` includes them);
- with transit enabled, the tracking error against the plan flown
  (horizontal, true state), the re-plans and failed solves in the leg
  and which plan flew it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.analysis.metrics import json_safe
from drake_quad.mission.supervisor.mode_spec import TRANSIT_MODES
from drake_quad.planning.obstacle_monitor import trajectory_clearance

_NAMES = {m.name for m in TRANSIT_MODES}


def _interval(ts, t0, t1):
    return (ts >= t0 - 1e-9) & (ts <= t1 + 1e-9)


def min_clearance(X, obstacles) -> float | None:
    """[m] Closest approach of the centre (rows of the 12-state) to an
    obstacle surface below its top; None without obstacles."""
    if not obstacles:
        return None
    best = math.inf
    for o in obstacles:
        below = X[:, 6] <= o.height
        if below.any():
            d = np.hypot(X[below, 8] - o.center[0],
                         X[below, 10] - o.center[1]) - o.radius
            best = min(best, float(d.min()))
    return best


def _arrival(ts, X, t0) -> float | None:
    """[s] From ``t0`` to the first sample within 0.5 m of the leg's last
    position (horizontally) slower than 0.2 m/s; None if never."""
    if not len(ts):
        return None
    end = X[-1, [8, 10]]
    near = (np.hypot(X[:, 8] - end[0], X[:, 10] - end[1]) < 0.5) & \
        (np.hypot(X[:, 9], X[:, 11]) < 0.2)
    k = np.flatnonzero(near)
    return float(ts[k[0]] - t0) if k.size else None


def transit_report(run) -> dict:
    """The ``transit`` part of mission.json: the section's legs as planned
    (when enabled), the controller's events and every flown transit leg."""
    r = run.resolved.transit
    ts, X = run.logs["logger_state"]
    tu, U = run.logs["logger_U"]
    ref = run.logs.get("logger_transit_reference")
    events, planned = run.outcome.transit_events, []
    for pl in run.outcome.transit_legs:
        res = pl.result
        planned.append(dict(
            leg=pl.leg.name, start=list(pl.leg.start),
            goal=list(pl.leg.goal), with_capsule=pl.leg.with_capsule,
            duration_s=res.final_time, segments=res.problem.num_segments,
            refinements=res.refinements, accuracy_met=res.accuracy.met,
            peak_planned_roll_pitch_deg=float(np.degrees(np.max(
                np.abs(res.knot_states[[0, 2]])))),
            peak_planned_tilt_deg=float(np.degrees(np.max(np.arccos(
                np.cos(res.knot_states[0])
                * np.cos(res.knot_states[2]))))),
            min_planned_clearance_m=min_clearance(
                res.knot_states.T, r.obstacles)))
    legs = []
    log = run.outcome.transition_log()
    for k, e in enumerate(log):
        if e["to"] not in _NAMES:
            continue
        t0 = e["t"]
        t1 = log[k + 1]["t"] if k + 1 < len(log) else run.final_time
        if legs and legs[-1]["mode"] == e["to"] and \
                abs(legs[-1]["end"] - t0) < 1e-9:
            legs[-1]["end"] = t1     # an arrival retry stays in the leg
        else:
            legs.append(dict(mode=e["to"], start=t0, end=t1))
    for leg in legs:
        t0, t1 = leg["start"], leg["end"]
        i, j = _interval(ts, t0, t1), _interval(tu, t0, t1)
        Xi = X[i]
        leg["flight_time_s"] = t1 - t0
        leg["thrust_integral_Ns"] = float(np.trapezoid(U[j, 0], tu[j]))
        leg["peak_tilt_deg"] = float(np.degrees(np.max(np.arccos(np.clip(
            np.cos(Xi[:, 0]) * np.cos(Xi[:, 2]), -1.0, 1.0)))))
        leg["min_clearance_m"] = min_clearance(Xi, r.obstacles)
        leg["min_body_clearance_m"] = (None if not r.obstacles else
                                       trajectory_clearance(
                                           Xi, r.obstacles, r.body_radius))
        # A leg the run ended in (a crash, the duration) has no arrival.
        arrival = (_arrival(ts[i], Xi, t0)
                   if t1 < run.final_time - 1e-9 else None)
        leg["arrival_time_s"] = arrival
        ja = _interval(tu, t0, t0 + arrival) if arrival is not None else None
        leg["thrust_to_arrival_Ns"] = (None if ja is None else float(
            np.trapezoid(U[ja, 0], tu[ja])))
        if ref is not None:
            R = ref[1][_interval(ref[0], t0, t1)]
            on = ~np.isnan(R[:, 8])
            if on.any():
                err = np.hypot(Xi[on, 8] - R[on, 8], Xi[on, 10] - R[on, 10])
                leg["max_tracking_error_m"] = float(err.max())
                leg["rms_tracking_error_m"] = float(np.sqrt(np.mean(
                    err ** 2)))
        leg["replans"] = sum(1 for ev in events if ev["kind"] == "replan"
                             and t0 <= ev["t"] <= t1)
        leg["failed_solves"] = sum(
            1 for ev in events if t0 <= ev["t"] <= t1
            and ev["kind"] in ("replan_failed", "plan_failed"))
        leg["legs_flown"] = [ev["leg"] + f" ({ev['source']})" for ev in events
                             if ev["kind"] == "leg_start"
                             and t0 <= ev["t"] <= t1]
    return json_safe(dict(
        enabled=r.enabled, obstacles=[dataclasses.asdict(o)
                                      for o in r.obstacles],
        replan_error=r.replan_error, planned=planned, events=events,
        legs=legs,
        replans=sum(1 for ev in events if ev["kind"] == "replan"),
        failed_solves=sum(1 for ev in events
                          if ev["kind"] in ("replan_failed", "plan_failed"))))


__all__ = ["min_clearance", "transit_report"]
