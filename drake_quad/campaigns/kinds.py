"""The three kinds of Monte Carlo sample, each flying an existing closed loop:

- ``landing``: the one retrieval-landing loop
  (:mod:`~drake_quad.campaigns.landing_loop`) of the sample's sections
  (a batch of samples: the same loop at width n, :func:`run_landing_batch`);
- ``mission``: ``simulate_mission`` (the loop of ``drake-quad mission``) of
  the sample's complete MissionScenario, or a batch of them as one diagram
  of width n (:func:`run_mission_batch`, drake_quad.mission.fly);
- ``faults``: ``simulate_mission`` of the base mission with one fault of
  :data:`~drake_quad.campaigns.fault_catalog.FAULTS` merged in, or the
  faults of a batch in as few diagrams of width n as they share
  (:func:`run_fault_batch`).

Outcome of a landing sample: ``success`` (touched down within the zone of
reach, zeta = 0.12 m, Eq 5.1, without a crash), ``miss`` (touched down
outside it), ``crash`` (numerical/divergence guard fault, or touchdown
faster than ``crash_speed``), ``timeout`` (no touchdown within the
duration). A mission sample: ``success`` (mission report success),
``safe_abort`` (the supervisor aborted and landed at base), ``crash``,
``incomplete`` (neither DONE nor ABORTED in time).
"""

from __future__ import annotations

import math
import time

import numpy as np

from drake_quad.campaigns.fault_catalog import FAULTS
from drake_quad.campaigns.landing_loop import fly_landing
from drake_quad.campaigns.mc_schema import MonteCarloConfig, montecarlo_from_dict
from drake_quad.campaigns.sampling import (
    draw_sample, fault_scenario, landing_loop_for, mission_scenario_for)
from drake_quad.checks.ranges import check_choice
from drake_quad.mission.diagram import shared_groups
from drake_quad.mission.fly import fly_missions
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.supervisor.mode_spec import DESCENT_MODES
from drake_quad.mission.run import (LANDING_PHASES, cap_point,
                                   mission_report, simulate_mission)


def _blank_row(sample: dict) -> dict:
    row = dict(sample)
    row.update(outcome=None, failure_reason="", landing_error=math.nan,
               landing_dx=math.nan, landing_dy=math.nan,
               touchdown_speed=math.nan, touchdown_time=math.nan,
               release_error=math.nan)
    return row


def run_landing_sample(config: MonteCarloConfig, sample: dict, *,
                       keep_log: bool = False) -> dict:
    """Simulates one landing sample (the single loop); returns its result
    row (with ``keep_log`` also the logged true state: ``log_times`` (n,),
    ``log_states`` (12, n))."""
    wall = time.perf_counter()
    flown = fly_landing(landing_loop_for(config, sample))
    row = _landing_row_of(config, sample, flown)
    row["wall_time"] = time.perf_counter() - wall
    if keep_log:
        log = flown["log"]
        row.update(log_times=log.sample_times().copy(),
                   log_states=log.data().copy())
    return row


def run_landing_batch(config: MonteCarloConfig, samples: list) -> list:
    """The result rows of the landing ``samples`` (drawn dicts), flown as
    one diagram of width len(samples) (one sample: the single loop); the
    same rows as :func:`run_landing_sample` per sample (to the tolerance
    of tests/test_campaigns_landing_batch.py). ``wall_time`` is the
    batch's wall time shared out evenly."""
    wall = time.perf_counter()
    flown = fly_landing([landing_loop_for(config, s) for s in samples])
    rows = [_landing_row_of(config, s, f) for s, f in zip(samples, flown)]
    share = (time.perf_counter() - wall) / max(len(rows), 1)
    for r in rows:
        r["wall_time"] = share
        r["batch_size"] = len(rows)
    return rows


def _landing_row_of(config, sample, flown) -> dict:
    return landing_row(config, sample, flown["touch"], flown["result"],
                       final_altitude=flown["final_altitude"],
                       min_altitude=flown["min_altitude"])


