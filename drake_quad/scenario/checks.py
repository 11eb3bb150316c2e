"""Range checks whose errors name the full field path.

One helper per kind of value, used by every scenario schema (closed loop,
mission, trajopt, tune, Monte Carlo) after loading. Each raises
``ValueError`` that starts with the field's full path and gives the allowed
values::

    check_range("mission.wind.frequency", -1.0, 0.0, 100.0)
    # ValueError: mission.wind.frequency = -1.0 is outside the allowed
    #             range [0.0, 100.0]

This module imports nothing from drake_quad, so every floor may use it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def check_range(path: str, value, lo: float, hi: float, *,
                lo_open: bool = False, hi_open: bool = False,
                unit: str = "") -> None:
    """``value`` is a finite number in [lo, hi] (``lo_open``/``hi_open``
    make an end open); ``unit`` (e.g. "rad") follows the range in the
    error."""
    if not _is_number(value) or not math.isfinite(value):
        raise ValueError(f"{path} must be a finite number; got {value!r}")
    if (value <= lo if lo_open else value < lo) or \
            (value >= hi if hi_open else value > hi):
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{path} = {value!r} is outside the allowed range "
                         f"{left}{lo}, {hi}{right}"
                         + (f" {unit}" if unit else ""))


def check_int(path: str, value, lo: int, hi: int) -> None:
    """``value`` is an integer (not a bool) in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{path} must be an integer; got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{path} = {value!r} is outside the allowed range "
                         f"[{lo}, {hi}]")


def check_choice(path: str, value, allowed: Iterable) -> None:
    """``value`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise ValueError(f"{path} = {value!r}; allowed values: "
                         f"{', '.join(repr(a) for a in allowed)}")


def check_bool(path: str, value) -> None:
    """``value`` is true or false."""
    if not isinstance(value, bool):
        raise ValueError(f"{path} must be true or false; got {value!r}")


def check_vector(path: str, value, n: int, lo: float, hi: float, *,
                 names: Sequence[str] | None = None,
                 lo_open: bool = False) -> None:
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
        check_range(f"{path}[{i}]", v, lo, hi, lo_open=lo_open)


def check_xy(path: str, value, limit: float = 1000.0) -> None:
    """``value`` is a point [x, y] in metres, each within +-limit."""
    check_vector(path, value, 2, -limit, limit, names=("x", "y"))


def check_interval(path: str, value, lo: float, hi: float) -> None:
    """``value`` is [low, high] with lo <= low <= high <= hi."""
    check_vector(path, value, 2, lo, hi, names=("low", "high"))
    if value[1] < value[0]:
        raise ValueError(f"{path} = {list(value)!r}: high must be >= low")


def check_names(path: str, mapping: dict, allowed: Iterable[str]) -> None:
    """Every key of ``mapping`` is one of ``allowed`` (e.g. state names)."""
    allowed = tuple(allowed)
    for key in mapping:
        if key not in allowed:
            raise ValueError(f"{path}.{key}: unknown name; allowed names: "
                             f"{', '.join(allowed)}")


__all__ = ["check_bool", "check_choice", "check_int", "check_interval",
           "check_names", "check_range", "check_vector", "check_xy"]
