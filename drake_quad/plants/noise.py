"""Seeded Gaussian noise streams (Section 3.5.4), one per sample and source.

Every noise source of the vehicle (sensor noise, the IMU's accelerometer,
the Dryden filters' white noise) draws its unit Gaussian samples from a
numpy Generator seeded by the sample's seed and the source's stream number
(:data:`STREAMS`), one row per hold interval: sample k is held on
[k h, (k+1) h), latched by a periodic discrete update at t = k h (as
Drake's RandomSource holds its draws). The k-th row of a stream is a
function of (seed, stream, k) alone, so a source of width n
(drake_quad.plants.width) gives each sample exactly the noise it draws
alone: it holds n streams and outputs their k-th rows side by side. The
same seed gives the same noise, whatever the diagram's
``SetRandomContext`` draws (no source of the vehicle reads it).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.checks.ranges import check_int, check_range
from drake_quad.plants.width import check_width

# Stream number of each noise source (the second entry of the seed).
STREAMS = {"sensor": 1, "imu": 2, "dryden": 3}
# Rows drawn at a time when a stream's table grows.
_CHUNK = 512


def check_seeds(seed, n: int, owner: str) -> tuple:
    """The ``n`` per-sample seeds of ``seed`` (an int at n = 1, else a
    sequence of n ints in [0, 2^63)), else ValueError naming
    ``owner``'s ``seed``."""
    many = isinstance(seed, (list, tuple, np.ndarray))
    if not many and n > 1 or many and len(seed) != n:
        raise ValueError(f"{owner}.seed = {seed!r}; need one integer seed "
                         f"per sample ({n})")
    seeds = list(seed) if many else [seed]
    for j, s in enumerate(seeds):
        s = int(s) if isinstance(s, np.integer) else s
        check_int(f"{owner}.seed" + (f"[{j}]" if many else ""), s, 0,
                  2 ** 63 - 1)
        seeds[j] = s
    return tuple(seeds)


class GaussianStreams:
    """Unit Gaussian rows of ``size`` entries for each seed of ``seeds``;
    :meth:`rows` (k) -> (size, N): the k-th row of every stream, streams
    side by side.

    The rows are constants of (seed, stream, k); the table holding them is
    filled in chunks as far as a simulation has read (a Generator's draws
    continue its stream, so the rows do not depend on the chunking or on
    which context asked first): no value read from it depends on a
    context.
    """

    def __init__(self, seeds, stream: int, size: int):
        if not seeds:
            raise ValueError("GaussianStreams.seeds: need at least one seed")
        self.size = int(size)
        self._n = len(seeds)
        self._rngs = [np.random.default_rng([int(s), int(stream)])
                      for s in seeds]
        # Chunks of _CHUNK rows, each row the (size, N) block flattened.
        self._chunks = []

    def flat_row(self, k: int) -> np.ndarray:
        """The k-th row of every stream, component-major (size N,
        entry i of stream j at i N + j): a view, not to be written."""
        c = k // _CHUNK
        while c >= len(self._chunks):
            self._chunks.append(np.stack(
                [g.standard_normal((_CHUNK, self.size)) for g in self._rngs],
                axis=2).reshape(_CHUNK, self.size * self._n))
        return self._chunks[c][k - c * _CHUNK]

    def rows(self, k: int) -> np.ndarray:
        """The k-th row of every stream as (size, N)."""
        return self.flat_row(k).reshape(self.size, self._n)


class SeededGaussianNoise(LeafSystem):
    """Unit Gaussian noise held for ``interval`` seconds, from seeded
    numpy streams (module doc).

    .. pydrake_system::

        name: SeededGaussianNoise
        output_ports:
        - noise

    ``noise`` (size n, entry i of sample j at i n + j): the k-th row of
    each sample's stream (``seed``: one int per sample, ``stream``: a
    :data:`STREAMS` value) on [k h, (k+1) h), h = ``interval``. The output
    is the discrete state itself (one group of size n entries, holding row
    0 by default): the periodic update at t = k h writes row k there, and
    nothing is computed when the output is read.
    """

    def __init__(self, *, size: int, interval: float, seed, stream: int,
                 n: int = 1):
        super().__init__()
        n = check_width(n, "SeededGaussianNoise")
        check_range("SeededGaussianNoise.interval", interval, 0.0, math.inf,
                    lo_open=True, unit="s")
        self.interval = float(interval)
        self.seeds = check_seeds(seed, n, "SeededGaussianNoise")
        self._streams = GaussianStreams(self.seeds, stream, size)
        held = self.DeclareDiscreteState(BasicVector(
            self._streams.flat_row(0)))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.interval, offset_sec=0.0, update=self._latch)
        self.DeclareStateOutputPort("noise", held)

    def _latch(self, context, discrete_state):
        discrete_state.get_mutable_vector(0).SetFromVector(
            self._streams.flat_row(round(context.get_time() / self.interval)))


__all__ = ["GaussianStreams", "STREAMS", "SeededGaussianNoise",
           "check_seeds"]
