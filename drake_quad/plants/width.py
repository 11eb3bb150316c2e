"""A batch is a width: one system per block, ``n`` samples side by side.

Every block that the campaigns fly in batches (plant, mixer, wind, noise,
IMU, arm, the controllers, the supervisor, the capsules, the camera) is one
LeafSystem (or Diagram) with a keyword ``n`` (default 1). Its vector ports
are component-major: entry i of sample j sits at i n + j (an (size, n)
array flattened in C order), so a row is one entry of every sample and at
n = 1 a port is exactly the single system's port.

One implementation serves every width. :func:`rows` views a port value as
the rows the equations take: plain Python floats at n = 1 (the fast path of
a single simulation: ``math`` on floats is several times faster than numpy
on tiny arrays) and (n,) float arrays at n > 1 (drake_quad.plants.
scalar_math dispatches ``sin``, ``sqrt``, ``where_positive`` ... on either).
:func:`flat` turns the rows an equation returns back into a port value.

A sample that has finished (DONE, landed) or diverged is *frozen*: the
blocks whose work would otherwise go on for it (the plant's derivatives,
the mixer's per-sample desaturation, the mission logic's transitions, the
capsules' attachment steps, the camera's renders) have an optional vector
input port ``frozen`` (n entries, > 0.5 = frozen; disconnected: no sample
is frozen). A diagram of width n > 1 feeds them all from one
:class:`SampleMask` named ``sample_frozen`` (:func:`AddSampleMask`); the
run loop freezes samples by setting that source's parameter in the context
(:func:`FreezeSamples`), so the flags live in the Context like every other
run-time value: a change invalidates what depends on it, and two contexts
of one diagram never share them. The mask's output depends on its
parameter alone, not on time (a ``ConstantVectorSource``'s output does, by
Drake's default prerequisites), so the caches fed by it (the mixer's mix,
the supervisor's outputs) stay valid across the integrator's stages.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem, NumericParameterIndex

# The input port name of a block's per-sample frozen flags.
FROZEN_PORT = "frozen"
# The name of the one source of those flags in a diagram of width n > 1.
SAMPLE_MASK = "sample_frozen"


def check_width(n, owner: str) -> int:
    """``n`` as an int >= 1, else ValueError naming ``owner``'s ``n``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"{owner}.n = {n!r} is outside [1, inf) "
                         "(an integer number of samples)")
    return int(n)


def check_sample(j, n: int, owner: str) -> int:
    """Sample index ``j`` as an int in [0, n), else ValueError naming
    ``owner``."""
    if isinstance(j, bool) or not (isinstance(j, (int, np.integer))
                                   and 0 <= j < n):
        raise ValueError(f"{owner}: sample j = {j!r} must be an integer in "
                         f"[0, {n})")
    return int(j)


def per_sample(value, n: int, kind, owner: str) -> list:
    """The ``n`` per-sample values of a constructor argument: ``value`` n
    times when it is one ``kind`` (every sample's), else its entries (a
    sequence of exactly n ``kind``, one per sample); ValueError naming
    ``owner`` (the argument, e.g. ``"Supervisor.plan"``) otherwise."""
    if isinstance(value, kind):
        return [value] * n
    values = list(value) if isinstance(value, (list, tuple)) else None
    if values is None or len(values) != n or not all(
            isinstance(v, kind) for v in values):
        raise ValueError(f"{owner} must be one {kind.__name__} or a sequence "
                         f"of n = {n} of them (one per sample); got "
                         f"{type(value).__name__}"
                         + ("" if values is None else f" of {len(values)}"))
    return values


def rows(value, size: int, n: int) -> list:
    """The ``size`` rows of a component-major port value of width ``n``:
    Python floats at n = 1, (n,) float arrays (views) at n > 1."""
    if n == 1:
        return value.tolist()
    return list(np.asarray(value).reshape(size, n))


def flat(values) -> np.ndarray:
    """The component-major vector of rows (floats or (n,) arrays), the
    inverse of :func:`rows`."""
    return np.asarray(values, dtype=float).ravel()


def stack_samples(values) -> np.ndarray:
    """The component-major vector of n per-sample vectors ``values`` (each
    of one size; n = 1: the one vector itself), the inverse of
    :func:`sample_column`."""
    if len(values) == 1:
        return np.asarray(values[0], dtype=float)
    return np.array(values, dtype=float).T.ravel()


