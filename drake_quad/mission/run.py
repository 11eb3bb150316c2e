"""Run a mission and write its report (mission.json, plots, diagram SVG,
camera frames, Meshcat replay).

:func:`simulate_mission` runs the diagram to DONE/ABORTED (or the scenario's
duration) and returns a
:class:`~drake_quad.mission.fly.MissionRun`; :func:`mission_report` turns it
into the dict written as mission.json (deterministic: the same scenario and
seed give the same report; wall-clock figures go to timing.json instead);
:func:`write_mission_outputs` writes everything.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import sys

import numpy as np

from drake_quad.analysis.metrics import json_safe
from drake_quad.analysis.graphviz import dot_to_svg
from drake_quad.mission.supervisor.automaton import draw_automaton
from drake_quad.mission.fly import MissionRun, run_missions, start_missions
from drake_quad.mission.supervisor.mode_spec import FRAME_MODES, TERMINAL_MODES
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.resolve import resolve_mission, resolved_as_dict
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.transit.report import transit_report
from drake_quad.planning.obstacle_monitor import COLLISION
from drake_quad.plants.state import QuadrotorState
from drake_quad.vision.replay_view import FrameReplayOnVehicle

# Frames are grabbed on entering the FRAME_MODES (MODE_SPEC), in
# mid-descent (1 m) and 0.3 s after each release (the capsule falling).


def simulate_mission(scenario: MissionScenario | None = None, *,
                     progress: bool = False, meshcat=None,
                     capture_frames: bool | None = None) -> MissionRun:
    """Builds and runs the mission of ``scenario``, resolved once
    (:func:`drake_quad.mission.resolve.resolve_mission`, which validates):
    the flight of one sample (drake_quad.mission.fly), with the camera
    frames of the FRAME_MODES (``capture_frames``, default the scenario's
    ``save_frames``), a progress bar (``progress``) and a Meshcat replay
    (``meshcat``) on it.

    The controller switch is bumpless by construction: the landing ADRC's
    ESO is driven by the mixer's applied U (its ``U_applied`` input)."""
    scenario = MissionScenario() if scenario is None else scenario
    resolved = resolve_mission(scenario)
    capture = resolved.run.save_frames if capture_frames is None \
        else capture_frames
    flight = start_missions(resolved, meshcat=meshcat)
    diagram, context = flight.diagram, flight.context
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=round(resolved.run.duration), unit="sim s",
                   file=sys.stderr, desc="mission", leave=True)
    frames = []
    on_step = _single_step(diagram, context, frames, capture, bar)
    html = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer
        vis = [s for s in diagram.GetSystems()
               if isinstance(s, MeshcatVisualizer)]
        for v in vis:
            v.StartRecording(set_transforms_while_recording=False)
    run, = run_missions(flight, [scenario], on_step=on_step)
    if bar is not None:
        supervisor = diagram.GetSubsystemByName("supervisor")
        bar.update(max(0, round(context.get_time()) - bar.n))
        # Ended at DONE/ABORTED before the duration: show it as complete.
        bar.total = max(bar.n, 1)
        bar.set_postfix_str(Mode(supervisor.supervisor_state(
            supervisor.GetMyContextFromRoot(context)).mode).name)
        bar.refresh()
        bar.close()
    if meshcat is not None:
        for v in vis:
            v.StopRecording()
            v.PublishRecording()
        # The replay opens framed on the vehicle at the base.
        FrameReplayOnVehicle(meshcat, [*resolved.plan.base_xy,
                                       resolved.plant.quad.skid_height])
        html = meshcat.StaticHtml()
    return dataclasses.replace(run, frames=frames, meshcat_html=html)


