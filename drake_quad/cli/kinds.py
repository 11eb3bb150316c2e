"""The kinds of scenario file, the command that reads each, and
``drake-quad scenarios`` (every shipped file by kind).

A file's kind is found from its fields: the schemas whose fields hold every
top-level key of the file. A file given to the wrong command is refused
naming the command that reads it, before anything is loaded or written.
"""

from __future__ import annotations

import dataclasses
import pathlib

# kind -> (the command that reads it, what such a file describes)
KINDS: dict[str, tuple[str, str]] = {
    "closed-loop": ("drake-quad simulate",
                    "one closed loop of Chapter 6 (plant, controller, "
                    "references, disturbances, figures)"),
    "mission": ("drake-quad mission",
                "a deploy-and-retrieve mission of Chapter 5"),
    "montecarlo": ("drake-quad montecarlo",
                   "a seeded campaign of landings, missions or faults"),
    "trajopt": ("drake-quad trajopt",
                "a Hermite-Simpson trajectory optimisation (Section 4.4)"),
    "transit": ("drake-quad trajopt --transit",
                "optimised transit legs around obstacles (Section 7.3)"),
    "tune": ("drake-quad tune",
             "gain tuning by SQP against step-response bounds (Section 4.6)"),
}


def schemas() -> dict[str, type]:
    """kind -> the dataclass that is its YAML format."""
    from drake_quad.campaigns.mc_schema import MonteCarloConfig
    from drake_quad.campaigns.tune_scenario import TuneScenario
    from drake_quad.experiments.scenario import Scenario
    from drake_quad.mission.scenario import MissionScenario
    from drake_quad.planning.scenario import TrajoptScenario
    from drake_quad.planning.transit_scenario import TransitScenario
    return {"closed-loop": Scenario, "mission": MissionScenario,
            "montecarlo": MonteCarloConfig, "trajopt": TrajoptScenario,
            "transit": TransitScenario, "tune": TuneScenario}


def kinds_of(data) -> list[str]:
    """The kinds whose schema has every top-level key of ``data``."""
    if not isinstance(data, dict) or not data:
        return []
    keys = set(data)
    return [kind for kind, schema in schemas().items()
            if keys <= {f.name for f in dataclasses.fields(schema)}]


def kind_of_file(path: pathlib.Path) -> str | None:
    """The one kind a file fits, else None (none or several)."""
    from drake_quad.scenario.loading import read_scenario_file
    found = kinds_of(read_scenario_file(path))
    return found[0] if len(found) == 1 else None


def _named(kind: str) -> str:
    return f"a {kind} file (read by `{KINDS[kind][0]}`)"


def check_kind(arg, kind: str) -> pathlib.Path:
    """The file of SCENARIO ``arg`` (a path or a shipped name), refused with
    a ValueError when it is a scenario of another kind (naming the command
    that reads it), a folder, missing, empty or only comments."""
    from drake_quad.scenario.catalog import find_scenario
    from drake_quad.scenario.loading import read_scenario_file
    path = find_scenario(arg)
    found = kinds_of(read_scenario_file(path))
    if found and kind not in found:
        others = " or ".join(_named(k) for k in found)
        raise ValueError(f"{path.name} is {others}, not {_named(kind)}")
    return path


def catalogue(kind: str | None = None) -> list[tuple[str, str, str]]:
    """(kind, name, one-line description) of every shipped scenario, by
    kind (``unknown`` for a file no schema takes)."""
    from drake_quad.scenario.catalog import (description, scenario_names,
                                             scenario_file)
    rows = []
    for name in scenario_names():
        path = scenario_file(name)
        k = kind_of_file(path) or "unknown"
        if kind is None or k == kind:
            rows.append((k, name, description(path)))
    order = list(KINDS) + ["unknown"]
    return sorted(rows, key=lambda r: (order.index(r[0]), r[1]))


__all__ = ["KINDS", "catalogue", "check_kind", "kind_of_file", "kinds_of",
           "schemas"]