def row_of(values):
    """n per-sample scalars as the value of an n-entry port: the float
    itself at n = 1 (for :func:`set_output`), else the sequence."""
    return values[0] if len(values) == 1 else values


def set_output(output, value) -> None:
    """Writes ``value`` into a vector output ``output``: a float (the one
    entry of a port of width 1, written by SetAtIndex: the cheapest write
    on a single simulation's per-tick path) or a vector."""
    if isinstance(value, float):
        output.SetAtIndex(0, value)
    else:
        output.SetFromVector(value)


def sample_column(value, j: int, n: int) -> np.ndarray:
    """Sample ``j``'s entries (a copy) of a component-major vector of
    width ``n``."""
    v = np.asarray(value)
    return v.reshape(-1, n)[:, j].copy()


def frozen_mask(port, context, n: int) -> np.ndarray:
    """The (n,) boolean frozen flags read from a block's ``frozen`` input
    ``port`` (all False when it is disconnected)."""
    if not port.HasValue(context):
        return np.zeros(n, dtype=bool)
    return port.Eval(context) > 0.5


def frozen_indices(port, context):
    """The indices of the frozen samples read from a block's ``frozen`` input
    ``port``, or None when it is disconnected or none is frozen (the cheap
    answer on a single simulation's per-evaluation path)."""
    if not port.HasValue(context):
        return None
    frozen = np.flatnonzero(port.Eval(context) > 0.5)
    return frozen if frozen.size else None


class SampleMask(LeafSystem):
    """The per-sample frozen flags of a diagram of width n (0: flying,
    1: frozen), a numeric parameter of the context.

    .. pydrake_system::

        name: SampleMask
        output_ports:
        - frozen

    ``frozen`` (n) is the parameter, computed only when it changes (its one
    prerequisite); :meth:`Freeze` sets it, :meth:`frozen` reads it."""

    def __init__(self, n: int):
        super().__init__()
        self.n = n = check_width(n, SAMPLE_MASK)
        self._index = NumericParameterIndex(
            self.DeclareNumericParameter(BasicVector(np.zeros(n))))
        self.DeclareVectorOutputPort(
            FROZEN_PORT, n, lambda c, out: out.SetFromVector(
                c.get_numeric_parameter(self._index).value()),
            prerequisites_of_calc={self.numeric_parameter_ticket(self._index)})

    def Freeze(self, context, samples) -> None:
        """Sets the flags of ``samples`` (indices) to 1 in this system's
        ``context``."""
        value = context.get_mutable_numeric_parameter(self._index)
        v = value.value().copy()
        v[np.asarray(list(samples), dtype=int)] = 1.0
        value.SetFromVector(v)

    def frozen(self, context) -> np.ndarray:
        """The (n,) boolean flags held in this system's ``context``."""
        return context.get_numeric_parameter(self._index).value() > 0.5


def AddSampleMask(builder, n: int) -> SampleMask:
    """Adds the diagram's one source of frozen flags (``sample_frozen``, n
    zeros) to ``builder`` and returns it; connect its output to every
    block's ``frozen`` input."""
    return builder.AddNamedSystem(SAMPLE_MASK, SampleMask(n))


def FreezeSamples(diagram, root_context, samples) -> None:
    """Freezes ``samples`` (indices) of ``diagram``'s batch in
    ``root_context`` (:meth:`SampleMask.Freeze` of its ``sample_frozen``)."""
    mask = diagram.GetSubsystemByName(SAMPLE_MASK)
    mask.Freeze(mask.GetMyMutableContextFromRoot(root_context), samples)


def frozen_samples(diagram, root_context) -> np.ndarray:
    """The (n,) boolean flags held by ``diagram``'s ``sample_frozen``."""
    mask = diagram.GetSubsystemByName(SAMPLE_MASK)
    return mask.frozen(mask.GetMyContextFromRoot(root_context))


__all__ = ["AddSampleMask", "FROZEN_PORT", "FreezeSamples", "SAMPLE_MASK", "SampleMask",
           "check_sample", "check_width", "flat", "frozen_indices", "frozen_mask",
           "frozen_samples",
           "per_sample", "row_of", "rows", "sample_column", "set_output",
           "stack_samples"]
