"""The *true* total disturbance of ADRC (Eq 4.63), logged beside the ESO's
estimate.

ADRC writes each channel as x'' = f + b0 u (Eq 4.63) and its ESO estimates f
(Eq 4.66) without knowing the model. To check the estimate the closed loop
logs f computed from the model itself by
:func:`drake_quad.control.adrc_law.true_total_disturbance` (the one definition:
the plant's own ``quadrotor_dynamics`` at the achieved U, b0 u at the
commanded U). It is evaluated only when a logger samples it.
"""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem

from drake_quad.control.adrc_law import true_total_disturbance
from drake_quad.control.model import ControllerModel
from drake_quad.plants.quadrotor import (
    P, PlantConfig, ground_effect, quadrotor_dynamics)
from drake_quad.plants.state import QuadrotorState

# Rows of the state derivative holding each channel's acceleration, in the
# channel order (phi, theta, psi, z, x, y).
ACCEL_ROWS = (1, 3, 5, 7, 9, 11)


class TotalDisturbanceMonitor(LeafSystem):
    """True total disturbance per channel (Eq 4.63), the true accelerations
    and G(z).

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
    - ``total_disturbance`` (6): :func:`true_total_disturbance` per channel
      (phi, theta, psi, z, x, y), for an ADRC built for ``config``
      (``landing``: the altitude's b0 includes G(z), Section 4.3.3).
    - ``acceleration`` (6): the true second derivative per channel.
    - ``ground_effect`` (1): G of Eq 3.25 at the current altitude (1 for
      Plant A).
    """

    def __init__(self, *, config: PlantConfig, landing: bool = False):
        super().__init__()
        self._config = config
        self._model = ControllerModel.from_plant_config(config)
        self._landing = landing
        self._model_b = config.model == "B"
        self._p = config.parameter_vector().tolist()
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

    def _inputs(self, context) -> dict:
        """The plant's optional inputs that are connected, by keyword."""
        kw = {}
        if self._Omega_r.HasValue(context):
            kw["Omega_r"] = float(self._Omega_r.Eval(context)[0])
        if self._model_b:
            if self._wind.HasValue(context):
                kw["wind"] = self._wind.Eval(context).tolist()
            kw["payload"] = (float(self._payload.Eval(context)[0])
                             if self._payload.HasValue(context)
                             else (1.0 if self._config.payload_attached
                                   else 0.0))
            if self._f_ext.HasValue(context):
                kw["f_ext"] = self._f_ext.Eval(context).tolist()
        return kw

    def _calc_accel(self, context, output):
        kw = self._inputs(context)
        xdot = quadrotor_dynamics(
            self._state.Eval(context).tolist(),
            self._U.Eval(context).tolist(), self._p, model_b=self._model_b,
            ground_contact=self._config.ground_contact, **kw)
        output.SetFromVector([xdot[i] for i in ACCEL_ROWS])

    def _calc_disturbance(self, context, output):
        U_cmd = (self._U_cmd.Eval(context) if self._U_cmd.HasValue(context)
                 else None)
        output.SetFromVector(true_total_disturbance(
            self._state.Eval(context), self._U.Eval(context), self._config,
            model=self._model, landing=self._landing, U_command=U_cmd,
            **self._inputs(context)))

    def _calc_G(self, context, output):
        if not self._model_b:
            output.SetAtIndex(0, 1.0)
            return
        p = self._p
        z = QuadrotorState(self._state.Eval(context)).z
        output.SetAtIndex(0, ground_effect(z, p[P["rho"]], p[P["r"]],
                                           p[P["G_max"]]))
