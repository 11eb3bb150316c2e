"""Scalar functions that work on float, AutoDiffXd and symbolic Expression.

The plant's dynamics are written once, on lists of scalars; these helpers pick
the fastest implementation per scalar type (``math`` for float, ``numpy``
for float arrays, ``pydrake.math`` for AutoDiffXd and Expression). A float
ndarray entry stands for one scalar per sample of a batch (a block of
width n > 1, drake_quad.plants.width, runs the same equations that way).
"""

from __future__ import annotations

import math

import numpy as np
import pydrake.math as dm
from pydrake.symbolic import Expression, if_then_else


def sin(v):
    if isinstance(v, float):
        return math.sin(v)
    if isinstance(v, np.ndarray) and v.dtype.kind == "f":  # a batch (float rows)
        return np.sin(v)
    return dm.sin(v)


def cos(v):
    if isinstance(v, float):
        return math.cos(v)
    if isinstance(v, np.ndarray) and v.dtype.kind == "f":  # a batch (float rows)
        return np.cos(v)
    return dm.cos(v)


def sqrt(v):
    if isinstance(v, float):
        return math.sqrt(v)
    if isinstance(v, np.ndarray) and v.dtype.kind == "f":  # a batch (float rows)
        return np.sqrt(v)
    return dm.sqrt(v)


def where_positive(v, a, b):
    """``a`` where ``v > 0`` else ``b`` (a symbolic if-then-else on Expression)."""
    if isinstance(v, float):
        return a if v > 0.0 else b
    if isinstance(v, np.ndarray) and v.dtype.kind == "f":  # a batch (float rows)
        return np.where(v > 0.0, a, b)
    if isinstance(v, Expression):
        return if_then_else(v > 0.0, a, b)
    return a if v.value() > 0.0 else b


def relu(v):
    """max(v, 0) for any scalar type."""
    if isinstance(v, float):  # the same value as below, one call fewer
        return v if v > 0.0 else 0.0 * v
    return where_positive(v, v, 0.0 * v)


def maximum(a, b):
    """max(a, b) for any scalar type."""
    return where_positive(a - b, a, b)
