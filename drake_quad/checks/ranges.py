"""Range checks whose errors name the full field path, in one style.

Every range check of the package (scenario schemas, campaign files, the
plants' parameters, the gains, the Dryden model) uses these helpers, so a
value out of range always reads::

    <path> = <value> is outside <range> [unit]

    check_range("mission.wind.frequency", -1.0, 0.0, 100.0, unit="rad/s")
    # ValueError: mission.wind.frequency = -1.0 is outside [0.0, 100.0] rad/s

A bracket is closed, a parenthesis open (``(0.0, 1.0]``: 0 excluded).
A value of the wrong kind reads ``<path> must be a finite number; got
<value>`` (or ``an integer``, ``true or false``, ...). A dataclass checks
its fields with ``Owner.field`` paths (``QuadrotorParams.mass``);
:func:`reroot` rewrites such a message to the path the value was read from
(``scenario.plant.quad.mass``).

This module imports nothing from drake_quad, so every floor may use it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def interval(lo, hi, *, lo_open: bool = False, hi_open: bool = False) -> str:
    """``[lo, hi]`` with ``(`` / ``)`` for an open end (an infinite end is
    always open)."""
    lo_open = lo_open or lo == -math.inf
    hi_open = hi_open or hi == math.inf
    return (f"{'(' if lo_open else '['}{lo!r}, {hi!r}"
            f"{')' if hi_open else ']'}")


def outside(path: str, value, lo, hi, *, lo_open: bool = False,
            hi_open: bool = False, unit: str = "",
            note: str = "") -> ValueError:
    """The error of a value outside its range (for checks whose bound is
    computed, e.g. a Routh-Hurwitz limit); ``note`` says why, after a
    ``;``."""
    msg = (f"{path} = {value!r} is outside "
           f"{interval(lo, hi, lo_open=lo_open, hi_open=hi_open)}"
           + (f" {unit}" if unit else ""))
    return ValueError(msg + (f"; {note}" if note else ""))


def check_number(path: str, value) -> None:
    """``value`` is a finite number (not a bool)."""
    if not _is_number(value) or not math.isfinite(value):
        raise ValueError(f"{path} must be a finite number; got {value!r}")


def check_range(path: str, value, lo: float, hi: float, *,
                lo_open: bool = False, hi_open: bool = False,
                unit: str = "", note: str = "") -> None:
    """``value`` is a finite number in [lo, hi] (``lo_open``/``hi_open``
    make an end open); ``unit`` (e.g. "rad") follows the range in the
    error, ``note`` says why the range is what it is."""
    check_number(path, value)
    if (value <= lo if lo_open else value < lo) or \
            (value >= hi if hi_open else value > hi):
        raise outside(path, value, lo, hi, lo_open=lo_open, hi_open=hi_open,
                      unit=unit, note=note)


def check_int(path: str, value, lo: int, hi: int, *, unit: str = "") -> None:
    """``value`` is an integer (not a bool) in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{path} must be an integer; got {value!r}")
    if not lo <= value <= hi:
        raise outside(path, value, lo, hi, unit=unit)


def check_choice(path: str, value, allowed: Iterable) -> None:
    """``value`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if isinstance(value, (list, dict)) or value not in allowed:
        raise ValueError(f"{path} = {value!r}; allowed values: "
                         f"{', '.join(repr(a) for a in allowed)}")


def check_bool(path: str, value) -> None:
    """``value`` is true or false."""
    if not isinstance(value, bool):
        raise ValueError(f"{path} must be true or false; got {value!r}")


def check_vector(path: str, value, n: int, lo: float, hi: float, *,
                 names: Sequence[str] | None = None,
                 lo_open: bool = False, unit: str = "") -> None:
    """``value`` is a list of ``n`` numbers, each in [lo, hi]; ``names``
    (optional) says what the entries are in the length error."""
    if isinstance(value, (str, bytes)) or not isinstance(value,
                                                         (list, tuple)):
        raise ValueError(f"{path} must be a list of {n} numbers; "
                         f"got {value!r}")
    if len(value) != n:
        what = f" ({', '.join(names)})" if names else ""
        raise ValueError(f"{path} has {len(value)} entries; need {n}{what}")
    for i, v in enumerate(value):
        check_range(f"{path}[{i}]", v, lo, hi, lo_open=lo_open, unit=unit)


def check_xy(path: str, value, limit: float = 1000.0) -> None:
    """``value`` is a point [x, y] in metres, each within +-limit."""
    check_vector(path, value, 2, -limit, limit, names=("x", "y"), unit="m")


def check_interval(path: str, value, lo: float, hi: float, *,
                   unit: str = "") -> None:
    """``value`` is [low, high] with lo <= low <= high <= hi."""
    check_vector(path, value, 2, lo, hi, names=("low", "high"), unit=unit)
    if value[1] < value[0]:
        raise ValueError(f"{path} = {list(value)!r}: high must be >= low")


def check_names(path: str, mapping: dict, allowed: Iterable[str]) -> None:
    """Every key of ``mapping`` is one of ``allowed`` (e.g. state names)."""
    allowed = tuple(allowed)
    for key in mapping:
        if key not in allowed:
            raise ValueError(f"{path}.{key}: unknown name; allowed names: "
                             f"{', '.join(allowed)}")


def check_fields(obj, ranges: dict, *, default=(0.0, False, math.inf),
                 skip: Iterable[str] = ()) -> None:
    """Each field of the dataclass ``obj`` in its range: ``ranges`` maps a
    field name to ``(lo, lo_open, hi)`` (``default`` for the others);
    paths are ``Owner.field``."""
    owner = type(obj).__name__
    skip = set(skip)
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        lo, lo_open, hi = ranges.get(f.name, default)
        check_range(f"{owner}.{f.name}", getattr(obj, f.name), lo, hi,
                    lo_open=lo_open)


def reroot(error: ValueError, owner: str, path: str) -> ValueError:
    """``error`` with its leading ``owner.`` (a dataclass's own path, e.g.
    ``QuadrotorParams.``) replaced by ``path.``; any other message gets
    ``path: `` in front."""
    msg = str(error)
    if msg.startswith(owner + "."):
        return ValueError(f"{path}.{msg[len(owner) + 1:]}")
    if msg.startswith(path + ".") or msg.startswith(path + ":") or \
            msg.startswith(path + " "):
        return ValueError(msg)
    return ValueError(f"{path}: {msg}")


__all__ = ["check_bool", "check_choice", "check_fields", "check_int",
           "check_interval", "check_names", "check_number", "check_range",
           "check_vector", "check_xy", "interval", "outside", "reroot"]
