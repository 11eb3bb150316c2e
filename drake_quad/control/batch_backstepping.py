"""The sampled backstepping controller of N samples in one system (the
batched mission).

:class:`BatchBacksteppingController` is what the mission's
``flight_controller`` (:class:`~drake_quad.control.backstepping.
BacksteppingController` with a ``period``, Plant B) does per sample: at
each tick (and at initialisation) it samples its inputs into the discrete
state, and when an output is evaluated it runs the law of Eq 4.59-4.62
with the position loop of Eq 4.44-4.45 (:func:`~drake_quad.control.
backstepping.backstepping_law`, on (N,) arrays) on those samples. Each
sample's model follows its sampled payload flag (m-bar 2.0 kg with the
capsule, 1.8 kg without; :func:`~drake_quad.control.backstepping.
payload_model`, the single controller's choice); the models of the N
samples enter the one law call as a ControllerModel whose differing
fields (m-bar, inertias, z_G) are (N,) rows. Signals are component-major (entry i of sample j
at i N + j, drake_quad.plants.batch).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_quad.control.backstepping import backstepping_law, payload_model
from drake_quad.control.gains import BacksteppingGains, check_period
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants.quadrotor import PlantConfig

# Rows of the discrete state per sample, the single controller's: state
# (12), reference (18), wind (6), Omega_r, payload flag, then the tick flag
# (0 before the first tick: hover thrust held).
_WIND, _OMEGA, _PAYLOAD = 12 + REFERENCE_SIZE, 36, 37
_TICKED = 38
_ROWS = _TICKED + 1


class BatchBacksteppingController(LeafSystem):
    """The sampled Plant B BacksteppingController (position loop on) of N
    samples.

    .. pydrake_system::

        name: BatchBacksteppingController
        input_ports:
        - state
        - reference
        - wind (optional)
        - Omega_r (optional)
        - payload_attached (optional)
        output_ports:
        - U_command
        - attitude_setpoint

    ``state`` (12 N) measured, ``reference`` (18 N), ``wind`` (6 N, the
    wind accelerations known to the controller; disconnected: none),
    ``Omega_r`` (N) [rad/s] (disconnected: zero), ``payload_attached`` (N,
    1 with the capsule on; disconnected: every sample keeps the model of
    ``payload_attached`` given at construction), ``U_command`` (4 N) and
    ``attitude_setpoint`` (2 N) [rad], held between ticks. The discrete
    state is the single controller's per sample ((39, N) flattened):
    the inputs sampled at the last tick and a flag that is 0 before the
    first tick (hover thrust m-bar g of the construction-time model).
    Events: a periodic discrete update every ``period`` (offset 0) and an
    initialisation discrete update, the single controller's.
    """

    def __init__(self, *, n: int, plant_config: PlantConfig,
                 gains: BacksteppingGains, period: float,
                 payload_attached: bool):
        super().__init__()
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"BatchBacksteppingController.n = {n!r}; "
                             "allowed: an integer >= 1")
        if not isinstance(plant_config, PlantConfig) or \
                plant_config.model != "B":
            raise ValueError("BatchBacksteppingController.plant_config: "
                             "needs a Plant B PlantConfig (model='B')")
        if not isinstance(gains, BacksteppingGains):
            raise ValueError(f"BatchBacksteppingController.gains must be "
                             f"BacksteppingGains, got {type(gains).__name__}")
        check_period(period)
        if period is None:
            raise ValueError("BatchBacksteppingController.period: needs a "
                             "sampled controller (period > 0)")
        self.n = int(n)
        self.period = float(period)
        self.plant_config, self.gains = plant_config, gains
        self.model = ControllerModel.from_plant_config(plant_config,
                                                       payload_attached)
        self._models = {}   # payload flag -> ControllerModel (payload_model)
        self._stacked = None  # (flags, model of every sample), the last
        self._state = self.DeclareVectorInputPort("state", 12 * n)
        self._ref = self.DeclareVectorInputPort("reference",
                                                REFERENCE_SIZE * n)
        self._wind = self.DeclareVectorInputPort("wind", 6 * n)
        self._Omega_r = self.DeclareVectorInputPort("Omega_r", n)
        self._payload = self.DeclareVectorInputPort("payload_attached", n)
        self._held = self.DeclareDiscreteState(BasicVector(
            np.zeros(_ROWS * n)))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)
        self._held_law = self.DeclareCacheEntry(
            description="backstepping law of the sampled inputs",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_held_law),
            prerequisites_of_calc={self.discrete_state_ticket(self._held)})
        law = {self._held_law.ticket()}
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, lambda c, o: o.SetFromVector(
                self._held_law.Eval(c)[0].ravel()),
            prerequisites_of_calc=law)
        self.DeclareVectorOutputPort(
            "attitude_setpoint", 2 * n, lambda c, o: o.SetFromVector(
                self._held_law.Eval(c)[1].ravel()),
            prerequisites_of_calc=law)

    def _update(self, context, discrete_state):
        n = self.n
        v = np.zeros((_ROWS, n))
        v[:12] = self._state.Eval(context).reshape(12, n)
        v[12:_WIND] = self._ref.Eval(context).reshape(REFERENCE_SIZE, n)
        if self._wind.HasValue(context):
            v[_WIND:_OMEGA] = self._wind.Eval(context).reshape(6, n)
        if self._Omega_r.HasValue(context):
            v[_OMEGA] = self._Omega_r.Eval(context)
        if self._payload.HasValue(context):
            v[_PAYLOAD] = self._payload.Eval(context)
        v[_TICKED] = 1.0
        discrete_state.get_mutable_vector(0).SetFromVector(v.ravel())

    def _model_rows(self, context, flags_row) -> ControllerModel:
        """The model of every sample: each sample's payload_model of its
        rounded flag (the single's _model_for), one ControllerModel whose
        differing fields are (N,) rows (as BatchQuadrotorPlant's parameter
        rows); the construction-time model when ``payload_attached`` is
        disconnected."""
        if not self._payload.HasValue(context):
            return self.model
        flags = tuple(round(s) for s in flags_row.tolist())
        if self._stacked is None or self._stacked[0] != flags:
            models = [payload_model(self.plant_config, f, self._models)
                      for f in flags]
            self._stacked = (flags, _stacked_model(models))
        return self._stacked[1]

    def _calc_held_law(self, context, value):
        n = self.n
        v = context.get_discrete_state(0).value().reshape(_ROWS, n)
        wind_on = self._wind.HasValue(context)
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            U, att = backstepping_law(
                list(v[:12]), list(v[12:_WIND]),
                self._model_rows(context, v[_PAYLOAD]), self.gains,
                use_position_loop=True,
                wind=list(v[_WIND:_OMEGA]) if wind_on else None,
                Omega_r=v[_OMEGA])
        U, att = np.array(U), np.array(att)
        ticked = v[_TICKED] > 0.5
        if not ticked.all():
            # No tick yet: hover thrust of the construction-time model.
            zero = v[0] * 0.0
            U = np.where(ticked, U, np.vstack(
                [self.model.m * self.model.g + zero, zero, zero, zero]))
            att = np.where(ticked, att, np.vstack([zero, zero]))
        value.set_value((U, att))


def _stacked_model(models: list) -> ControllerModel:
    """One ControllerModel of N samples' models: a field the samples share
    stays a float, a field that differs becomes the (N,) row of values."""
    first = models[0]
    rows = {}
    for f in dataclasses.fields(ControllerModel):
        vals = [getattr(m, f.name) for m in models]
        if any(x != vals[0] for x in vals):
            rows[f.name] = np.array(vals, float)
    return dataclasses.replace(first, **rows) if rows else first


__all__ = ["BatchBacksteppingController"]
