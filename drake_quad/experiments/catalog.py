"""The scenario catalogue: the YAML files of ``diagrams/``."""

from __future__ import annotations

import dataclasses
import pathlib

import yaml

from drake_quad.experiments.scenario import Scenario

_NON_CLOSED_LOOP = ("trajopt_", "mission", "vision_")


def diagrams_dir() -> pathlib.Path:
    """The repository's ``diagrams/`` (next to the package), else ./diagrams."""
    here = pathlib.Path(__file__).resolve().parents[2] / "diagrams"
    return here if here.is_dir() else pathlib.Path("diagrams").resolve()


def is_closed_loop_scenario(path: pathlib.Path) -> bool:
    """True for the closed-loop scenarios: not trajopt_*, mission*, vision_*,
    and every top-level key a field of :class:`Scenario` (other helpers keep
    their own YAML formats in diagrams/ too)."""
    if path.stem.startswith(_NON_CLOSED_LOOP):
        return False
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        return False
    fields = {f.name for f in dataclasses.fields(Scenario)}
    return isinstance(data, dict) and bool(data) and set(data) <= fields


def list_scenarios(directory: pathlib.Path | None = None
                   ) -> list[tuple[str, str]]:
    """(name, one-line description) of every closed-loop scenario."""
    directory = diagrams_dir() if directory is None else directory
    rows = []
    for path in sorted(directory.glob("*.yaml")):
        if not is_closed_loop_scenario(path):
            continue
        try:
            data = yaml.safe_load(path.read_text()) or {}
            text = data.get("description", "") if isinstance(data, dict) \
                else ""
            section = data.get("section", "") if isinstance(data, dict) \
                else ""
        except yaml.YAMLError:
            text, section = "(unreadable YAML)", ""
        rows.append((path.stem, f"[{section}] {text}" if section else text))
    return rows


def scenario_path(name_or_path: str) -> pathlib.Path:
    """A file path as given, else ``diagrams/<name>.yaml``."""
    p = pathlib.Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    return diagrams_dir() / f"{name_or_path}.yaml"
