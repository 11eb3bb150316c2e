"""The controller selector: the block of Fig 5.1's control system that
applies the decision block's choice of controller, per sample of a batch of
width n. What it does with one sample's inputs (which U it passes, the
flare's or spool-down's thrust cap) is the pure rule of
:mod:`drake_quad.mission.supervisor.selection`."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_quad.mission.supervisor.modes import ControllerMode
from drake_quad.mission.supervisor.selection import (
    U_FLIGHT, U_LANDING, U_TRANSIT, limited_U, mode_code, selected_input)
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.width import check_width


class ControllerSelector(LeafSystem):
    """Switches the applied U between the controllers (Fig 5.1's control
    system acting on the decision block's choice), for each of n samples.

    .. pydrake_system::

        name: ControllerSelector
        input_ports:
        - U_flight
        - U_landing
        - controller_mode
        - thrust_limit (optional)
        - U_transit (optional)
        output_ports:
        - U_command

    Ports are component-major (entry i of sample j at i n + j):
    ``U_flight``, ``U_landing``, ``U_transit`` and ``U_command`` (4 n),
    ``controller_mode`` and ``thrust_limit`` (n). Per sample,
    ``controller_mode`` is a :class:`ControllerMode` code: FLIGHT passes
    ``U_flight``, LANDING_ADRC passes ``U_landing``, TRANSIT_LQR passes
    ``U_transit`` (the transit controller; ``U_flight`` while it is
    disconnected), MOTORS_OFF gives zero. ``thrust_limit`` [N] caps U1 (the
    supervisor's flare or spool-down), and while a cap is set (finite)
    U2..U4 are scaled down until every rotor's thrust of Eq 3.8 at the
    applied U1 is >= 0 (the rotors spool down together; why:
    docs/decisions.md, "The spool-down scales the torques too").
    Disconnected: no cap. A U input is evaluated only when some sample
    selects it. Direct feedthrough (the controllers are sampled, so no loop
    closes); no state and no events. ``params``: the QuadrotorParams whose
    k_f / k_m the spool-down uses.
    """

    def __init__(self, *, params: QuadrotorParams | None = None, n: int = 1):
        super().__init__()
        params = QuadrotorParams() if params is None else params
        n = self.n = check_width(n, "ControllerSelector")
        # Yaw moment per unit of rotor thrust difference (U4 = km/kf x ...).
        self._kf_over_km = params.k_f / params.k_m
        self._flight = self.DeclareVectorInputPort(U_FLIGHT, 4 * n)
        self._landing = self.DeclareVectorInputPort(U_LANDING, 4 * n)
        self._mode = self.DeclareVectorInputPort("controller_mode", n)
        self._limit = self.DeclareVectorInputPort("thrust_limit", n)
        self._transit = self.DeclareVectorInputPort(U_TRANSIT, 4 * n)
        self._sources = {U_FLIGHT: self._flight, U_LANDING: self._landing,
                         U_TRANSIT: self._transit}
        # Which samples take which U: a function of the controller modes
        # only (they change at the supervisor's ticks).
        self._choice = self.DeclareCacheEntry(
            description="selected sources",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_choice),
            prerequisites_of_calc={self._mode.ticket(),
                                   self._transit.ticket()})
        # The pick (that controller's held U) follows the controllers' and
        # supervisor's ticks; the flare's ceiling (thrust_limit) depends on
        # time too, so only the cap is redone between ticks, and only while
        # a cap is set.
        self._pick = self.DeclareCacheEntry(
            description="selected U",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone, calc=self._calc_pick),
            prerequisites_of_calc={self._choice.ticket(),
                                   self._flight.ticket(),
                                   self._landing.ticket(),
                                   self._transit.ticket()})
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, self._calc,
            prerequisites_of_calc={self._pick.ticket(), self._limit.ticket()})

    def _calc_choice(self, context, value):
        """(modes (n ints), ((port, samples), ...) per selected source,
        the LANDING_ADRC samples)."""
        modes = [mode_code(m) for m in self._mode.Eval(context).tolist()]
        transit = self._transit.HasValue(context)
        sources = [selected_input(m, transit_connected=transit)
                   for m in modes]
        picks = tuple(
            (port, cols) for name, port in self._sources.items()
            if (cols := [j for j, s in enumerate(sources) if s == name]))
        landing = [j for j, m in enumerate(modes)
                   if m == ControllerMode.LANDING_ADRC]
        value.set_value((modes, picks, landing))

    def _calc_pick(self, context, value):
        """(modes, U (4 n) picked per sample, the LANDING_ADRC samples)."""
        n = self.n
        modes, picks, landing = self._choice.Eval(context)
        if len(picks) == 1 and len(picks[0][1]) == n:   # one source for all
            U = picks[0][0].Eval(context).copy()
        else:
            U = np.zeros(4 * n)
            rows = U.reshape(4, n)
            for port, cols in picks:
                rows[:, cols] = port.Eval(context).reshape(4, n)[:, cols]
        value.set_value((modes, U, landing))

    def _calc(self, context, output):
        modes, U, landing = self._pick.Eval(context)
        if landing and self._limit.HasValue(context):
            n = self.n
            limits = self._limit.Eval(context).tolist()
            # limited_U passes U itself under an infinite limit.
            capped = [j for j in landing if math.isfinite(limits[j])]
            if capped:
                U = U.copy()
                rows = U.reshape(4, n)
                for j in capped:
                    rows[:, j] = limited_U(modes[j], rows[:, j], limits[j],
                                           self._kf_over_km)
        output.SetFromVector(U)


__all__ = ["ControllerSelector"]
