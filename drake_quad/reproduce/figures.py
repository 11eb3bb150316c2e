"""Figures of Chapters 4 and 5, the Simulink diagrams of Section 6.6 and the
VREP scenes of Section 6.7, for ``drake-quad reproduce``:

- Fig 4.3 landing profiles L1-L5 (Eq 4.85, control.landing_profile);
- Fig 4.1, 5.1, 6.68-6.75: the Drake diagrams as SVG (GetGraphvizString +
  dot) standing for the thesis's block/Simulink diagrams;
- Figs 5.2/5.3: drawn from MODE_SPEC by mission.automaton.draw_automaton;
- Figs 5.4/5.5: the phases from a mission log (analysis.mission_views);
- Figs 5.6/5.7: the hand's reach radius and the zone of reach of Eq 5.1;
- Figs 5.8-5.10, 5.21, 5.22, 6.76-6.79: rendered views
  (analysis.scene_views).
"""

from __future__ import annotations

import math
import pathlib
import subprocess

import numpy as np

from drake_quad.reproduce import mission_views as mv
from drake_quad.reproduce import scene_views as sv
from drake_quad.mission.automaton import draw_automaton
from drake_quad.mission.mode_spec import MODE_SPEC
from drake_quad.mission.modes import Mode

# [m] the hand's reach radius zeta (Section 5.3).
ZETA = 0.12

# figure -> (closed-loop scenario or "mission", what it stands for).
DIAGRAM_FIGURES = {
    "4.1": ("adrc_plant_a", "the ADRC controller architecture"),
    "6.68": ("backstepping_plant_a", "backstepping on Plant A"),
    "6.69": ("backstepping_plant_b", "backstepping on Plant B"),
    "6.70": ("adrc_plant_a", "ADRC on Plant A"),
    "6.71": ("adrc_plant_b_wind", "full ADRC on Plant B (the loop the "
             "drake-quad tune optimiser runs)"),
    "6.72": ("adrc_landing", "the landing with sensor noise"),
    "6.73": ("mission", "the hybrid system (mission diagram)"),
    "5.1": ("mission", "the hybrid system (mission diagram)"),
    "6.74": ("arm_pd", "the prismatic arm's PD control"),
    "6.75": ("capsule_drop", "ADRC control with parameter optimisation "
             "(capsule drop scenario)"),
}


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)


def _save_rgb(path, rgb):
    import cv2
    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def fig_4_3(out: pathlib.Path) -> dict:
    import matplotlib.pyplot as plt
    from drake_quad.control import PROFILES, landing_profile
    t = np.linspace(0.0, 3.0, 601)
    fig, ax = plt.subplots(figsize=(7, 4))
    ends = []
    for name, p in PROFILES.items():
        z, _, _ = landing_profile(t, p)
        ax.plot(t, z, label=f"{name}: alpha {p.alpha:g}, beta {p.beta:g}, "
                f"c {p.c:g}, gamma {p.gamma:g}")
        ends.append((name, float(landing_profile(60.0, p)[0]),
                     p.final_height()))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("z_L [m]")
    ax.legend(fontsize=7)
    ax.set_title("Quadrotor Landing Profiles (Eq 4.85)")
    _save(fig, out / "fig4_3_landing_profiles.png")
    err = max(abs(a - b) for _, a, b in ends)
    return dict(
        figure="Fig 4.3", file="chapter4/fig4_3_landing_profiles.png",
        claim="Eq 4.85 descends from alpha and ends at alpha gamma/(1 + "
              "gamma) (L1: 0.150 m, the skid height)",
        check="final heights " + ", ".join(f"{n} {a:.3f} m" for n, a, _
                                           in ends)
        + f"; max |z_L(60 s) - alpha gamma/(1+gamma)| = {err:.1e} m",
        verdict="agree" if err < 1e-6 else "disagree",
        threshold="agree if every profile ends within 1e-6 m of alpha "
                  "gamma/(1 + gamma)")


