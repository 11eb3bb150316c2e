"""Scalar functions that work on float, AutoDiffXd and symbolic Expression.

The plant's dynamics are written once, on lists of scalars; these helpers pick
the fastest implementation per scalar type (``math`` for float, ``pydrake.math`` for AutoDiffXd and
Expression).
"""

from __future__ import annotations

import math

import pydrake.math as dm
from pydrake.symbolic import Expression, if_then_else


def sin(v):
    return math.sin(v) if isinstance(v, float) else dm.sin(v)


def cos(v):
    return math.cos(v) if isinstance(v, float) else dm.cos(v)


def sqrt(v):
    return math.sqrt(v) if isinstance(v, float) else dm.sqrt(v)


def where_positive(v, a, b):
    """``a`` where ``v > 0`` else ``b`` (a symbolic if-then-else on Expression)."""
    if isinstance(v, float):
        return a if v > 0.0 else b
    if isinstance(v, Expression):
        return if_then_else(v > 0.0, a, b)
    return a if v.value() > 0.0 else b


def relu(v):
    """max(v, 0) for any scalar type."""
    return where_positive(v, v, 0.0 * v)


def maximum(a, b):
    """max(a, b) for any scalar type."""
    return where_positive(a - b, a, b)
