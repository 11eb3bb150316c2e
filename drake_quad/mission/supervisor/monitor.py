"""The state monitor of thesis Fig 5.1: a first-order low-pass filter of the
measured state, so the guards do not chatter on the sigma_z = 0.14 m
altitude noise."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.checks.ranges import check_range
from drake_quad.plants.width import check_width, rows


def low_pass(x, xf, a):
    """One step of the filter, x_f+ = x_f + a (x - x_f) (on floats or
    numpy arrays)."""
    return xf + a * (x - xf)


def smoothing_factor(rate_hz: float, time_constant: float) -> float:
    """a = 1 - exp(-h / tau) of :func:`low_pass` (h = 1 / rate_hz)."""
    return 1.0 - math.exp(-1.0 / (rate_hz * time_constant))


class StateMonitor(LeafSystem):
    """Discrete low-pass filter x_f+ = x_f + a (x - x_f), a = 1 - exp(-h/tau),
    sampled at ``rate_hz`` (h = 1/rate_hz, tau = ``time_constant``); each
    sample's first sample initialises its filter.

    .. pydrake_system::

        name: StateMonitor
        input_ports:
        - state
        output_ports:
        - filtered_state

    ``state`` and ``filtered_state`` (12 n, component-major: entry i of
    sample j at i n + j; n = 1: the 12-state). The discrete state is the
    12 n filtered values, then one initialised flag per sample (0 until its
    first sample). ``filtered_state`` is the filter *including* the current
    input (direct feedthrough of ``state``). Order at a sample time: Drake's
    Simulator handles that time's unrestricted updates (the mission logic's,
    and the sensor-noise ``RandomSource``s' new draws) before its discrete
    ones (this filter's), each from the context as it stands. So the logic
    reads this output with the measured state of the previous noise draw,
    while this filter's update, after the draw, stores the new one: the
    logic lags the stored filter by one noise sample (10 ms), far below its
    guards' dwell times. The filter is elementwise, so a width-n monitor
    gives each sample exactly what a width-1 monitor gives it.
    """

    def __init__(self, *, rate_hz: float, time_constant: float, n: int = 1):
        super().__init__()
        check_range("StateMonitor.rate_hz", rate_hz, 0.0, math.inf,
                    lo_open=True, unit="Hz")
        check_range("StateMonitor.time_constant", time_constant, 0.0,
                    math.inf, lo_open=True, unit="s")
        self.n = n = check_width(n, "StateMonitor")
        self._a = smoothing_factor(rate_hz, time_constant)
        self._x = self.DeclareVectorInputPort("state", 12 * n)
        self._xf = self.DeclareDiscreteState(13 * n)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate_hz, 0.0,
                                                self._update)
        # A function of the sample and the held filter only (not of time
        # or of other state): the logic's read at a sample time is then
        # still cached when this filter's own update stores it.
        self._out = self.DeclareVectorOutputPort(
            "filtered_state", 12 * n, self._calc, prerequisites_of_calc={
                self._x.ticket(), self.discrete_state_ticket(self._xf)})

    def _filtered(self, context) -> np.ndarray:
        n = self.n
        x = self._x.Eval(context)
        held = context.get_discrete_state(self._xf).get_value()
        # Each sample's flag: not yet initialised (a bool at n = 1).
        fresh = rows(held[12 * n:], 1, n)[0] < 0.5
        every, some = (fresh, fresh) if n == 1 else (fresh.all(), fresh.any())
        if every:
            return np.array(x, float)
        xf = low_pass(x, held[:12 * n], self._a)
        if some:
            xf = np.where(np.tile(fresh, 12), x, xf)
        return xf

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self._filtered(context))

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._xf).SetFromVector(
            np.concatenate([self._out.Eval(context), np.ones(self.n)]))


__all__ = ["StateMonitor", "low_pass", "smoothing_factor"]