def _single_step(diagram, context, frames: list, capture: bool, bar):
    """The single mission's ``on_step`` (analysis.guard.run_samples, after
    the guard's numerical check): the progress bar, the camera frames
    (appended to ``frames``) and the stop at a terminal mode."""
    supervisor = diagram.GetSubsystemByName("supervisor")
    sup_ctx = supervisor.GetMyContextFromRoot(context)
    image_port = diagram.GetOutputPort("camera.color_image")
    logic = supervisor.GetSubsystemByName("mission_logic")
    logic_ctx = logic.GetMyContextFromRoot(context)
    seen = {"mode": None, "mid_descent": False, "release_shot": False}
    last_bar = [0.0]

    def grab(label, t):
        img = image_port.Eval(context).data[:, :, :3].copy()
        frames.append((t, label, img))

    def on_step(root_context, running):
        t = root_context.get_time()
        mode = logic.mission_state(logic_ctx).mode   # a Mode
        if bar is not None and t - last_bar[0] >= 1.0:
            bar.update(int(t - last_bar[0]))
            bar.set_postfix_str(mode.name)
            last_bar[0] = float(int(t))
        if capture and mode != seen["mode"]:
            if mode in FRAME_MODES:
                grab(mode.name.lower(), t)
            seen["mid_descent"] = False
        if capture and mode == Mode.RELEASE and not seen["release_shot"] \
                and t - supervisor.supervisor_state(sup_ctx).t_enter >= 0.3:
            grab("falling_capsule", t)
            seen["release_shot"] = True
        if mode != Mode.RELEASE:
            seen["release_shot"] = False
        if capture and mode == Mode.DESCEND and not seen["mid_descent"]:
            x = QuadrotorState(
                diagram.GetOutputPort("plant.state").Eval(root_context))
            if x.z < 1.0:
                grab("descent_1m", t)
                seen["mid_descent"] = True
        seen["mode"] = mode
        return {0: mode.name} if mode in TERMINAL_MODES else None
    return on_step


def _interp_state(logs, t) -> QuadrotorState:
    ts, xs = logs["logger_state"]
    return QuadrotorState(np.array([np.interp(t, ts, xs[:, j])
                                    for j in range(xs.shape[1])]))


def _xy(x: QuadrotorState) -> tuple:
    return (x.x, x.y)


def cap_point(run: MissionRun, k: int, impact) -> tuple | None:
    """[m] (x, y) of capsule k's cap at rest: its base point ``impact`` plus
    its lean in the soil (CapsuleLayout.lean), where the camera sees it and
    the hand closes; what the landing error is measured to."""
    if impact is None:
        return None
    dx, dy = run.resolved.capsules.lean(k)
    return (impact[0] + dx, impact[1] + dy)


#: Where a retrieval's horizontal error over the capsule is read: the end of
#: ALIGN (the hover over the fix), 1 m up in the descent, the touchdown.
LANDING_PHASES = ("align_end", "at_1m", "touchdown")


def landing_error_by_phase(logs, t_touch: float, impact) -> dict:
    """[m] Horizontal distance of the vehicle from ``impact`` (the cap)
    at the :data:`LANDING_PHASES` of the descent that touched down at
    ``t_touch``: the last logged instant of ALIGN before it, the first of
    the descent below 1 m after that, and ``t_touch`` (None where the
    mission has no such instant)."""
    ts, xs = logs["logger_state"]
    tm, modes = logs["logger_mode"]
    mode = np.rint(np.interp(ts, tm, modes[:, 0]))
    before = ts <= t_touch
    align = np.flatnonzero(before & (mode == Mode.ALIGN))
    times = dict(align_end=ts[align[-1]] if len(align) else None,
                 touchdown=t_touch)
    low = np.flatnonzero(before & (mode == Mode.DESCEND) & (xs[:, 6] < 1.0)
                         & (ts > (times["align_end"] or -np.inf)))
    times["at_1m"] = ts[low[0]] if len(low) else None
    return {k: None if times[k] is None else
            math.dist(_xy(_interp_state(logs, times[k])), impact[:2])
            for k in LANDING_PHASES}


