"""The shipped scenarios: the YAML files of ``drake_quad/scenarios``.

They are package data, found through :mod:`importlib.resources`, so an
installed package (editable or not, inside or outside a checkout) finds
them. Every command takes a scenario the same way: a path to a file, or the
name of a shipped one (``adrc_plant_b_wind`` or ``adrc_plant_b_wind.yaml``, and
``diagrams/<name>.yaml`` is read as the name too). ``drake-quad scenarios``
lists them.
"""

from __future__ import annotations

import importlib.resources
import pathlib

from drake_quad.scenario.yaml_text import yaml_load

_PACKAGE = "drake_quad"
_FOLDER = "scenarios"
_OLD_FOLDER = "diagrams"
_WIDTH = 100  # characters of a description taken from a comment


def scenarios_dir() -> pathlib.Path:
    """The folder of the shipped scenario files (package data)."""
    root = importlib.resources.files(_PACKAGE) / _FOLDER
    path = pathlib.Path(str(root))
    if not path.is_dir():
        raise RuntimeError(f"the package data folder {path} is missing; "
                           "reinstall drake_quad")
    return path


def scenario_names() -> list[str]:
    """The names (file stems) of every shipped scenario, sorted."""
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def scenario_file(name: str) -> pathlib.Path:
    """The shipped file of scenario ``name`` (with or without ``.yaml``).
    ValueError names the known scenarios when there is none."""
    stem = name[:-5] if name.endswith(".yaml") else name
    path = scenarios_dir() / f"{stem}.yaml"
    if not path.is_file():
        raise ValueError(
            f"no such file and no shipped scenario named {name!r} "
            "(`drake-quad scenarios` lists them)")
    return path


def find_scenario(arg: str | pathlib.Path) -> pathlib.Path:
    """A scenario given as a path (an existing file) or as a shipped name.

    A folder is refused (ValueError); so is a name that is neither."""
    path = pathlib.Path(arg)
    if path.is_dir():
        raise ValueError(f"{str(arg)!r} is a folder, not a scenario file")
    if path.is_file():
        return path
    if path.parent.name == _OLD_FOLDER and len(path.parts) == 2:
        return scenario_file(path.name)
    if len(path.parts) == 1:
        return scenario_file(path.name)
    raise ValueError(f"scenario file {str(arg)!r} does not exist")


def description(path: pathlib.Path) -> str:
    """A file's one-line description: its ``description`` field, else the
    first sentence of its leading comment."""
    text = path.read_text(encoding="utf-8")
    try:
        data = yaml_load(text)
    except Exception:  # an unreadable file is listed, not fatal
        data = None
    if isinstance(data, dict) and isinstance(data.get("description"), str):
        return data["description"].strip()
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    words = " ".join(lines).strip().split(". ", 1)[0].rstrip(".")
    if len(words) > _WIDTH:
        words = words[:_WIDTH].rsplit(" ", 1)[0].rstrip(",;") + " ..."
    return words


__all__ = ["description", "find_scenario", "scenario_file", "scenario_names",
           "scenarios_dir"]
