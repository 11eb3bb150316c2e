"""``drake-quad reproduce`` entries of the mission package: the automaton of
Figs 5.2/5.3, drawn from the table the supervisor runs on."""

from __future__ import annotations

import pathlib

from drake_quad.mission.automaton import draw_automaton
from drake_quad.mission.mode_spec import MODE_SPEC


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes ``mission/automaton.svg`` under ``out_dir``."""
    path = draw_automaton(pathlib.Path(out_dir) / "mission" / "automaton.svg")
    n_edges = sum(len(g.exits) for s in MODE_SPEC.values() for g in s.guards)
    return [{
        "figure": "Fig 5.2/5.3",
        "file": str(path.relative_to(out_dir)),
        "claim": "deployment (Fig 5.2) and retrieval (Fig 5.3) as one "
                 "finite-state automaton with dwell-timed guards (5.2)",
        "check": f"drawn from MODE_SPEC: {len(MODE_SPEC)} modes, {n_edges} "
                 "guard exits, every guard with its own dwell timer",
    }]
