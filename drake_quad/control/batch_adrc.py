"""The sampled ADRC of N samples in one system (the batched paths: the
landing campaigns, drake_quad.campaigns.landing_batch, and the mission's
landing controller).

:class:`BatchAdrcController` runs what :class:`~drake_quad.control.adrc.
AdrcController` runs at each tick of its period, for N samples at once:
the law of Eq 4.67 with the PD of Eq 4.83 and the position loop of Eq
4.44-4.45 (:func:`~drake_quad.control.adrc_law.adrc_law` on (N,) arrays)
and the exact ZOH discretisation of the ESO bank (Eq 4.66 / 4.76, the
IMU-aided altitude observer; :func:`~drake_quad.control.eso.eso_matrices`,
:func:`~drake_quad.control.eso.discretize_eso`) as one matrix product
Ad X + Bd [Y; V] over the (n_eso, N) estimates. With ``U_applied``
connected the ESO is driven by b0 times the applied U
(:func:`~drake_quad.control.adrc_law.applied_virtual_controls`) and the
law waits until an output asks for it, as in the single controller.
Signals are component-major (entry i of sample j at i N + j,
drake_quad.plants.batch).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_quad.control.adrc_law import (
    adrc_law, applied_virtual_controls, input_gains)
from drake_quad.control.eso import (
    discretize_eso, eso_matrices, estimated_state_and_disturbance,
    initial_eso_state)
from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_period)
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants.quadrotor import PlantConfig


class BatchAdrcController(LeafSystem):
    """The sampled ADRC (AdrcController with ``period``, the position loop
    and acceleration feed-forward on) of N samples.

    .. pydrake_system::

        name: BatchAdrcController
        input_ports:
        - state
        - reference
        - U_applied (optional)
        - acceleration (with altitude_imu)
        output_ports:
        - U_command
        - estimated_state

    ``state`` (12 N) measured, ``reference`` (18 N), ``U_applied`` (4 N,
    the U the plants really receive; disconnected: each sample's ESO is
    driven by its own command), ``acceleration`` (3 N, the IMU's),
    ``U_command`` (4 N, held between ticks), ``estimated_state`` (12 N,
    AdrcController's: ESO estimates of phi..z' (and x, y with position
    ESOs), the measurement elsewhere). The discrete state is
    AdrcController's per sample ((2 n_eso + 37, N) flattened): ESO, held U
    and set-points, the law's inputs sampled at the last tick (state,
    reference, ESO) and the flag that says the held U is the law of those
    samples (``U_applied`` connected). One periodic discrete update every
    ``period`` (offset 0), the single controller's event.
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
        ne = self._n_eso = self.layout.size
        # AdrcController's layout: ESO, held U (4), held set-points (2),
        # sampled state (12), reference (18), ESO (ne), lazy flag.
        self._samples = ne + 6
        self._flag = ne + 6 + 12 + REFERENCE_SIZE + ne
        self._rows = self._flag + 1
        self._state = self.DeclareVectorInputPort("state", 12 * n)
        self._ref = self.DeclareVectorInputPort("reference",
                                                REFERENCE_SIZE * n)
        self._U_applied = self.DeclareVectorInputPort("U_applied", 4 * n)
        self._accel = (self.DeclareVectorInputPort("acceleration", 3 * n)
                       if altitude_imu is not None else None)
        x0 = np.zeros((self._rows, n))
        x0[ne] = self.model.m * self.model.g
        self._xd = self.DeclareDiscreteState(BasicVector(x0.ravel()))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update)
        ticket = {self.discrete_state_ticket(self._xd)}
        self._held_law = self.DeclareCacheEntry(
            description="adrc law of the sampled inputs",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_held_law),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, self._calc_U, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "estimated_state", 12 * n, self._calc_est,
            prerequisites_of_calc=ticket | {self._state.ticket()})

    def _vec(self, context) -> np.ndarray:
        return context.get_discrete_state(0).value().reshape(self._rows,
                                                             self.n)

    def SetInitialEstimate(self, root_context, states,
                           total_disturbances=None) -> None:
        """Sets the ESOs (in the diagram's ``root_context``, or this
        system's own context when it is the root): sample j estimates
        ``states[j]`` (12) and ``total_disturbances[j]`` (4 or 6; None:
        zero), AdrcController.SetInitialEstimate per sample."""
        context = self.GetMyMutableContextFromRoot(root_context)
        states = np.asarray(states, float)
        if states.shape != (self.n, 12):
            raise ValueError(f"BatchAdrcController.SetInitialEstimate: "
                             f"states has shape {states.shape}; needs "
                             f"({self.n}, 12)")
        if total_disturbances is not None:
            total_disturbances = np.asarray(total_disturbances, float)
            if total_disturbances.ndim != 2 or \
                    total_disturbances.shape[0] != self.n or \
                    total_disturbances.shape[1] not in (4, 6):
                raise ValueError(
                    f"BatchAdrcController.SetInitialEstimate: "
                    f"total_disturbances has shape "
                    f"{total_disturbances.shape}; needs ({self.n}, 4) or "
                    f"({self.n}, 6)")
        v = self._vec(context).copy()
        for j in range(self.n):
            v[:self._n_eso, j] = initial_eso_state(
                self.layout, states[j], None if total_disturbances is None
                else total_disturbances[j])
        context.SetDiscreteState(0, v.ravel())

    def _law(self, x, ref, eso):
        """adrc_law of rows x (12), ref (18), eso (n_eso) of (N,) arrays."""
        return adrc_law(x, ref, eso, self.layout, self.model, self.gains,
                        landing=self.landing, use_position_loop=True,
                        acceleration_feedforward=True)

    def _update(self, context, discrete_state):
        n, ne, lay = self.n, self._n_eso, self.layout
        w = self._vec(context).copy()
        eso = w[:ne].copy()
        x = list(self._state.Eval(context).reshape(12, n))
        ref = self._ref.Eval(context).reshape(REFERENCE_SIZE, n)
        applied = self._U_applied.HasValue(context)
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            if applied:
                # The ESO is driven by the applied U; the law waits until
                # an output asks for it (_calc_held_law).
                U_applied = self._U_applied.Eval(context).reshape(4, n)
                v = applied_virtual_controls(
                    x, U_applied, eso, lay, self.model,
                    landing=self.landing is not None)
            else:
                U, v, att = self._law(x, list(ref), list(eso))
            y = ([x[0], x[2], x[4], x[6], x[8], x[10]] if lay.position
                 else [x[0], x[2], x[4], x[6]])
            if lay.imu_altitude:
                # b0 U1 of the held command (the interval the IMU averaged).
                U_last = U_applied[0] if applied else w[ne]
                v_last = input_gains(x, self.model,
                                     landing=False)[3] * U_last
                a_m = self._accel.Eval(context).reshape(3, n)[2]
                y.extend([a_m, a_m - v_last])
            yv = np.array(y + list(v))
            w[:ne] = self._Ad @ eso + self._Bd @ yv
        if applied:
            s = self._samples
            w[s:s + 12] = np.array(x)
            w[s + 12:s + 12 + REFERENCE_SIZE] = ref
            w[s + 12 + REFERENCE_SIZE:self._flag] = eso
            w[self._flag] = 1.0
        else:
            w[ne:ne + 4] = np.array(U)
            w[ne + 4:ne + 6] = np.array(att)
            w[self._flag] = 0.0
        discrete_state.get_mutable_vector(0).SetFromVector(w.ravel())

    def _calc_held_law(self, context, value):
        """U (4, N): the held U, or the law of the inputs sampled at the
        last tick where the flag says so (AdrcController._held)."""
        ne, s = self._n_eso, self._samples
        w = self._vec(context)
        U = w[ne:ne + 4].copy()
        lazy = w[self._flag] > 0.5
        if lazy.any():
            with np.errstate(all="ignore"):
                U_law, _, _ = self._law(
                    list(w[s:s + 12]), list(w[s + 12:s + 12 + REFERENCE_SIZE]),
                    list(w[s + 12 + REFERENCE_SIZE:self._flag]))
            U[:, lazy] = np.array(U_law)[:, lazy]
        value.set_value(U)

    def _calc_U(self, context, output):
        output.SetFromVector(self._held_law.Eval(context).ravel())

    def _calc_est(self, context, output):
        x = list(self._state.Eval(context).reshape(12, self.n))
        est, _ = estimated_state_and_disturbance(
            x, self._vec(context)[:self._n_eso], self.layout)
        output.SetFromVector(np.array(est).ravel())


__all__ = ["BatchAdrcController"]
