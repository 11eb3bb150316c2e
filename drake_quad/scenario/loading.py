"""Strict YAML -> typed dataclass loading, reusable for any schema.

The hardware_sim.py pattern: a dataclass *is* the YAML format, and loading
stacks layers: ``defaults <- file <- text overrides``. pydrake's
``yaml_load_typed`` does the typed merge; before it runs, :func:`check_keys`
walks the YAML against the schema so that a misspelt key fails with the full
path of the field (``scenario.wind.alpah: unknown field; known fields:
alpha, beta, frequency``) instead of a bare field name. Every problem is
raised as ``ValueError`` (the CLI turns it into exit code 2).

Use it for your own schema (mission, trajopt, ...)::

    from drake_quad.scenario.loading import load_typed
    cfg = load_typed(MyConfig, filename="diagrams/x.yaml",
                     overrides="{duration: 2}", root="mission")

Schemas must be plain (non-frozen) dataclasses with type hints that
``yaml_load_typed`` understands: float, int, str, bool, list[T],
dict[str, T], typing.Optional[T], nested dataclasses and Drake config
structs (SimulatorConfig, ...). Do not use ``from __future__ import
annotations`` in the schema module. Validate ranges after loading (a
``validate()`` function raising ValueError naming the field), since
``__post_init__`` runs only on the defaults.
"""

from __future__ import annotations

import dataclasses
import pathlib
import types
import typing

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed


def _is_optional(tp) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and \
        type(None) in typing.get_args(tp)


def _unwrap_optional(tp):
    if _is_optional(tp):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return tp


def _schema_fields(tp) -> dict | None:
    """Field name -> type for a dataclass or a Drake config struct."""
    if dataclasses.is_dataclass(tp):
        hints = typing.get_type_hints(tp)
        return {f.name: hints[f.name] for f in dataclasses.fields(tp)}
    fields = getattr(tp, "__fields__", None)  # Drake's bound config structs
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def check_keys(schema, data, path: str) -> None:
    """Raises ValueError naming ``path.key`` for any key not in ``schema``,
    and for a value of the wrong kind (null only where the field is
    Optional)."""
    if data is None:
        if _is_optional(schema):
            return
        raise ValueError(f"{path} must not be null (only optional fields "
                         "may be)")
    schema = _unwrap_optional(schema)
    fields = _schema_fields(schema)
    origin = typing.get_origin(schema)
    if fields is not None:
        if not isinstance(data, dict):
            raise ValueError(
                f"{path} must be a mapping with fields "
                f"{', '.join(fields)}; got {data!r}")
        for key, value in data.items():
            if key not in fields:
                raise ValueError(
                    f"{path}.{key}: unknown field; known fields: "
                    f"{', '.join(fields)}")
            check_keys(fields[key], value, f"{path}.{key}")
    elif origin is list:
        if not isinstance(data, list):
            raise ValueError(f"{path} must be a list; got {data!r}")
        (item,) = typing.get_args(schema)
        for i, value in enumerate(data):
            check_keys(item, value, f"{path}[{i}]")
    elif origin is dict:
        if not isinstance(data, dict):
            raise ValueError(f"{path} must be a mapping; got {data!r}")
        _, item = typing.get_args(schema)
        for key, value in data.items():
            check_keys(item, value, f"{path}.{key}")
    elif schema is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ValueError(f"{path} must be a number; got {data!r}")
    elif schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ValueError(f"{path} must be an integer; got {data!r}")
    elif schema is bool:
        if not isinstance(data, bool):
            raise ValueError(f"{path} must be true or false; got {data!r}")
    elif schema is str:
        if not isinstance(data, str):
            raise ValueError(f"{path} must be a string; got {data!r}")


def _parse(text: str, where: str):
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ValueError(f"{where}: not valid YAML: {e}") from None
    return {} if data is None else data


def load_typed(schema, *, filename: str | pathlib.Path | None = None,
               overrides: str | None = None, defaults=None,
               child_name: str | None = None, root: str = "scenario",
               data: dict | None = None, migrate=None):
    """``defaults <- filename <- data <- overrides`` into a new ``schema``
    object.

    Args:
      schema: the dataclass type.
      filename: a YAML file (optional); ``child_name`` selects one top-level
        key of it when the file holds several documents by name.
      overrides: YAML text merged last (e.g. ``"{duration: 2}"``).
      defaults: the starting object (``schema()`` when None); not mutated.
      root: the name used at the start of error paths.
      data: an already parsed YAML mapping (e.g. from a campaign row).
      migrate: ``migrate(layer, root) -> layer``, applied to each layer
        before the key check: moves deprecated keys to their new place
        (drake_quad.scenario.deprecated).

    Raises ValueError naming the field for unknown keys, wrong types or
    unreadable files. Range checks are the caller's (after loading).
    """
    result = schema() if defaults is None else defaults
    layers = []
    if filename is not None:
        path = pathlib.Path(filename)
        if not path.is_file():
            raise ValueError(f"scenario file {str(path)!r} does not exist")
        text = _parse(path.read_text(), str(path))
        if child_name is not None:
            if not isinstance(text, dict) or child_name not in text:
                raise ValueError(
                    f"{path}: no scenario named {child_name!r}")
            text = text[child_name]
        layers.append((text, str(path)))
    if data is not None:
        layers.append((data, root))
    if overrides:
        layers.append((_parse(overrides, "--scenario_text"),
                       "--scenario_text"))
    for layer, where in layers:
        try:
            if migrate is not None:
                layer = migrate(layer, root)
            check_keys(schema, layer, root)
        except ValueError as e:
            raise ValueError(e if where == root else f"{where}: {e}") \
                from None
        try:
            result = yaml_load_typed(schema=schema, data=yaml.safe_dump(layer),
                                     defaults=result)
        except (RuntimeError, TypeError, ValueError,
                NotImplementedError) as e:
            raise ValueError(f"{where}: {root}: {e}") from None
    return result


def config_values(config) -> tuple:
    """(name, value) of every field of a Drake config struct (e.g.
    SimulatorConfig, which defines no ``==``): what two of them compare
    by."""
    return tuple((f.name, getattr(config, f.name))
                 for f in type(config).__fields__)


def dump_data(obj, schema, *, defaults=None) -> dict:
    """``obj`` as plain YAML data (``yaml_dump_typed``; with ``defaults``,
    only what differs from them), with ``key: null`` written for each
    Optional field left None: ``yaml_dump_typed`` leaves it out, which
    would load back as its default (a null wind as the Eq 3.26 wind)."""
    data = yaml.safe_load(yaml_dump_typed(obj, schema=schema,
                                          defaults=defaults)) or {}
    _write_nulls(obj, defaults, data)
    return data


def _write_nulls(obj, defaults, data: dict) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        default = None if defaults is None else getattr(defaults, f.name)
        if value is None:
            if defaults is None or default is not None:
                data[f.name] = None
        elif dataclasses.is_dataclass(value):
            sub = data.get(f.name)
            if sub is None and defaults is not None:
                sub = {}
            if isinstance(sub, dict):
                _write_nulls(value, default if dataclasses.is_dataclass(
                    default) else None, sub)
                if sub:
                    data[f.name] = sub
