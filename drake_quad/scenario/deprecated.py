"""YAML keys that have a new name: read for one release, with a warning.

A schema's loader passes its ``migrate(data, path) -> data`` to
:func:`drake_quad.scenario.loading.load_typed`, which applies it to every
layer (file, mapping, ``--scenario-text``) before the strict key check; the
migration moves each old key to its new place with :func:`move_key` and
warns once per key with :class:`DeprecatedKeyWarning`, naming both::

    scenario.random_seed is deprecated; use scenario.seed. The old key is
    read for one more release.

The warning is a ``FutureWarning`` (shown to users by default, unlike
``DeprecationWarning``): the keys are written by users, not by code.
"""

from __future__ import annotations

import copy
import warnings


class DeprecatedKeyWarning(FutureWarning):
    """An old YAML key was read; the message names the key to write."""


def warn_deprecated(old: str, new: str, *, how: str = "") -> None:
    """Warns that ``old`` (a full path) is deprecated in favour of ``new``
    (``how``: what the value becomes, when it is not copied as is)."""
    warnings.warn(
        f"{old} is deprecated; use {new}" + (f" ({how})" if how else "")
        + ". The old key is read for one more release.",
        DeprecatedKeyWarning, stacklevel=3)


def set_path(data: dict, dotted: str, value, path: str) -> None:
    """``data[a][b]... = value`` for ``dotted = "a.b..."``, creating the
    mappings on the way; ValueError naming ``path.dotted`` if the key is
    already set (the old and the new key both given)."""
    *heads, last = dotted.split(".")
    node = data
    for h in heads:
        node = node.setdefault(h, {})
        if not isinstance(node, dict):
            raise ValueError(f"{path}.{h} must be a mapping; got {node!r}")
    if last in node:
        raise ValueError(f"{path}.{dotted} is given twice (once under a "
                         "deprecated key); keep only the new key")
    node[last] = value


def move_key(data: dict, path: str, old: str, new: str, *,
             convert=None, how: str = "") -> dict:
    """``data`` (a copy) with ``old`` moved to ``new`` (dotted, relative to
    ``path``; ``convert(value)`` gives the new value), warning once."""
    if not isinstance(data, dict) or old not in data:
        return data
    data = copy.deepcopy(data)
    value = data.pop(old)
    warn_deprecated(f"{path}.{old}", f"{path}.{new}", how=how)
    set_path(data, new, value if convert is None else convert(value), path)
    return data


__all__ = ["DeprecatedKeyWarning", "move_key", "set_path",
           "warn_deprecated"]