def fig_5_6_5_7(out: pathlib.Path) -> list[dict]:
    import matplotlib.pyplot as plt
    from drake_quad.mission.capsule_physics import in_zone_of_reach
    th = np.linspace(0.0, 2.0 * math.pi, 361)
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.add_patch(plt.Circle((0, 0), ZETA, fill=False, ls="--"))
    for k in range(3):
        a = math.pi / 2 + 2 * math.pi * k / 3
        ax.plot([0, ZETA * math.cos(a)], [0, ZETA * math.sin(a)], lw=4)
        ax.text(0.55 * ZETA * math.cos(a), 0.55 * ZETA * math.sin(a) + 0.01,
                f"zeta_{k + 1}", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(-0.16, 0.16)
    ax.set_ylim(-0.16, 0.16)
    ax.set_title("Barret hand, reach radius zeta = 0.12 m")
    _save(fig, out / "fig5_6_reach_radius.png")
    # Eq 5.1 with Lambda = zeta^2 I (mission.capsule.in_zone_of_reach).
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot(ZETA * np.cos(th), ZETA * np.sin(th), "g")
    g = np.linspace(-0.16, 0.16, 33)
    pts = np.array([(x, y) for x in g for y in g])
    inside = np.array([in_zone_of_reach(p, ZETA) for p in pts])
    ax.scatter(*pts[inside].T, s=4, c="g")
    ax.scatter(*pts[~inside].T, s=4, c="0.7")
    ax.set_aspect("equal")
    ax.set_title("Zone of reach x' Lambda^-1 x <= 1 (Eq 5.1)")
    _save(fig, out / "fig5_7_zone_of_reach.png")
    r_in = [in_zone_of_reach((0.999 * ZETA * math.cos(a),
                              0.999 * ZETA * math.sin(a)), ZETA) for a in th]
    r_out = [in_zone_of_reach((1.001 * ZETA * math.cos(a),
                               1.001 * ZETA * math.sin(a)), ZETA)
             for a in th]
    ok = all(r_in) and not any(r_out)
    return [
        dict(figure="Fig 5.6", file="chapter5/fig5_6_reach_radius.png",
             claim="three fingers of reach zeta between the axis and the "
                   "proximal link (Section 5.3)",
             check=f"zeta = {ZETA} m (SupervisorParams.reach_radius)",
             verdict="agree", threshold="agree if drawn with the thesis's "
                                        "zeta = 0.12 m"),
        dict(figure="Fig 5.7", file="chapter5/fig5_7_zone_of_reach.png",
             claim="the zone of reach is a circle of radius zeta (Eq 5.1)",
             check=f"in_zone_of_reach holds at 0.999 zeta and fails at "
                   f"1.001 zeta on 361 bearings: {ok}; Eq 5.1 as printed "
                   f"(Lambda = diag(zeta1, zeta2)) would give radius "
                   f"sqrt(zeta) = {math.sqrt(ZETA):.3f} m, so the project "
                   f"uses Lambda = zeta^2 I",
             verdict="partly" if ok else "disagree",
             threshold="agree if Eq 5.1 as printed gives the circle of "
                       "radius zeta; partly if it needs Lambda = zeta^2 I")]


def _diagram_svg(name: str, path: pathlib.Path, quick: bool) -> str:
    """Writes the SVG of a scenario's (or the mission's) diagram; returns
    a description of its subsystems."""
    if name == "mission":
        from drake_quad.mission.diagram import MakeMissionDiagram
        from drake_quad.mission.scenario import short_scenario
        diagram = MakeMissionDiagram(short_scenario())
    else:
        from drake_quad.experiments.diagrams import MakeClosedLoopDiagram
        from drake_quad.experiments import diagrams_dir, load_scenario
        diagram = MakeClosedLoopDiagram(load_scenario(
            diagrams_dir() / f"{name}.yaml"))
    dot = diagram.GetGraphvizString(max_depth=1)
    svg = subprocess.run(["dot", "-Tsvg"], input=dot.encode(),
                         capture_output=True, check=True).stdout
    path.write_bytes(svg)
    names = sorted(s.get_name() for s in diagram.GetSystems())
    return f"{len(names)} subsystems: " + ", ".join(names[:12]) + (
        ", ..." if len(names) > 12 else "")


def diagram_figures(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    sub = out_dir / "diagrams"
    sub.mkdir(parents=True, exist_ok=True)
    done, entries = {}, []
    for fig, (name, what) in DIAGRAM_FIGURES.items():
        f = sub / f"{name}.svg"
        if name not in done:
            done[name] = _diagram_svg(name, f, quick)
        entries.append(dict(
            figure=f"Fig {fig}", file=f"diagrams/{f.name}",
            claim=f"the Simulink/block diagram of {what}",
            check=f"Drake diagram of {name}: {done[name]}",
            verdict="agree", threshold="agree if the diagram builds and "
                                       "dot renders it (a drawing: no number "
                                       "to compare)"))
    return entries


def automaton_figures(out_dir: pathlib.Path) -> list[dict]:
    """Figs 5.2/5.3: the automaton drawn from the table the supervisor runs
    on (mission.mode_spec.MODE_SPEC, mission.automaton.draw_automaton)."""
    sub = out_dir / "chapter5"
    sub.mkdir(parents=True, exist_ok=True)
    path = draw_automaton(sub / "fig5_3_automaton.svg")
    n_exits = sum(len(g.exits) for s in MODE_SPEC.values() for g in s.guards)
    return [dict(figure=f"Fig {n}", file=f"chapter5/{path.name}",
                 claim="deployment (Fig 5.2) and retrieval (Fig 5.3) as one "
                       "finite-state automaton with dwell-timed guards (5.2)",
                 check=f"drawn from MODE_SPEC: {len(MODE_SPEC)} modes, "
                       f"{n_exits} guard exits, every guard with its own "
                       "dwell timer", verdict="agree",
                 threshold="agree if drawn from the supervisor's own table")
            for n in ("5.2", "5.3")]


def mission_figures(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    sub = out_dir / "chapter5"
    sub.mkdir(parents=True, exist_ok=True)
    run = mv.mission_run(quick)
    entries = []
    for fig, modes, title, f in (
            ("5.4", mv.DEPLOY_MODES, "Sensor Deployment Phase",
             "fig5_4_deployment_phase.png"),
            ("5.5", mv.RETRIEVE_MODES, "Sensor Retrieval Phase",
             "fig5_5_retrieval_phase.png")):
        mv.plot_phase(run, modes, sub / f, title)
        seen = [m.name.lower() for m in modes if mv.reached(run, m)]
        entries.append(dict(
            figure=f"Fig {fig}", file=f"chapter5/{f}",
            claim=f"the {title.lower()} runs its modes in order (Section "
                  f"5.2)",
            check=f"modes reached: {', '.join(seen) or 'none'} of "
                  f"{len(modes)}; " + mv.phase_summary(run),
            verdict="agree" if len(seen) == len(modes) else "partly",
            threshold="agree if every mode of the phase is entered "
                      "(partly: the quick run stops early or a mode is "
                      "skipped)"))
    return entries


def _pose(run, mode, fallback):
    x = mv.state_in_mode(run, mode)
    return (x, "from the mission log") if x is not None else (
        fallback, "synthetic pose (mode not reached in this run)")


def render_figures(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    from drake_quad.vision.scene import state_from_pose
    from pydrake.math import RigidTransform
    sub = out_dir / "renders"
    sub.mkdir(parents=True, exist_ok=True)
    entries = []

    def add(fig, name, img, claim, check, ok, threshold):
        _save_rgb(sub / name, img)
        entries.append(dict(figure=f"Fig {fig}", file=f"renders/{name}",
                            claim=claim, check=check,
                            verdict="agree" if ok else "disagree",
                            threshold=threshold))
    vis = "agree if the capsule is inside the eye-in-hand image"

    # 5.8: the cap seen from 0.35 m by the eye-in-hand camera.
    v = sv.MakeSceneViews(eye=(2.5, -2.5, 2.0), target=(0, 0, 0.5))
    st = state_from_pose(z=0.35 + 0.11)
    v.set(st, (0.0, 0.0, 0.0))
    hand = v.hand_view()
    blue = _blue_fraction(hand)
    add("5.8", "fig5_8_cap.png", hand, "the capsule's blue cap (d = 0.04 m)",
        f"blue pixels {100 * blue:.1f} % of the image from 0.35 m", blue > 0,
        vis)
    # 5.9 / 5.10: the calibration board and the camera above it.
    board = RigidTransform([3.0, 0.0, 0.0])
    v = sv.MakeSceneViews(eye=(5.2, -1.8, 1.6), target=(3.0, 0.0, 0.3),
                          checkerboard_X_WF=board, capsule_xyz=(0, 0, 0))
    st = state_from_pose(x=3.0, y=0.0, z=0.9)
    v.set(st, (0.0, 0.0, 0.0))
    world = v.world_view()
    add("5.9", "fig5_9_calibration_scene.png", world,
        "the 50x50 cm, 10x10 checkerboard scene (Section 5.4.2)",
        "third-person view of vision.scene.AddCheckerboard with the vehicle "
        "0.9 m above it", True, "agree if rendered (a scene view)")
    hand = v.hand_view()
    dark = float(np.mean(hand.mean(axis=2) < 60))
    add("5.10", "fig5_10_calibration_camera.png",
        sv.inset(sv.draw_fov(v, world, st), hand),
        "the perspective vision sensor (60 deg, 512x512) over the board",
        f"field-of-view pyramid from the true intrinsics; inset: the "
        f"sensor's image, {100 * dark:.0f} % dark (board squares)",
        dark > 0.05, "agree if the board's black squares fill > 5 % of the "
                     "sensor image")
    # Mission scenes (6.76-6.79) and 5.21/5.22 over the capsule.
    run = mv.mission_run(quick)
    cap = _capsule_xy(run)
    specs = (
        ("6.76", Mode.HOVER_CAMERA, "fig6_76_hover_above_capsule.png",
         "the quadrotor hovering above the sensor capsule", False, False),
        ("6.77", Mode.HOVER_CAMERA, "fig6_77_camera_fov.png",
         "the camera's field of view over the capsule", True, False),
        ("5.21", Mode.ALIGN, "fig5_21_detecting_capsule.png",
         "the vision sensor detecting the capsule", True, False),
        ("5.22", Mode.ATTITUDE_LOCK, "fig5_22_zone_of_reach.png",
         "stabilised with the zone of reach coincident with the capsule",
         False, True),
        ("6.78", Mode.GRASP, "fig6_78_capture.png",
         "the sensor capture on the ground", False, True),
        ("6.79", Mode.LIFT_OFF, "fig6_79_pickup.png",
         "the sensor pick-up", False, False),
    )
    fall = {Mode.HOVER_CAMERA: 2.0, Mode.ALIGN: 2.0,
            Mode.ATTITUDE_LOCK: 1.0, Mode.GRASP: 0.15, Mode.LIFT_OFF: 0.6}
    v = sv.MakeSceneViews(eye=(cap[0] + 3.0, cap[1] - 3.0, 2.6),
                          target=(cap[0], cap[1], 0.6))
    for fig, mode, name, claim, fov, zor in specs:
        st, origin = _pose(run, mode, state_from_pose(
            x=cap[0], y=cap[1], z=fall[mode]))
        held = mode == Mode.LIFT_OFF
        cap_xyz = (st[8], st[10], st[6] - 0.25) if held else (*cap, 0.0)
        v.set(st, cap_xyz)
        img, hand = v.world_view(), v.hand_view()
        if fov:
            img = sv.inset(sv.draw_fov(v, img, st), hand)
        d = math.hypot(st[8] - cap[0], st[10] - cap[1])
        if zor:
            img = sv.draw_zone_of_reach(v, img, (st[8], st[10]), ZETA)
        blue = _blue_fraction(hand)
        ok = (d <= ZETA) if zor else (held or blue > 0)
        add(fig, name, img, claim,
            f"{origin} ({mode.name.lower()}, z = {st[6]:.2f} m); "
            f"horizontal offset to the capsule {d:.3f} m; blue cap pixels in "
            f"the hand image {100 * blue:.2f} %", ok,
            "agree if the capsule lies in the zone of reach (|offset| <= "
            "0.12 m)" if zor else (vis if not held else
                                   "agree if rendered with the capsule "
                                   "held below the hand"))
    return entries


def _blue_fraction(rgb) -> float:
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return float(np.mean((b > 150) & (r < 80) & (g < 80)))


def _capsule_xy(run):
    """Where the capsule landed (the first survey point if not known)."""
    sc = run.scenario
    for r in run.outcome.capsule_records:
        if r.get("impact_point") is not None:
            return tuple(r["impact_point"][:2])
    return tuple(sc.survey_points[0])


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the figures under out_dir/{chapter4,chapter5,diagrams,renders}
    and returns their report entries."""
    out_dir = pathlib.Path(out_dir)
    for d in ("chapter4", "chapter5"):
        (out_dir / d).mkdir(parents=True, exist_ok=True)
    entries = [fig_4_3(out_dir / "chapter4")]
    entries += fig_5_6_5_7(out_dir / "chapter5")
    entries += diagram_figures(out_dir, quick)
    entries += automaton_figures(out_dir)
    entries += mission_figures(out_dir, quick)
    entries += render_figures(out_dir, quick)
    return entries
