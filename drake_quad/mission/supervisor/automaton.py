"""Figs 5.2 (deployment) and 5.3 (retrieval) drawn from the table
:data:`MODE_SPEC` with Graphviz: one node per mode (its controller, camera,
arm and gripper), one edge per guard exit (guard, dwell, branch; timeouts
dashed). Nothing here is drawn by hand: a mode or guard added to the table
appears in the figure."""

from __future__ import annotations

import pathlib

from drake_quad.mission.supervisor.mode_spec import MODE_SPEC
from drake_quad.mission.supervisor.modes import ControllerMode, Mode

# Which figure a mode belongs to (the drawing's clusters).
_CLUSTERS = {
    "Fig 5.2: deployment (5.2.1)": (
        Mode.FLY_TO_SURVEY, Mode.ALTITUDE_ADJUST, Mode.HOVER_RELEASE,
        Mode.RELEASE),
    "Fig 5.3: retrieval (5.2.2)": (
        Mode.FLY_TO_STORED, Mode.HOVER_CAMERA, Mode.ALIGN,
        Mode.ATTITUDE_LOCK, Mode.DESCEND, Mode.TOUCHDOWN, Mode.EXTEND_ARM,
        Mode.GRASP, Mode.LIFT_OFF, Mode.RETRACT),
    "target search (5.4.5)": (Mode.SEARCH_CLIMB, Mode.SEARCH_PATTERN),
}
_CONTROLLER = {ControllerMode.FLIGHT: "flight",
               ControllerMode.LANDING_ADRC: "landing ADRC",
               ControllerMode.MOTORS_OFF: "motors off"}


def _node(mode: Mode) -> str:
    spec = MODE_SPEC[mode]
    attrs = [_CONTROLLER[spec.controller]]
    if spec.camera:
        attrs.append("camera")
    if spec.arm_extended:
        attrs.append("arm out")
    if spec.gripper_open:
        attrs.append("fingers open")
    if spec.flare:
        attrs.append("flare ceiling")
    shape = "doubleoctagon" if spec.terminal else (
        "box" if spec.on_ground else "ellipse")
    label = f"{mode.name}\\n({', '.join(attrs)})"
    return f'  {mode.name} [label="{label}", shape={shape}];'


def automaton_dot() -> str:
    """The automaton as a Graphviz digraph (DOT source)."""
    lines = ["digraph mission_automaton {", "  rankdir=TB;",
             '  node [fontname="Helvetica", fontsize=10];',
             '  edge [fontname="Helvetica", fontsize=8];',
             '  labelloc="t"; label="Mission automaton (thesis Figs 5.2, '
             '5.3) from MODE_SPEC";']
    clustered = set()
    for k, (title, modes) in enumerate(_CLUSTERS.items()):
        lines.append(f'  subgraph cluster_{k} {{ label="{title}";')
        lines += ["  " + _node(m) for m in modes]
        lines.append("  }")
        clustered.update(modes)
    lines += [_node(m) for m in Mode if m not in clustered]
    for mode, spec in MODE_SPEC.items():
        for gd in spec.guards:
            for ex in gd.exits:
                label = gd.name + (f" [{gd.dwell}]" if gd.dwell else "")
                after = getattr(gd.condition, "parameter", None)
                if after is not None:
                    label += f" [t > {after}]"
                if ex.label:
                    label += f"\\n{ex.label}"
                style = "dashed" if gd.kind == "timeout" else "solid"
                lines.append(f'  {mode.name} -> {ex.target.name} '
                             f'[label="{label}", style={style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw_automaton(path) -> pathlib.Path | None:
    """Writes the automaton as SVG to ``path`` (Graphviz ``dot``); None,
    with one warning, where ``dot`` is missing."""
    from drake_quad.analysis.graphviz import dot_to_svg
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return dot_to_svg(automaton_dot(), path)


__all__ = ["automaton_dot", "draw_automaton"]