def mission_report(run: MissionRun) -> dict:
    """The content of mission.json (no wall-clock numbers)."""
    sc, out = run.scenario, run.outcome
    state = out.state
    final_mode = out.mode
    log = out.transition_log()
    events = out.events()
    records = out.capsule_records
    info = run.resolved.plan_info
    zeta = run.resolved.supervisor.reach_radius

    # Timeline: mode intervals.
    timeline = []
    for k, e in enumerate(log):
        end = log[k + 1]["t"] if k + 1 < len(log) else run.final_time
        timeline.append(dict(mode=e["to"], start=e["t"], end=end,
                             reason=e["reason"]))

    per_capsule = []
    n_points = len(info.survey_points)
    for k in range(n_points):
        target = list(info.survey_points[k])
        stored = list(info.stored_points[k])
        rec = records[k] if k < len(records) else None
        impact = rec["impact_point"] if rec else None
        if not sc.deploy and sc.faults.ground_capsules and \
                k < len(sc.faults.ground_capsules):
            impact = list(sc.faults.ground_capsules[k]) + [0.0]
        entry = dict(index=k, survey_point=target, stored_point=stored)
        if sc.deploy and rec is not None:
            entry.update(
                impact_point=impact, impact_time=rec["impact_time"],
                impact_speed=rec["impact_speed"],
                impact_energy=rec["impact_energy"],
                impact_error=(None if impact is None else
                              math.dist(impact[:2], target)),
                penetration_energy_ok=(
                    rec["impact_energy"] is not None
                    and rec["impact_energy"] >= sc.required_impact_energy))
        retrieval_events = [e for e in events
                            if e.get("index") == k
                            and e["kind"] in ("touchdown", "zor_check",
                                              "grasp", "aligned")]
        touch = [e for e in retrieval_events if e["kind"] == "touchdown"]
        cap = cap_point(run, k, impact)
        if cap is not None:
            entry["cap_point"] = list(cap)
        if touch and cap is not None:
            x = _interp_state(run.logs, touch[-1]["t"])
            entry["landing_error"] = math.dist((x.x, x.y), cap)
            entry["landing_error_by_phase"] = landing_error_by_phase(
                run.logs, touch[-1]["t"], cap)
            entry["landing_error_all_attempts"] = [
                math.dist(_xy(_interp_state(run.logs, e["t"])), cap)
                for e in touch]
        zor = [e for e in retrieval_events if e["kind"] == "zor_check"]
        if zor:
            entry["zor_checks"] = [dict(t=e["t"], distance=e["distance"],
                                        in_zone=bool(e["in_zone"]),
                                        fresh=bool(e["fresh"]),
                                        radius=e["radius"]) for e in zor]
            entry["in_zone_of_reach"] = bool(zor[-1]["in_zone"])
        grasps = [e for e in retrieval_events if e["kind"] == "grasp"]
        if sc.retrieve:
            # The supervisor's view (hand proximity sensor after closing).
            entry["grasp"] = (None if not grasps else
                              "success" if grasps[-1]["success"]
                              else "hand empty")
            entry["grasp_attempts"] = len(grasps)
        if rec is not None:
            entry["status"] = rec["status"]
            entry["grasp_offset_true"] = rec["grasp_offset"]
            entry["grasp_in_zone_true"] = (rec["grasp_offset"] is not None
                                           and rec["grasp_offset"] <= zeta)
            entry["delivered_time"] = rec["delivered_time"]
        if sc.retrieve:
            # Grasped and still on board, or delivered to the rack at base.
            entry["retrieved"] = bool(
                rec is not None and rec["grasp_time"] is not None and
                rec["status"] in ("IN_HAND", "AT_BASE"))
        per_capsule.append(entry)

    ts, U = run.logs["logger_U"]
    thrust_integral = float(np.trapezoid(U[:, 0], ts))
    # Mechanical power proxy: sum over rotors of k_m W^3 (drag torque x
    # speed) is not logged; report the thrust integral and the integral of
    # U1^1.5 (momentum-theory induced power ~ T^1.5 / sqrt(2 rho A)).
    rho = run.resolved.capsule_world.air_density
    r = run.resolved.plant.quad.rotor_radius
    A = math.pi * r * r
    induced = np.maximum(U[:, 0] / 4.0, 0.0) ** 1.5 / math.sqrt(2 * rho * A)
    energy = float(4.0 * np.trapezoid(induced, ts))
    tc, cam = run.logs["logger_camera_enabled"]
    camera_on = float(np.sum(cam[:-1, 0] * np.diff(tc))) if len(tc) > 1 else 0.0

    reasons = []
    if run.fault == COLLISION:
        reasons.append(f"collision with obstacle "
                       f"{run.obstacles['collision_obstacle']} at t = "
                       f"{run.fault_time:.2f} s")
    elif run.fault is not None:
        reasons.append(f"numerical fault: {run.fault} at t = "
                       f"{run.fault_time:.2f} s")
    if final_mode == Mode.ABORTED:
        reasons.append(f"aborted: {state.abort_reason}")
    elif final_mode != Mode.DONE:
        reasons.append(f"not finished within duration {sc.duration} s "
                       f"(mode {final_mode.name})")
    if sc.deploy:
        for e in per_capsule:
            if e.get("impact_point") is None:
                reasons.append(f"capsule {e['index']} not deployed")
            elif not e.get("penetration_energy_ok"):
                reasons.append(f"capsule {e['index']} impact energy below "
                               f"{sc.required_impact_energy} J")
    if sc.retrieve:
        for e in per_capsule:
            if not e.get("retrieved"):
                reasons.append(f"capsule {e['index']} not retrieved")
    success = not reasons

    def stats(key):
        v = [e[key] for e in per_capsule if e.get(key) is not None]
        return (dict(mean=float(np.mean(v)), max=float(np.max(v)), n=len(v))
                if v else None)
    sorties = [e for e in log if e["to"] == "TAKEOFF"]
    summary = dict(
        points=n_points, sorties=len(sorties),
        deployed=sum(e.get("impact_point") is not None for e in per_capsule)
        if sc.deploy else None,
        retrieved=sum(bool(e.get("retrieved")) for e in per_capsule)
        if sc.retrieve else None,
        impact_error=stats("impact_error"),
        impact_energy=stats("impact_energy"),
        landing_error=stats("landing_error"),
        all_grasps_in_zone_of_reach=(all(
            e.get("in_zone_of_reach", False) for e in per_capsule)
            if sc.retrieve else None))
    return json_safe(dict(
        description=sc.description, seed=sc.seed,
        success=success, reason=None if success else "; ".join(reasons),
        final_mode=final_mode.name, mission_time=run.final_time,
        numerical_fault=(None if run.fault is None else
                         dict(cause=run.fault, t=run.fault_time)),
        plan=dict(base=list(sc.base), order=list(info.order),
                  tour_length=info.tour_length,
                  sortie_distance=info.sortie_distance,
                  position_error=list(sc.position_error),
                  cruise_altitude=sc.cruise_altitude,
                  release_height=sc.release_height,
                  required_impact_energy=sc.required_impact_energy),
        capsules=per_capsule, summary=summary, zone_of_reach_radius=zeta,
        thrust_integral=thrust_integral, induced_energy=energy,
        camera_on_time=camera_on,
        camera_frames_rendered=out.frames_rendered,
        retries=[e for e in events if e["kind"] == "retry"],
        timeline=timeline, transitions=log, events=_plain(events),
        transit=transit_report(run),
        obstacles=run.obstacles,
        online_planner=None if run.planner is None else dict(
            statistics={k: v for k, v in run.planner["statistics"].items()
                        if k in ("solves", "failures", "routes",
                                 "reroutes", "resets", "slack_steps", "max_slack",
                                 "last_failure_time")},
            events=[{k: v for k, v in e.items() if k != "time"}
                    for e in run.planner["events"]]),
        resolved=resolved_as_dict(run.resolved)))


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def write_mission_outputs(run: MissionRun, out_dir: pathlib.Path) -> dict:
    """Writes mission.json, timing.json, plots, diagram.svg, frames and the
    replay; returns {name: path}."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = mission_report(run)
    paths = {}
    p = out_dir / "mission.json"
    p.write_text(json.dumps(_plain(report), indent=1, sort_keys=True))
    paths["mission.json"] = p
    p = out_dir / "timing.json"
    timing = dict(
        wall_time=run.wall_time, simulated_time=run.final_time,
        real_time_factor=run.final_time / max(run.wall_time, 1e-9))
    if run.planner is not None:
        st = run.planner["statistics"]
        timing["online_planner"] = {k: st[k] for k in (
            "solves", "median_step_time", "p95_step_time", "max_step_time",
            "median_step_cpu", "p95_step_cpu", "max_step_cpu",
            "max_route_time")}
    p.write_text(json.dumps(timing, indent=1))
    paths["timing.json"] = p
    from drake_quad.mission import plots
    paths.update(plots.plot_mission(run, report, out_dir))
    dot = run.diagram.GetGraphvizString(max_depth=1)
    (out_dir / "diagram.dot").write_text(dot)
    for name, svg in (("diagram.svg", dot_to_svg(dot, out_dir / "diagram.svg")),
                      ("automaton.svg",
                       draw_automaton(out_dir / "automaton.svg"))):
        if svg is not None:
            paths[name] = svg
    fdir = out_dir / "frames"
    if fdir.is_dir():            # no stale frames from an earlier run
        for f in fdir.glob("*.png"):
            f.unlink()
    if run.frames:
        import matplotlib.pyplot as plt
        fdir.mkdir(exist_ok=True)
        annotated = []
        for k, (t, label, img) in enumerate(run.frames):
            f = fdir / f"{k:02d}_{label}_t{t:06.2f}.png"
            plt.imsave(f, img)                    # the raw frame
            paths[f"frames/{f.name}"] = f
            z = float(_interp_state(run.logs, t).z)
            annotated.append((t, label, plots.annotate_frame(img, label, t,
                                                             z)))
        paths["frames.png"] = plots.contact_sheet(annotated,
                                                  out_dir / "frames.png")
    if run.meshcat_html is not None:
        p = out_dir / "replay.html"
        p.write_text(run.meshcat_html)
        paths["replay.html"] = p
    return paths


__all__ = ["mission_report", "simulate_mission", "write_mission_outputs"]