def landing_row(config: MonteCarloConfig, sample: dict, touch, result, *,
                final_altitude: float, min_altitude: float) -> dict:
    """The result row of a flown landing sample (alone or in a batch):
    ``touch`` (None or the first skid contact), the guard ``result``, the
    logged altitude's last and least values."""
    row = _blank_row(sample)
    row.update(final_altitude=final_altitude, min_altitude=min_altitude,
               sim_time=result.final_time)
    if result.cause is not None:
        row.update(outcome="crash", failure_reason=result.cause,
                   fault_time=result.fault_time)
    elif touch is None:
        row.update(outcome="timeout", failure_reason="no_touchdown")
    else:
        dx = touch["x"] - sample["capsule_x"]
        dy = touch["y"] - sample["capsule_y"]
        err = math.hypot(dx, dy)
        row.update(landing_error=err, landing_dx=dx, landing_dy=dy,
                   touchdown_speed=touch["speed"], touchdown_time=touch["t"])
        if touch["speed"] > config.crash_speed:
            row.update(outcome="crash", failure_reason="hard_touchdown")
        elif err > config.zone_radius:
            row.update(outcome="miss", failure_reason="outside_zone_of_reach")
        else:
            row.update(outcome="success")
    return row


def touchdown_speeds(run) -> list[float]:
    """|z'| at the first skid contact of every descent onto a capsule."""
    ts, xs = run.logs["logger_state"]
    tm, modes = run.logs["logger_mode"]
    skid = run.resolved.plant.quad.skid_height
    descending = np.isin(np.interp(ts, tm, modes[:, 0]), list(DESCENT_MODES))
    speeds, k = [], 0
    while k < len(ts):
        if descending[k]:
            j = k
            while j < len(ts) and (descending[j] or j == k):
                j += 1
            seg = np.arange(k, min(j + 60, len(ts)))  # up to 1.2 s after
            hit = seg[xs[seg, 6] <= skid + 0.005]
            if hit.size:
                speeds.append(float(abs(xs[hit[0], 7])))
            k = j
        else:
            k += 1
    return speeds


def mission_row(config: MonteCarloConfig, run, sample: dict) -> dict:
    """The result row of one simulated mission (``run``: a MissionRun)."""
    rep = mission_report(run)
    cap = rep["capsules"][0] if rep["capsules"] else {}
    speeds = touchdown_speeds(run)
    row = _blank_row(sample)
    row.update(
        final_mode=rep["final_mode"], mission_reason=rep["reason"] or "",
        landing_error=cap.get("landing_error", math.nan),
        **{f"landing_error_{k}": (cap.get("landing_error_by_phase") or {})
           .get(k) for k in LANDING_PHASES[:-1]},
        release_error=cap.get("impact_error", math.nan),
        touchdown_speed=max(speeds) if speeds else math.nan,
        sim_time=run.final_time, retries=len(rep.get("retries", [])),
        camera_frames=rep["camera_frames_rendered"])
    if run.obstacles is not None:
        row.update(min_clearance=run.obstacles["min_clearance"],
                   collisions=run.obstacles["collisions"])
    if run.planner is not None:
        row.update(planner_failures=run.planner["statistics"]["failures"])
    for k in ("landing_error", "release_error", *(
            f"landing_error_{p}" for p in LANDING_PHASES[:-1])):
        if row[k] is None:
            row[k] = math.nan
    touches = [e for e in rep.get("events", []) if e.get("kind") == "touchdown"]
    impact = cap.get("impact_point")
    if impact is None and not run.scenario.deploy and \
            run.scenario.faults.ground_capsules:
        impact = run.scenario.faults.ground_capsules[0]
    cap_xy = cap_point(run, 0, impact)
    if touches and cap_xy is not None:
        ts, xs = run.logs["logger_state"]
        t = touches[-1]["t"]
        row["landing_dx"] = float(np.interp(t, ts, xs[:, 8]) - cap_xy[0])
        row["landing_dy"] = float(np.interp(t, ts, xs[:, 10]) - cap_xy[1])
        row["touchdown_time"] = float(t)
    if run.fault is not None:
        row.update(outcome="crash", failure_reason=run.fault,
                   fault_time=run.fault_time)
    elif rep["success"]:
        row.update(outcome="success", failure_reason="")
    elif rep["final_mode"] == "ABORTED":
        # Safe mode: the supervisor gave up and landed at base.
        row.update(outcome="safe_abort", failure_reason=rep["reason"])
    else:
        row.update(outcome="incomplete", failure_reason=rep["reason"])
    if speeds and max(speeds) > config.crash_speed and run.fault is None:
        row.update(outcome="crash", failure_reason="hard_touchdown")
    return row


