"""The *true* total disturbance of ADRC, computed from the plant model.

ADRC writes each channel as x'' = f + b0 u (Eq 4.63) and its ESO estimates f
(Eq 4.66) without knowing the model. To check the estimate we compute f from
the model itself: f = x''_true(x, U, Omega_r, wind, payload, f_ext) - b0 u,
with x''_true from :func:`drake_quad.plants.quadrotor.quadrotor_dynamics`
(the very function the plant integrates) at the *achieved* U (after rotor
saturation), and b0 u with the *commanded* U: the ESO sees the command, so a
saturated rotor's shortfall is part of the disturbance it must estimate.
(b0, u) follow the controller's own channel convention. It is evaluated only
when a logger samples it.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_quad.plants.quadrotor import (
    P, PlantConfig, ground_effect, quadrotor_dynamics)

# Rows of the state derivative holding each channel's acceleration, in the
# channel order (phi, theta, psi, z, x, y).
ACCEL_ROWS = (1, 3, 5, 7, 9, 11)

# b0_and_u(x, U, G) -> (b0[6], u[6]) in the channel order.
B0Convention = Callable[[list, list, float], tuple]


class TotalDisturbanceMonitor(LeafSystem):
    """True total disturbance f = x'' - b0 u per channel, and G(z).

    .. pydrake_system::

        name: TotalDisturbanceMonitor
        input_ports:
        - state
        - U
        - U_command (optional)
        - Omega_r (optional)
        - wind (optional)
        - payload_attached (optional)
        - external_force (optional)
        output_ports:
        - total_disturbance
        - acceleration
        - ground_effect

    - ``state``: the plant's true state; ``U``: the achieved U (mixer ``U``).
    - ``U_command``: the controller's command (b0 u uses it). Disconnected:
      ``U``.
    - ``Omega_r``, ``wind``, ``payload_attached``, ``external_force``: the
      same signals the plant receives; disconnected means what it means for
      the plant (Omega_r from U, no wind, ``config.payload_attached``, no
      force).
    - ``total_disturbance`` (6): f per channel (phi, theta, psi, z, x, y).
    - ``acceleration`` (6): the true x'' per channel.
    - ``ground_effect`` (1): G of Eq 3.25 at the current altitude (1 for
      Plant A).
    """

    def __init__(self, *, config: PlantConfig, b0_and_u: B0Convention):
        super().__init__()
        self._config = config
        self._model_b = config.model == "B"
        self._p = config.parameter_vector().tolist()
        self._b0_and_u = b0_and_u
        self._default_payload = 1.0 if config.payload_attached else 0.0
        self._state = self.DeclareVectorInputPort("state", 12)
        self._U = self.DeclareVectorInputPort("U", 4)
        self._U_cmd = self.DeclareVectorInputPort("U_command", 4)
        self._Omega_r = self.DeclareVectorInputPort("Omega_r", 1)
        self._wind = self.DeclareVectorInputPort("wind", 6)
        self._payload = self.DeclareVectorInputPort("payload_attached", 1)
        self._f_ext = self.DeclareVectorInputPort("external_force", 3)
        self.DeclareVectorOutputPort("total_disturbance", 6,
                                     self._calc_disturbance)
        self.DeclareVectorOutputPort("acceleration", 6, self._calc_accel)
        self.DeclareVectorOutputPort("ground_effect", 1, self._calc_G)

    def _G(self, z: float) -> float:
        if not self._model_b:
            return 1.0
        p = self._p
        return ground_effect(z, p[P["rho"]], p[P["r"]], p[P["G_max"]])

    def _accel(self, context) -> tuple[list, list, list]:
        x = self._state.Eval(context).tolist()
        U = self._U.Eval(context).tolist()
        kwargs = {}
        if self._Omega_r.HasValue(context):
            kwargs["Omega_r"] = float(self._Omega_r.Eval(context)[0])
        if self._model_b:
            if self._wind.HasValue(context):
                kwargs["wind"] = self._wind.Eval(context).tolist()
            kwargs["payload"] = (float(self._payload.Eval(context)[0])
                                 if self._payload.HasValue(context)
                                 else self._default_payload)
            if self._f_ext.HasValue(context):
                kwargs["f_ext"] = self._f_ext.Eval(context).tolist()
        xdot = quadrotor_dynamics(
            x, U, self._p, model_b=self._model_b,
            ground_contact=self._config.ground_contact, **kwargs)
        return x, U, [xdot[i] for i in ACCEL_ROWS]

    def _calc_accel(self, context, output):
        output.SetFromVector(self._accel(context)[2])

    def _calc_disturbance(self, context, output):
        x, U, acc = self._accel(context)
        if self._U_cmd.HasValue(context):
            U = self._U_cmd.Eval(context).tolist()
        b0, u = self._b0_and_u(x, U, self._G(x[6]))
        output.SetFromVector([a - b * v for a, b, v in zip(acc, b0, u)])

    def _calc_G(self, context, output):
        output.SetAtIndex(0, self._G(self._state.Eval(context)[6]))
