"""Seeded Gaussian noise streams (Section 3.5.4), one per sample and source.

A noise source of the vehicle (sensor noise, the IMU's accelerometer, the
Dryden filters' white noise) given a ``seed`` draws its unit Gaussian
samples from a numpy Generator seeded by that seed and the source's stream
number (:data:`STREAMS`), one row per hold interval: sample k is held on
[k h, (k+1) h), latched by a periodic discrete update at t = k h (as
Drake's RandomSource holds its draws). The k-th row of a stream is a
function of (seed, stream, k) alone, so a batch of N samples
(drake_quad.plants.batch) reproduces each sample's single-run noise
exactly: the batched source holds N streams and outputs their k-th rows
side by side. The landing campaigns' loops use these streams (single and
batched). Without a seed (:func:`GaussianSource` with ``seed=None``) a
source is Drake's RandomSource, seeded through the diagram's
``SetRandomContext`` as before (the missions and the chapter-6
experiments keep their realisations).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import RandomSource

from drake_quad.checks.ranges import check_range

# Stream number of each noise source (the second entry of the seed).
STREAMS = {"sensor": 1, "imu": 2, "dryden": 3}
# Rows drawn at a time when a stream grows.
_CHUNK = 512


class GaussianStreams:
    """Unit Gaussian rows of ``size`` entries for each seed of ``seeds``;
    :meth:`rows` (k) -> (size, N): the k-th row of every stream, streams
    side by side. The table grows on demand in chunks (a Generator's
    draws continue its stream, so the rows do not depend on the chunking).
    """

    def __init__(self, seeds, stream: int, size: int):
        if not seeds:
            raise ValueError("GaussianStreams.seeds: need at least one seed")
        self.size = int(size)
        self._rngs = [np.random.default_rng([int(s), int(stream)])
                      for s in seeds]
        # Chunks of (_CHUNK, size, N) rows.
        self._chunks = []

    def rows(self, k: int) -> np.ndarray:
        c = k // _CHUNK
        while c >= len(self._chunks):
            self._chunks.append(np.stack(
                [g.standard_normal((_CHUNK, self.size)) for g in self._rngs],
                axis=2))
        return self._chunks[c][k - c * _CHUNK]


class SeededGaussianNoise(LeafSystem):
    """Unit Gaussian noise held for ``interval`` seconds, from seeded
    numpy streams (module doc).

    .. pydrake_system::

        name: SeededGaussianNoise
        output_ports:
        - noise

    ``noise`` (size x N, entry i of sample j at i N + j): the k-th row of
    each sample's stream (``seeds``, ``stream``: a :data:`STREAMS`
    value) on [k h, (k+1) h), h = ``interval``. N = len(seeds); a single
    run has N = 1.
    """

    def __init__(self, *, size: int, interval: float, seeds, stream: int):
        super().__init__()
        check_range("SeededGaussianNoise.interval", interval, 0.0, math.inf,
                    lo_open=True, unit="s")
        self.interval = float(interval)
        self.seeds = tuple(int(s) for s in seeds)
        self._streams = GaussianStreams(self.seeds, stream, size)
        n = size * len(self.seeds)
        self._k = self.DeclareDiscreteState(BasicVector([0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.interval, offset_sec=0.0, update=self._latch)
        self.DeclareVectorOutputPort(
            "noise", n, self._calc,
            prerequisites_of_calc={self.discrete_state_ticket(self._k)})

    def _latch(self, context, discrete_state):
        discrete_state.get_mutable_vector(0).SetAtIndex(
            0, float(round(context.get_time() / self.interval)))

    def _calc(self, context, output):
        k = int(context.get_discrete_state(0).GetAtIndex(0))
        output.SetFromVector(self._streams.rows(k).ravel())


def GaussianSource(*, size: int, interval: float, seed: int | None,
                   stream: int):
    """Unit Gaussian noise of ``size`` entries held for ``interval``: the
    ``stream`` of ``seed`` (:class:`SeededGaussianNoise`), or with ``seed``
    None Drake's RandomSource (seeded by ``SetRandomContext``). Its output
    is output port 0 either way."""
    if seed is None:
        return RandomSource(RandomDistribution.kGaussian, size, interval)
    return SeededGaussianNoise(size=size, interval=interval, seeds=[seed],
                               stream=stream)


__all__ = ["GaussianSource", "GaussianStreams", "STREAMS",
           "SeededGaussianNoise"]
