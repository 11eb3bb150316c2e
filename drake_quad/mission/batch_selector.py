"""The controller selector of N samples (the batched mission).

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
        self._memo = None  # (key, columns) of the last controller modes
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

    def _columns(self, raw: np.ndarray, transit: bool) -> tuple:
        """(modes (N,) int, ((port, columns), ...), landing columns) of the
        ``controller_mode`` entries ``raw``: each sample's mode_code and
        selected_input, grouped by source. Memoised on the exact bytes of
        ``raw`` (the modes change only at the supervisor's updates)."""
        key = (raw.tobytes(), transit)
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        modes = np.array([mode_code(m) for m in raw.tolist()], dtype=int)
        sources = [selected_input(int(m), transit_connected=transit)
                   for m in modes]
        picks = tuple(
            (port, cols) for name, port in self._sources.items()
            if (cols := [j for j, s in enumerate(sources) if s == name]))
        landing = np.flatnonzero(modes == ControllerMode.LANDING_ADRC)
        self._memo = (key, (modes, picks, landing))
        return self._memo[1]

    def _calc_pick(self, context, value):
        """(modes (N,) int, U (4, N), landing columns) picked per sample."""
        n = self.n
        modes, picks, landing = self._columns(
            self._mode.Eval(context), self._transit.HasValue(context))
        U = np.zeros((4, n))
        for port, cols in picks:
            U[:, cols] = port.Eval(context).reshape(4, n)[:, cols]
        value.set_value((modes, U, landing))

    def _calc(self, context, output):
        modes, U, landing = self._pick.Eval(context)
        if landing.size and self._limit.HasValue(context):
            limits = self._limit.Eval(context)
            # limited_U passes U itself under an infinite limit.
            capped = landing[np.isfinite(limits[landing])]
            if capped.size:
                U = U.copy()
                for j in capped.tolist():
                    U[:, j] = limited_U(int(modes[j]), U[:, j],
                                        float(limits[j]), self._kf_over_km)
        output.SetFromVector(U.ravel())


__all__ = ["BatchControllerSelector"]
