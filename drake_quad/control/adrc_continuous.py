"""The continuous ADRC's state, law and derivatives (drake_quad.control.adrc).

:class:`ContinuousAdrc` is the part of :class:`~drake_quad.control.adrc.
AdrcController` that runs without a ``period``: its continuous state holds
the ESO of every sample (component-major: entry i of sample j at i n + j),
whose derivatives are Eq 4.66 / 4.76 driven by the ESO's measurement rows
and b0 U; the law (Eq 4.67 + PD 4.83 with the position loop of Eq
4.44-4.45) is evaluated once per (state, reference, ESO) in a cache entry
that ``U_command``, ``attitude_setpoint`` and the derivatives share (direct
feedthrough).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector_, ValueProducer

from drake_quad.plants.width import flat


class ContinuousAdrc:
    """The continuous state, law cache and derivatives of the continuous
    AdrcController (module doc). A mixin of AdrcController_[T]: it uses
    the controller's ports, ESO matrices, law helpers and ``_T``."""

    def _declare_continuous(self, eso0):
        """Declares the continuous state (``eso0``: the initial ESOs, (n_eso
        n) component-major), the law's cache entry and the outputs that
        read it."""
        n = self.n
        self._eso_index = self.DeclareContinuousState(
            BasicVector_[self._T](eso0), 0, 0, eso0.size)
        # The law (U, v, set-points), evaluated once per (state,
        # reference, ESO) and shared by U_command, attitude_setpoint
        # and the ESO derivatives.
        self._law_cache = self.DeclareCacheEntry(
            description="adrc law",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_law_cache),
            prerequisites_of_calc={
                self._state.ticket(), self._ref.ticket(),
                self.xc_ticket()})
        law = {self._law_cache.ticket()}
        out = (lambda v: v) if n == 1 else flat
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, lambda c, o: o.SetFromVector(
                out(self._law_cache.Eval(c)[1][0])),
            prerequisites_of_calc=law)
        self._declare_estimates({self.all_state_ticket()})
        self.DeclareVectorOutputPort(
            "attitude_setpoint", 2 * n, lambda c, o: o.SetFromVector(
                out(self._law_cache.Eval(c)[1][2])),
            prerequisites_of_calc=law)

    def _calc_law_cache(self, context, value):
        if self._float_one:   # the float fast path
            value.set_value(self._law(
                context, context.get_continuous_state_vector().value()
                .tolist()))
            return
        eso = self._list(self._rows_of(context))
        if self.n == 1:
            value.set_value(self._law(context, eso))
            return
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            value.set_value(self._law(context, eso))

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.period is not None:
            return  # discrete: no continuous state
        x, (U, v, _) = self._law_cache.Eval(context)
        eso = self._rows_of(context)
        v = self._v_driving_eso(context, x, v, eso)
        if self._float:
            # One product with [A | B_y | B_v] (the same matrices) on
            # the (ESO, y, v) rows of every sample.
            xdot = self._ABB @ np.concatenate((eso, self._y(x), v))
            derivatives.SetFromVector(
                xdot if self.n == 1 else xdot.ravel())
            return
        with np.errstate(invalid="ignore"):  # object arrays
            xdot = (self._A.dot(eso)
                    + self._By.dot(np.array(self._y(x)))
                    + self._Bv.dot(np.array(v)))
        derivatives.get_mutable_vector().SetFromVector(xdot)


__all__ = ["ContinuousAdrc"]
