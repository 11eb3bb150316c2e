"""The closed-loop scenarios among the shipped ones
(:mod:`drake_quad.scenario.catalog`)."""

from __future__ import annotations

import dataclasses
import pathlib

import yaml

from drake_quad.experiments.scenario import Scenario
from drake_quad.scenario.catalog import description, scenarios_dir
from drake_quad.scenario.loading import yaml_load


def is_closed_loop_scenario(path: pathlib.Path) -> bool:
    """True for a closed-loop scenario: a non-empty mapping whose every
    top-level key is a field of :class:`Scenario` (the other kinds of
    scenario have fields of their own)."""
    try:
        data = yaml_load(path.read_text())
    except yaml.YAMLError:
        return False
    fields = {f.name for f in dataclasses.fields(Scenario)}
    return isinstance(data, dict) and bool(data) and set(data) <= fields


def list_scenarios(directory: pathlib.Path | None = None
                   ) -> list[tuple[str, str]]:
    """(name, one-line description) of every closed-loop scenario."""
    directory = scenarios_dir() if directory is None else directory
    rows = []
    for path in sorted(directory.glob("*.yaml")):
        if not is_closed_loop_scenario(path):
            continue
        section = (yaml_load(path.read_text()) or {}).get("section", "")
        text = description(path)
        rows.append((path.stem, f"[{section}] {text}" if section else text))
    return rows
