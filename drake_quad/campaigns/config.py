"""Strict loading of campaign files (``drake_quad/scenarios/tune_*.yaml``, ``drake_quad/scenarios/mc_*.yaml``)
into frozen dataclasses.

Every problem is a ``ValueError`` whose message starts with the path of the
field (``montecarlo.wind.dryden.wind_speed_20ft: ...``): unknown keys, wrong
types, out-of-range numbers, a file that is not YAML or not a mapping. The
CLI turns it into exit code 2 before any output folder exists.

The dataclasses validate their own ranges in ``__post_init__``; this module
only maps YAML onto them (nested dataclasses by their default's type, lists
to tuples) and checks the basic type of each scalar against the annotation.
"""

from __future__ import annotations

import dataclasses
import math



def check_number(owner: str, name: str, value, lo: float, hi: float, *,
                 lo_open: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{owner}.{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")
    if (value <= lo if lo_open else value < lo) or value > hi:
        left = "(" if lo_open else "["
        raise ValueError(f"{owner}.{name} = {value!r} is outside the allowed "
                         f"range {left}{lo}, {hi}]")


def check_int(owner: str, name: str, value, lo: int, hi: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{owner}.{name} must be an integer, got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{owner}.{name} = {value!r} is outside the allowed "
                         f"range [{lo}, {hi}]")


def check_choice(owner: str, name: str, value, allowed) -> None:
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{owner}.{name} = {value!r}; allowed values: "
                         f"{', '.join(map(str, allowed))}")


def check_mapping(path: str, data) -> dict:
    if not isinstance(data, dict):
        raise ValueError(f"{path} must be a mapping, got "
                         f"{type(data).__name__}")
    for k in data:
        if not isinstance(k, str):
            raise ValueError(f"{path}: key {k!r} is not a string")
    return data


def check_keys(path: str, data: dict, allowed) -> None:
    for k in data:
        if k not in allowed:
            raise ValueError(f"{path}.{k}: unknown field; known fields: "
                             f"{', '.join(sorted(allowed))}")


_SCALARS = {"float": (int, float), "int": (int,), "str": (str,),
            "bool": (bool,)}


def _check_scalar(path: str, annotation: str, value) -> None:
    parts = [p.strip() for p in str(annotation).split("|")]
    if "None" in parts and value is None:
        return
    kinds = [p for p in parts if p in _SCALARS]
    if not kinds:
        return
    ok = False
    for kind in kinds:
        types = _SCALARS[kind]
        if kind in ("float", "int") and isinstance(value, bool):
            continue
        if isinstance(value, types):
            ok = True
    if not ok:
        raise ValueError(f"{path} must be of type {annotation}, got "
                         f"{value!r} ({type(value).__name__})")


def _default_of(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore
        return f.default_factory()  # type: ignore
    return dataclasses.MISSING


def from_mapping(cls, data, path: str, *, special: dict | None = None):
    """Builds dataclass ``cls`` from ``data`` strictly. ``special`` maps a
    field name to ``fn(value, path) -> value`` for fields needing custom
    parsing (dicts of dataclasses, ...)."""
    data = check_mapping(path, {} if data is None else data)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    check_keys(path, data, fields)
    kwargs = {}
    for name, value in data.items():
        f, sub = fields[name], f"{path}.{name}"
        default = _default_of(f)
        if special and name in special:
            kwargs[name] = special[name](value, sub)
        elif dataclasses.is_dataclass(default):
            kwargs[name] = from_mapping(type(default), value, sub)
        elif isinstance(default, tuple) or str(f.type).startswith("tuple"):
            if not isinstance(value, (list, tuple)):
                raise ValueError(f"{sub} must be a list, got {value!r}")
            kwargs[name] = tuple(tuple(v) if isinstance(v, list) else v
                                 for v in value)
        else:
            _check_scalar(sub, f.type, value)
            kwargs[name] = value
    missing = [n for n, f in fields.items() if n not in kwargs
               and _default_of(f) is dataclasses.MISSING]
    if missing:
        raise ValueError(f"{path}: missing required field(s): "
                         f"{', '.join(missing)}")
    try:
        return cls(**kwargs)
    except ValueError as e:
        raise ValueError(_with_path(str(e), path, fields)) from None
    except TypeError as e:
        raise ValueError(f"{path}: {e}") from None


def _with_path(msg: str, path: str, fields) -> str:
    """Rewrites ``Owner.field ...`` (a dataclass's own message) as
    ``path.field ...``; other messages get ``path: `` in front."""
    if msg.startswith(path + ".") or msg.startswith(path + ":"):
        return msg
    token = msg.split(" ", 1)[0].rstrip(":")
    if "." in token:
        # The segment that names one of our fields: from there on, keep it.
        parts = token.split(".")
        for i, part in enumerate(parts):
            if part.split("[", 1)[0] in fields:
                return f"{path}.{'.'.join(parts[i:])}" + msg[len(token):]
    return f"{path}: {msg}"


def load_yaml(filename) -> dict:
    """Reads a YAML mapping (a path or a shipped scenario's name); any
    problem is a ValueError naming the file."""
    from drake_quad.scenario.loading import read_scenario_file
    data = read_scenario_file(filename)
    if not isinstance(data, dict):
        raise ValueError(f"{filename}: the file must hold a mapping of "
                         f"fields, got {type(data).__name__}")
    return data