def run_mission_sample(config: MonteCarloConfig, sample: dict) -> dict:
    """One whole mission of the sample's MissionScenario."""
    wall, cpu = time.perf_counter(), time.process_time()
    run = simulate_mission(mission_scenario_for(config, sample))
    row = mission_row(config, run, sample)
    # CPU of the whole process (Mesa's render threads included).
    row["cpu_time"] = time.process_time() - cpu
    row["wall_time"] = time.perf_counter() - wall
    return row


def run_mission_batch(config: MonteCarloConfig, samples: list) -> list:
    """The result rows of the mission ``samples`` (drawn dicts) flown as one
    batch (drake_quad.mission.fly: one diagram of width len(samples)): the
    rows :func:`run_mission_sample` gives per sample (to the tolerance of
    tests/test_campaigns_mission_batch.py). ``wall_time`` and ``cpu_time``
    are the batch's shared out evenly."""
    wall, cpu = time.perf_counter(), time.process_time()
    runs = fly_missions([mission_scenario_for(config, s) for s in samples])
    rows = [mission_row(config, run, s) for run, s in zip(runs, samples)]
    n = max(len(rows), 1)
    wall = (time.perf_counter() - wall) / n
    cpu = (time.process_time() - cpu) / n
    for r in rows:
        r.update(wall_time=wall, cpu_time=cpu, batch_size=len(rows))
    return rows


def run_fault(config: MonteCarloConfig, name: str) -> dict:
    """One fault scenario; ``fault_ok``: it ended in its safe mode."""
    check_choice("fault", name, sorted(FAULTS))
    wall = time.perf_counter()
    scenario = fault_scenario(config, name)
    row = fault_row(config, name, scenario, simulate_mission(scenario))
    row["wall_time"] = time.perf_counter() - wall
    return row


def fault_row(config: MonteCarloConfig, name: str, scenario, run) -> dict:
    """The result row of fault ``name`` flown (``run``: its MissionRun)."""
    fault = FAULTS[name]
    sample = {"seed": int(scenario.seed), "fault": name,
              "capsule_x": scenario.survey_points[0][0],
              "capsule_y": scenario.survey_points[0][1],
              "eps_x": scenario.position_error[0],
              "eps_y": scenario.position_error[1]}
    row = mission_row(config, run, sample)
    row["expected_final_mode"] = fault.expected_final_mode
    row["fault_ok"] = (row["final_mode"] == fault.expected_final_mode
                       and run.fault is None)
    return row


def run_fault_batch(config: MonteCarloConfig, names: list) -> list:
    """The rows of the faults ``names``, in their order, flown in as few
    diagrams of width n as their scenarios allow (a fault that changes
    what a batch shares, e.g. no deployment or a heavier capsule, flies
    with the faults it shares it with; drake_quad.mission.diagram.
    check_shared): the rows :func:`run_fault` gives each. ``wall_time``
    is each batch's shared out evenly."""
    for name in names:
        check_choice("fault", name, sorted(FAULTS))
    scenarios = [fault_scenario(config, name) for name in names]
    groups = shared_groups([resolve_mission(sc) for sc in scenarios])
    rows = [None] * len(names)
    for members in groups:
        wall = time.perf_counter()
        runs = fly_missions([scenarios[k] for k in members])
        wall = (time.perf_counter() - wall) / len(members)
        for k, run in zip(members, runs):
            rows[k] = fault_row(config, names[k], scenarios[k], run)
            rows[k].update(wall_time=wall, batch_size=len(members))
    return rows


def run_sample(config: MonteCarloConfig, sample: dict) -> dict:
    if config.kind == "landing":
        return run_landing_sample(config, sample)
    if config.kind == "mission":
        return run_mission_sample(config, sample)
    return run_fault(config, sample["fault"])


def sample_task(payload: dict) -> dict:
    """Worker entry point: ``{"config": dict, "seed": int, "index": int}``
    (faults kind: also ``"fault"``)."""
    config = montecarlo_from_dict(payload["config"])
    if config.kind == "faults":
        row = run_fault(config, payload["fault"])
    else:
        row = run_sample(config, draw_sample(config, payload["seed"]))
    row["index"] = payload["index"]
    return row


__all__ = ["fault_row", "landing_row", "mission_row", "run_fault",
           "run_fault_batch", "run_landing_batch", "run_landing_sample",
           "run_mission_batch", "run_mission_sample", "run_sample",
           "sample_task", "touchdown_speeds"]
