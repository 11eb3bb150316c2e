"""The controller selector of N samples (the batched mission, issue 13).

:class:`BatchControllerSelector` is the mission's
:class:`~drake_quad.mission.diagram.ControllerSelector` per sample: each
sample's ``controller_mode`` picks its column of ``U_flight``,
``U_landing`` or ``U_transit`` (or zero) by
:func:`~drake_quad.mission.selection.selected_input`, and a landing
sample's thrust ceiling goes through
:func:`~drake_quad.mission.selection.limited_U`, the single selector's
functions. Signals are component-major (entry i of sample j at i N + j,
drake_quad.plants.batch).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_quad.mission.modes import ControllerMode
from drake_quad.mission.selection import (
    U_FLIGHT, U_LANDING, U_TRANSIT, limited_U, mode_code, selected_input)
from drake_quad.plants.parameters import QuadrotorParams


class BatchControllerSelector(LeafSystem):
    """ControllerSelector of N samples.

    .. pydrake_system::

        name: BatchControllerSelector
        input_ports:
        - U_flight
        - U_landing
        - controller_mode
        - thrust_limit (optional)
        - U_transit (optional)
        output_ports:
        - U_command

    ``U_flight``, ``U_landing``, ``U_transit`` and ``U_command`` (4 N),
    ``controller_mode`` (N, ControllerMode codes), ``thrust_limit`` (N)
    [N]. Disconnected ``U_transit``: a TRANSIT_LQR sample passes its
    ``U_flight``; disconnected ``thrust_limit``: no cap. A U input is
    evaluated only when some sample selects it. Direct feedthrough, no
    state and no events (the single selector's). ``params``: the
    QuadrotorParams whose k_f / k_m the spool-down uses.
    """

    def __init__(self, *, params: QuadrotorParams | None = None, n: int):
        super().__init__()
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"BatchControllerSelector.n = {n!r}; allowed: "
                             "an integer >= 1")
        params = QuadrotorParams() if params is None else params
        self.n = int(n)
        self._kf_over_km = params.k_f / params.k_m
        self._flight = self.DeclareVectorInputPort(U_FLIGHT, 4 * n)
        self._landing = self.DeclareVectorInputPort(U_LANDING, 4 * n)
        self._mode = self.DeclareVectorInputPort("controller_mode", n)
        self._limit = self.DeclareVectorInputPort("thrust_limit", n)
        self._transit = self.DeclareVectorInputPort(U_TRANSIT, 4 * n)
        self._sources = {U_FLIGHT: self._flight, U_LANDING: self._landing,
                         U_TRANSIT: self._transit}
        # As the single selector: the pick follows the controllers' and
        # supervisor's ticks; only the cap is redone between them.
        self._pick = self.DeclareCacheEntry(
            description="selected U",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone, calc=self._calc_pick),
            prerequisites_of_calc={self._flight.ticket(),
                                   self._landing.ticket(),
                                   self._transit.ticket(),
                                   self._mode.ticket()})
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, self._calc,
            prerequisites_of_calc={self._pick.ticket(), self._limit.ticket()})

    def _calc_pick(self, context, value):
        """(modes (N,) int, U (4, N)) picked per sample."""
        n = self.n
        modes = np.array([mode_code(m) for m in
                          self._mode.Eval(context).tolist()], dtype=int)
        transit = self._transit.HasValue(context)
        sources = [selected_input(int(m), transit_connected=transit)
                   for m in modes]
        U = np.zeros((4, n))
        for name, port in self._sources.items():
            cols = [j for j, s in enumerate(sources) if s == name]
            if cols:
                U[:, cols] = port.Eval(context).reshape(4, n)[:, cols]
        value.set_value((modes, U))

    def _calc(self, context, output):
        modes, U = self._pick.Eval(context)
        if self._limit.HasValue(context):
            limits = self._limit.Eval(context)
            landing = np.flatnonzero(modes == ControllerMode.LANDING_ADRC)
            if landing.size:
                U = U.copy()
                for j in landing:
                    U[:, j] = limited_U(int(modes[j]), U[:, j],
                                        float(limits[j]), self._kf_over_km)
        output.SetFromVector(U.ravel())


__all__ = ["BatchControllerSelector"]
