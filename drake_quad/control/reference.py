"""The reference layout shared by every flight controller (the Interfaces contract).

``reference`` is 18 numbers: the channels (phi, theta, psi, z, x, y), each
with (value, rate, acceleration), channel-major:
[phi, phi', phi'', theta, theta', theta'', psi, ..., y, y', y''].
``state`` is the plant's 12 states in thesis order (Section 3.4).
"""

from __future__ import annotations

import numpy as np

CHANNELS = ("phi", "theta", "psi", "z", "x", "y")
REFERENCE_SIZE = 3 * len(CHANNELS)
# Index of each channel's value in the thesis state vector (rate = +1).
STATE_INDEX = {"phi": 0, "theta": 2, "psi": 4, "z": 6, "x": 8, "y": 10}
# The four channels with an actuator (U2, U3, U4, U1) and an ESO in ADRC.
ACTUATED = ("phi", "theta", "psi", "z")


def reference_index(channel: str, derivative: int = 0) -> int:
    """Index into ``reference`` of ``channel``'s value (0), rate (1) or
    acceleration (2)."""
    if channel not in CHANNELS:
        raise ValueError(f"channel = {channel!r}; allowed: {CHANNELS}")
    if derivative not in (0, 1, 2):
        raise ValueError(f"derivative = {derivative!r}; allowed: 0, 1, 2")
    return 3 * CHANNELS.index(channel) + derivative


def make_reference(**channels) -> np.ndarray:
    """The 18-vector from keyword channels, e.g.
    ``make_reference(z=5.0, x=5.0, y=5.0, psi=np.radians(5))``. A value may be
    a number (a set-point) or a (value, rate, acceleration) triple."""
    ref = np.zeros(REFERENCE_SIZE)
    for name, v in channels.items():
        i = reference_index(name)
        triple = np.atleast_1d(np.asarray(v, dtype=float))
        if triple.size not in (1, 3) or not np.all(np.isfinite(triple)):
            raise ValueError(
                f"make_reference({name}=...) needs a finite number or a "
                f"(value, rate, acceleration) triple, got {v!r}")
        ref[i:i + triple.size] = triple
    return ref
