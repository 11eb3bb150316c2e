"""``drake-quad bench`` rows: the full default mission's real-time factor
with the camera on whenever the thesis turns it on, and where the time goes;
the forest mission's (the shipped mission_forest) with the online planner
on."""

from __future__ import annotations

import time


def online_planner_rows(quick: bool) -> list[dict]:
    """The forest mission with the online planner: real-time factor (wall
    and CPU) and the planner's share of the CPU."""
    import dataclasses
    from drake_quad.mission.run import mission_report, simulate_mission
    from drake_quad.mission.scenario import load_mission
    from drake_quad.scenario.catalog import scenario_file
    path = scenario_file("mission_forest.yaml")
    scenario = dataclasses.replace(load_mission(path), meshcat_period=0.0,
                                   save_frames=False)
    if quick:          # take-off and the first transit leg
        scenario = dataclasses.replace(scenario, duration=30.0)
    cpu0 = time.process_time()
    run = simulate_mission(scenario)
    cpu = time.process_time() - cpu0
    rep = mission_report(run)
    st = run.planner["statistics"]
    name = ("forest mission with the online planner"
            + (" (first 30 s)" if quick else ""))
    return [
        dict(name=f"{name} real-time factor", value=run.final_time
             / run.wall_time, unit="x", target="> 1", note=(
                 f"{run.final_time:.1f} s simulated in {run.wall_time:.1f} s"
                 f" wall, {cpu:.1f} s CPU ({run.final_time / cpu:.2f}x per "
                 f"CPU second); final mode {rep['final_mode']}, success "
                 f"{rep['success']}; collisions "
                 f"{rep['obstacles']['collisions']}")),
        dict(name=f"{name}: planner share of the CPU", value=100.0
             * st["sum_step_cpu"] / cpu, unit="%", target=None, note=(
                 f"{int(st['solves'])} horizon solves, CPU median "
                 f"{1e3 * st['median_step_cpu']:.1f} ms, P95 "
                 f"{1e3 * st['p95_step_cpu']:.1f} ms")),
    ]


def bench_rows(quick: bool) -> list[dict]:
    rows = _default_mission_rows(quick)
    return rows + online_planner_rows(quick)


def _default_mission_rows(quick: bool) -> list[dict]:
    from drake_quad.mission.run import mission_report, simulate_mission
    from drake_quad.mission.scenario import MissionScenario, short_scenario
    scenario = short_scenario() if quick else MissionScenario(
        meshcat_period=0.0, save_frames=False)
    cpu0 = time.process_time()
    run = simulate_mission(scenario)
    cpu = time.process_time() - cpu0
    rep = mission_report(run)
    rtf = run.final_time / run.wall_time
    cam_on = rep["camera_on_time"]
    # Where the time goes: rendering + detection is measured by re-running
    # the camera path alone on the same number of frames.
    ctx = run.diagram.CreateDefaultContext()
    image = run.diagram.GetOutputPort("camera.color_image")
    from drake_quad.vision.detection import detect_capsule
    n = 20
    image.Eval(ctx)  # the first render (VTK set-up) is not a mission cost
    t0 = time.perf_counter()
    for k in range(n):
        ctx.SetTime(0.01 * (k + 1))  # new time: the image is re-rendered
        detect_capsule(image.Eval(ctx).data)
    per_frame = (time.perf_counter() - t0) / n
    frames = rep["camera_frames_rendered"]
    cam_wall = frames * per_frame
    name = "mission (shortened)" if quick else "mission (default, Fig 5.22)"
    return [
        dict(name=f"{name} real-time factor", value=rtf, unit="x",
             target=">= 10", note=(
                 f"{run.final_time:.1f} s simulated in {run.wall_time:.1f} s"
                 f" wall ({cpu:.1f} s CPU: {run.final_time / cpu:.1f}x on an "
                 "unloaded core);"
                 f" camera on {cam_on:.1f} s ({frames} frames); success "
                 f"{rep['success']}")),
        dict(name=f"{name} camera render+detect share", value=100.0 * cam_wall
             / run.wall_time, unit="%", target=None, note=(
                 f"{1e3 * per_frame:.1f} ms per frame x {frames} frames")),
        dict(name=f"{name} flight without camera real-time factor",
             value=(run.final_time - cam_on) / max(run.wall_time - cam_wall,
                                                   1e-9),
             unit="x", target=None,
             note="plant, mixer, controllers, supervisor, capsules, loggers"),
    ]
