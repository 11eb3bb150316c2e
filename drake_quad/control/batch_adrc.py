"""The sampled ADRC of N samples in one system (the batched path of the
campaigns, drake_quad.campaigns.landing_batch).

:class:`BatchAdrcController` runs what :class:`~drake_quad.control.adrc.
AdrcController` runs at each tick of its period, for N samples at once:
the law of Eq 4.67 with the PD of Eq 4.83 and the position loop of Eq
4.44-4.45 (:func:`~drake_quad.control.adrc_law.adrc_law` on (N,) arrays)
and the exact ZOH discretisation of the ESO bank (Eq 4.66 / 4.76, the
IMU-aided altitude observer; :func:`~drake_quad.control.eso.eso_matrices`,
:func:`~drake_quad.control.eso.discretize_eso`) as one matrix product
Ad X + Bd [Y; V] over the (n_eso, N) estimates. Signals are component-
major (entry i of sample j at i N + j, drake_quad.plants.batch).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.control.adrc_law import adrc_law, input_gains
from drake_quad.control.eso import (
    discretize_eso, eso_matrices, initial_eso_state)
from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_period)
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants.quadrotor import PlantConfig


class BatchAdrcController(LeafSystem):
    """The sampled landing ADRC (AdrcController with ``period``) of N
    samples; no ``U_applied`` (the ESO is driven by its own command, as
    the landing loop wires it).

    .. pydrake_system::

        name: BatchAdrcController
        input_ports:
        - state
        - reference
        - acceleration (with altitude_imu)
        output_ports:
        - U_command

    ``state`` (12 N) measured, ``reference`` (18 N), ``acceleration``
    (3 N, the IMU's), ``U_command`` (4 N, held between ticks). The
    discrete state is (ESO, held U, held set-points) per sample, ((n + 6),
    N) flattened, as AdrcController's per sample.
    """

    def __init__(self, *, n: int, plant_config: PlantConfig,
                 gains: AdrcGains, landing: LandingAdrcGains | None,
                 position_eso: PositionEsoGains | None,
                 altitude_imu: ImuAltitudeGains | None, period: float):
        super().__init__()
        check_period(period)
        if period is None:
            raise ValueError("BatchAdrcController.period: needs a sampled "
                             "controller (period > 0)")
        self.n = int(n)
        self.period = float(period)
        self.model = ControllerModel.from_plant_config(plant_config)
        self.gains, self.landing = gains, landing
        A, By, Bv, self.layout = eso_matrices(gains, landing, position_eso,
                                              altitude_imu)
        self._Ad, self._Bd = discretize_eso(A, By, Bv, self.period)
        self._n_eso = self.layout.size
        self._rows = self._n_eso + 6
        self._state = self.DeclareVectorInputPort("state", 12 * n)
        self._ref = self.DeclareVectorInputPort("reference",
                                                REFERENCE_SIZE * n)
        self._accel = (self.DeclareVectorInputPort("acceleration", 3 * n)
                       if altitude_imu is not None else None)
        x0 = np.zeros((self._rows, n))
        x0[self._n_eso] = self.model.m * self.model.g
        self._xd = self.DeclareDiscreteState(BasicVector(x0.ravel()))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update)
        k = self._n_eso * n
        self.DeclareVectorOutputPort(
            "U_command", 4 * n,
            lambda c, o: o.SetFromVector(
                c.get_discrete_state(0).value()[k:k + 4 * n]),
            prerequisites_of_calc={self.discrete_state_ticket(self._xd)})

    def SetInitialEstimates(self, context, states, total_disturbance=None):
        """This system's ``context``: sample j's ESO estimates
        ``states[j]`` (12) and ``total_disturbance`` (4, default zero),
        as AdrcController.SetInitialEstimate per sample."""
        v = context.get_discrete_state(0).CopyToVector().reshape(
            self._rows, self.n)
        for j, x in enumerate(states):
            v[:self._n_eso, j] = initial_eso_state(
                self.layout, np.asarray(x, float), total_disturbance)
        context.SetDiscreteState(0, v.ravel())

    def _update(self, context, discrete_state):
        n, ne = self.n, self._n_eso
        vec = context.get_discrete_state(0).value().reshape(self._rows, n)
        eso = vec[:ne]
        x = list(self._state.Eval(context).reshape(12, n))
        ref = list(self._ref.Eval(context).reshape(REFERENCE_SIZE, n))
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            U, v, att = adrc_law(
                x, ref, list(eso), self.layout, self.model, self.gains,
                landing=self.landing, use_position_loop=True,
                acceleration_feedforward=True)
            lay = self.layout
            y = ([x[0], x[2], x[4], x[6], x[8], x[10]] if lay.position
                 else [x[0], x[2], x[4], x[6]])
            if lay.imu_altitude:
                # b0 U1 of the held command (the interval the IMU averaged).
                v_last = input_gains(x, self.model,
                                     landing=False)[3] * vec[ne]
                a_m = self._accel.Eval(context).reshape(3, n)[2]
                y.extend([a_m, a_m - v_last])
            yv = np.array(y + list(v))
            eso_next = self._Ad @ eso + self._Bd @ yv
            out = np.concatenate([eso_next, np.array(U), np.array(att)])
        discrete_state.get_mutable_vector(0).SetFromVector(out.ravel())


__all__ = ["BatchAdrcController"]
