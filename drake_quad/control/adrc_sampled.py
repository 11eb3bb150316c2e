"""The sampled ADRC's discrete state and tick (drake_quad.control.adrc).

:class:`SampledAdrc` is the part of :class:`~drake_quad.control.adrc.
AdrcController` that runs with a ``period``: its discrete state, declared
here once for every width, holds per sample (a column of the component-
major (size, n) layout)

- the ESO (n_eso entries), advanced at each tick by the exact ZOH
  discretisation of Eq 4.66 / 4.76 (and the IMU-aided altitude observer),
  at n > 1 as one product Ad X + Bd [Y; V] over the (n_eso, n) estimates;
- the held U (4) and set-points (2) of the law (Eq 4.67 + PD 4.83 with the
  position loop of Eq 4.44-4.45);
- the law's inputs sampled at the last tick: state (12), reference (18),
  ESO (n_eso);
- the lazy-law flag: 1 when the held U and set-points are the law of those
  samples (``U_applied`` connected: the ESO is driven by the applied U and
  the law waits until an output asks for it, once per tick, cache entry),
  0 when they are held in the state (the law ran in the tick).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.symbolic import Formula, if_then_else
from pydrake.systems.framework import BasicVector_, ValueProducer

from drake_quad.control.adrc_law import (
    applied_virtual_controls, input_gains)
from drake_quad.control.eso import discretize_eso
from drake_quad.control.reference import REFERENCE_SIZE


class SampledAdrc:
    """The discrete state, tick and held law of the sampled
    AdrcController (module doc). A mixin of AdrcController_[T]: it uses
    the controller's ports, layout, law helpers and ``_float`` (T is
    float)."""

    def _declare_sampled(self, eso0):
        """Declares the discrete state (``eso0``: the (n_eso, n) initial
        ESOs), the tick, the held law and the outputs that read them."""
        n, period, ne = self.n, self.period, self.layout.size
        # One sample's rows: ESO [0, ne), held U and set-points [ne, _S),
        # sampled state, reference and ESO [_S, _flag), the lazy flag.
        self._S = ne + 6
        self._flag = self._S + 12 + REFERENCE_SIZE + ne
        self._Ad, self._Bd = discretize_eso(self._A, self._By, self._Bv,
                                            period)
        x0 = np.zeros((self._flag + 1, n))
        x0[:ne] = eso0
        x0[ne] = self.model.m * self.model.g   # hover thrust held
        self._eso_index = self.DeclareDiscreteState(
            BasicVector_[self._T](x0.ravel()))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._update)
        ticket = {self.discrete_state_ticket(self._eso_index)}
        self._held_law = self.DeclareCacheEntry(
            description="adrc law of the sampled inputs",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_held_law),
            prerequisites_of_calc=ticket)
        # The held law is a function of the discrete state only.
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, lambda c, o: o.SetFromVector(
                self._held(c, 0, 4)), prerequisites_of_calc=ticket)
        self._declare_estimates(ticket)
        self.DeclareVectorOutputPort(
            "attitude_setpoint", 2 * n, lambda c, o: o.SetFromVector(
                self._held(c, 4, 6)), prerequisites_of_calc=ticket)

    def _update(self, context, discrete_state):
        if self.n == 1:
            self._advance(context, discrete_state)
            return
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            self._advance(context, discrete_state)

    def _advance(self, context, discrete_state):
        """One tick: the ESO advanced (exact ZOH), and either the law's
        U and set-points held or (``U_applied`` connected) the law's
        inputs sampled for the lazy law."""
        ne = self.layout.size
        vec = self._rows_of(context)
        eso = vec[:ne]
        applied = self._U_applied.HasValue(context)
        if applied:
            # The ESO is driven by the applied U: the law waits until an
            # output asks for it (_calc_held_law), from these samples.
            x = self._rows(self._state, 12, context)
            U_applied = self._rows(self._U_applied, 4, context)
            v = applied_virtual_controls(
                x, U_applied, eso, self.layout, self.model,
                landing=self.landing is not None)
        else:
            x, (U, v, att) = self._law(context, self._list(eso))
        v_last = None
        if self.layout.imu_altitude:
            # b0 U1 of the held command (the interval the IMU averaged).
            U_last = U_applied[0] if applied else vec[ne]
            v_last = input_gains(x, self.model, landing=False)[3] * U_last
        yv = np.array(self._y(x, context, v_last) + list(v))
        if self._float:
            eso_next = self._Ad.dot(eso) + self._Bd.dot(yv)
        else:
            with np.errstate(invalid="ignore"):  # object arrays
                eso_next = self._Ad.dot(eso) + self._Bd.dot(yv)
        out = discrete_state.get_mutable_vector(0)
        # On entry ``out`` holds the current values: only what changes
        # is written (float), or the whole vector (other scalar types).
        if self._float:
            w = out.get_mutable_value()
            if self.n > 1:
                w = w.reshape(-1, self.n)
        else:
            w = vec.copy()
        w[:ne] = eso_next
        f = self._flag
        if applied:
            # The law's inputs as sampled (the ports' blocks of rows).
            s, n = self._S, self.n
            xv, rv = self._state.Eval(context), self._ref.Eval(context)
            w[s:s + 12] = xv if n == 1 else xv.reshape(12, n)
            w[s + 12:s + 12 + REFERENCE_SIZE] = (
                rv if n == 1 else rv.reshape(REFERENCE_SIZE, n))
            w[s + 12 + REFERENCE_SIZE:f] = eso
            w[f] = 1.0
        else:
            w[ne:ne + 4] = list(U)
            w[ne + 4:ne + 6] = list(att)
            w[f] = 0.0
        if not self._float:
            out.SetFromVector(w)

    def _held(self, context, a, b):
        """Entries a:b of (U1..U4, phi_r, theta_r) held since the last
        tick: from the state, or the law of the sampled inputs."""
        ne = self.layout.size
        vec = self._rows_of(context)
        lazy = vec[self._flag] > 0.5
        if self.n == 1:
            if isinstance(lazy, Formula):  # T = Expression: select per entry
                law = self._held_law.Eval(context)[a:b]
                return np.array([if_then_else(lazy, u, h) for u, h
                                 in zip(law, vec[ne + a:ne + b])])
            if not lazy:
                return vec[ne + a:ne + b]
            return self._held_law.Eval(context)[a:b]
        if not lazy.any():
            return vec[ne + a:ne + b].ravel()
        return self._held_law.Eval(context)[a:b].ravel()

    def _calc_held_law(self, context, value):
        """(U1..U4, phi_r, theta_r): the law of the inputs sampled at
        the last tick (lazy state only, see _held); at n > 1 the held
        values of the samples whose flag is 0."""
        ne, s = self.layout.size, self._S
        vec = self._rows_of(context)
        sampled = self._list(vec[s:self._flag])
        x, ref = sampled[:12], sampled[12:12 + REFERENCE_SIZE]
        eso = sampled[12 + REFERENCE_SIZE:]
        if self.n == 1:
            U, _, att = self._law_of(x, ref, eso)
            value.set_value(np.array([*U, *att]))
            return
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            U, _, att = self._law_of(x, ref, eso)
        value.set_value(np.where(vec[self._flag] > 0.5, np.array([*U, *att]),
                                 vec[ne:ne + 6]))


__all__ = ["SampledAdrc"]
