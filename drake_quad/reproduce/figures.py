"""Figures of Chapters 4 and 5, the Simulink diagrams of Section 6.7 and
the VREP scenes, for ``drake-quad reproduce``:

- Fig 4.3 landing profiles L1-L5 (Eq 4.85, control.landing_profile);
- Figs 4.2, 4.5, 5.13: drawn from the project's models
  (:mod:`~drake_quad.reproduce.illustrations`);
- Fig 4.1, 5.1, 6.68-6.75: the Drake diagrams as SVG (GetGraphvizString +
  dot) standing for the thesis's block/Simulink diagrams;
- Figs 5.2/5.3: drawn from MODE_SPEC by mission.automaton.draw_automaton;
- Figs 5.4/5.5: the phases from a mission log (reproduce.mission_views);
- Fig 5.7: the zone of reach of Eq 5.1;
- Figs 5.8-5.10, 5.21, 5.22, 6.76-6.79: rendered views
  (:mod:`~drake_quad.reproduce.render_figures`).

Every entry carries the rule that judges it and the values it read.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from drake_quad.analysis.graphviz import dot_to_svg
from drake_quad.mission.supervisor.automaton import automaton_dot, draw_automaton
from drake_quad.mission.supervisor.mode_spec import MODE_SPEC
from drake_quad.reproduce import illustrations, render_figures
from drake_quad.reproduce import mission_views as mv
from drake_quad.reproduce.claim import register
from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

ZETA = render_figures.ZETA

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

PROFILES = register("figure_4.3", Rule(
    ThesisPhrase("is a constant tuned to set the desired height of the "
                 "quadrotor above ground after landing", "4.3.3", 1470),
    agree=(Bound("max_end_height_error", "<=", 1e-6, "m"),),
    interval="z_L at t = 60 s of the five profiles of Fig 4.3",
    why="alpha gamma / (1 + gamma), the limit of Eq 4.85 (closed_forms)"))
ZONE = register("figure_5.7", Rule(
    figure_phrase("5.7"),
    agree=(Bound("circle_of_radius_zeta", "==", True),
           Bound("printed_radius_error", "<=", 1e-9, "m")),
    partly=((Bound("circle_of_radius_zeta", "==", True),),),
    interval="361 bearings at 0.999 zeta and 1.001 zeta",
    why="partly: the circle needs Lambda = zeta^2 I; Eq 5.1 as printed "
        "(Lambda = diag(zeta1, zeta2)) has radius sqrt(zeta)"))
DIAGRAM = register("figure_diagram", Rule(
    ThesisPhrase("The Figures 6.68 to 6.79 show different Simulink models "
                 "and VREP scenes used in the verification of the control "
                 "structures", "6.7", 2536),
    agree=(Bound("subsystems", ">=", 5), Bound("svg_bytes", ">", 0, "B")),
    interval="the built Drake diagram", why="a drawing: it builds, every "
                                            "subsystem named, dot renders it"))
AUTOMATON = register("figure_automaton", Rule(
    ThesisPhrase("a finite state map is defined in Figure 5.3", "5.2", 1737),
    agree=(Bound("modes_missing", "<=", 0),),
    interval="every mode of MODE_SPEC (the supervisor's table)",
    why="drawn from the table the supervisor runs on"))
PHASE = register("figure_phase", Rule(
    ThesisPhrase("There are two phases in the overall system with each "
                 "having specific modes of operation", "5.2", 1737),
    agree=(Bound("modes_entered", ">=", 1.0),),
    interval="the short mission's mode log (fraction of the phase's modes "
             "entered)", why="every mode of the phase"))


def _save(fig, path):
    import matplotlib.pyplot as plt
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_4_3(out: pathlib.Path) -> dict:
    import matplotlib.pyplot as plt

    from drake_quad.control import PROFILES as L, landing_profile
    from drake_quad.reproduce.closed_forms import profile_final_height
    t = np.linspace(0.0, 3.0, 601)
    fig, ax = plt.subplots(figsize=(7, 4))
    ends = []
    for name, p in L.items():
        z, _, _ = landing_profile(t, p)
        ax.plot(t, z, label=f"{name}: alpha {p.alpha:g}, beta {p.beta:g}, "
                f"c {p.c:g}, gamma {p.gamma:g}")
        ends.append((name, float(landing_profile(60.0, p)[0]),
                     profile_final_height(p.alpha, p.gamma)))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("z_L [m]")
    ax.legend(fontsize=7)
    ax.set_title("Quadrotor Landing Profiles (Eq 4.85)")
    _save(fig, out / "fig4_3_landing_profiles.png")
    err = max(abs(a - b) for _, a, b in ends)
    return dict(
        figure="Fig 4.3", file="chapter4/fig4_3_landing_profiles.png",
        rule=PROFILES, values={"max_end_height_error": err},
        claim="Eq 4.85 descends from alpha and ends at alpha gamma/(1 + "
              "gamma) (L1: 0.150 m, the skid height)",
        check="final heights " + ", ".join(f"{n} {a:.3f} m" for n, a, _
                                           in ends),
        phrase=figure_phrase("4.3"))


def fig_5_7(out: pathlib.Path) -> dict:
    import matplotlib.pyplot as plt
    from drake_quad.mission.capsules.physics import in_zone_of_reach
    th = np.linspace(0.0, 2.0 * math.pi, 361)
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
    ok = (all(in_zone_of_reach((0.999 * ZETA * math.cos(a),
                                0.999 * ZETA * math.sin(a)), ZETA)
              for a in th)
          and not any(in_zone_of_reach((1.001 * ZETA * math.cos(a),
                                        1.001 * ZETA * math.sin(a)), ZETA)
                      for a in th))
    printed = math.sqrt(ZETA)
    return dict(
        figure="Fig 5.7", file="chapter5/fig5_7_zone_of_reach.png",
        rule=ZONE, values={"circle_of_radius_zeta": ok,
                           "printed_radius_error": abs(printed - ZETA)},
        claim="the zone of reach is a circle of radius zeta (Eq 5.1)",
        check=f"in_zone_of_reach holds at 0.999 zeta and fails at 1.001 zeta "
              f"on 361 bearings: {ok}; Eq 5.1 as printed gives radius "
              f"sqrt(zeta) = {printed:.3f} m, so the project uses Lambda = "
              f"zeta^2 I", phrase=figure_phrase("5.7"))


def _diagram_svg(name: str, path: pathlib.Path) -> tuple:
    """Writes the SVG of a scenario's (or the mission's) diagram (the .dot
    text where graphviz is missing); returns (subsystem names, bytes
    written)."""
    if name == "mission":
        from drake_quad.mission.diagram import MakeMissionDiagram
        from drake_quad.mission.scenario import short_scenario
        diagram = MakeMissionDiagram(short_scenario())
    else:
        from drake_quad.experiments import load_scenario
        from drake_quad.experiments.diagrams import MakeClosedLoopDiagram
        from drake_quad.scenario.catalog import scenario_file
        diagram = MakeClosedLoopDiagram(load_scenario(scenario_file(name)))
    dot = diagram.GetGraphvizString(max_depth=1)
    written = dot_to_svg(dot, path)
    if written is None:
        written = path.with_suffix(".dot")
        written.write_text(dot)
    return (sorted(s.get_name() for s in diagram.GetSystems()),
            written.stat().st_size)


def diagram_figures(out_dir: pathlib.Path) -> list[dict]:
    sub = out_dir / "diagrams"
    sub.mkdir(parents=True, exist_ok=True)
    done, entries = {}, []
    for fig, (name, what) in DIAGRAM_FIGURES.items():
        f = sub / f"{name}.svg"
        if name not in done:
            done[name] = _diagram_svg(name, f)
        names, size = done[name]
        entries.append(dict(
            figure=f"Fig {fig}", file=f"diagrams/{f.name}", rule=DIAGRAM,
            values={"subsystems": len(names), "svg_bytes": size},
            claim=f"the Simulink/block diagram of {what}",
            check=f"Drake diagram of {name}: {len(names)} subsystems: "
                  + ", ".join(names[:12]) + (", ..." if len(names) > 12
                                             else ""),
            phrase=figure_phrase(fig)))
    return entries


def automaton_figures(out_dir: pathlib.Path) -> list[dict]:
    """Figs 5.2/5.3: the automaton drawn from the table the supervisor runs
    on (mission.mode_spec.MODE_SPEC, mission.automaton.draw_automaton)."""
    sub = out_dir / "chapter5"
    sub.mkdir(parents=True, exist_ok=True)
    path = draw_automaton(sub / "fig5_3_automaton.svg")
    dot = automaton_dot()
    if path is None:  # no graphviz: the Graphviz text instead
        path = sub / "fig5_3_automaton.dot"
        path.write_text(dot)
    missing = [m for m in MODE_SPEC if m.name not in dot]
    n_exits = sum(len(g.exits) for s in MODE_SPEC.values() for g in s.guards)
    return [dict(figure=f"Fig {n}", file=f"chapter5/{path.name}",
                 rule=AUTOMATON, values={"modes_missing": len(missing)},
                 claim="deployment (Fig 5.2) and retrieval (Fig 5.3) as one "
                       "finite-state automaton with dwell-timed guards (5.2)",
                 check=f"drawn from MODE_SPEC: {len(MODE_SPEC)} modes "
                       f"({len(missing)} missing from the drawing), "
                       f"{n_exits} guard exits",
                 phrase=figure_phrase(n))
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
            figure=f"Fig {fig}", file=f"chapter5/{f}", rule=PHASE,
            values={"modes_entered": len(seen) / len(modes)},
            claim=f"the {title.lower()} runs its modes in order (Section "
                  f"5.2)",
            check=f"modes reached: {', '.join(seen) or 'none'} of "
                  f"{len(modes)}; " + mv.phase_summary(run),
            phrase=figure_phrase(fig)))
    return entries


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the figures under out_dir/{chapter4,chapter5,diagrams,renders}
    and returns their report entries."""
    out_dir = pathlib.Path(out_dir)
    for d in ("chapter4", "chapter5"):
        (out_dir / d).mkdir(parents=True, exist_ok=True)
    entries = [fig_4_3(out_dir / "chapter4"), fig_5_7(out_dir / "chapter5")]
    entries += illustrations.reproduce(out_dir, quick)
    entries += diagram_figures(out_dir)
    entries += automaton_figures(out_dir)
    entries += mission_figures(out_dir, quick)
    entries += render_figures.reproduce(out_dir, quick)
    return entries
