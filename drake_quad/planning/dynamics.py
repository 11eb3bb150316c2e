"""Dynamics models for trajectory optimisation, all from the plant's one
implementation (:func:`drake_quad.plants.quadrotor.quadrotor_dynamics`).

- :func:`plant_a_dynamics` : the 12-state Plant A right-hand side on any
  scalar type, with the gyroscopic ``Omega_r`` (Eq 3.2) written smoothly in
  U so that symbolic differentiation works (the plant's own fallback uses a
  ReLU, which has no symbolic derivative).
- :class:`ChannelPlant` : the altitude, roll, pitch and yaw subsystems the
  thesis optimises one at a time (Figs 6.60-6.67), a TemplateSystem whose
  rows are the plant's rows with every other state at rest.
- :func:`channel_dynamics` : the same channel right-hand side as a function.
- :func:`MakeSymbolicPlantA` : Plant A as a C++-evaluated
  SymbolicVectorSystem (for DirectCollocation without Python callbacks).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorContinuousVariable
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.primitives import SymbolicVectorSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.plants.mixer import mixer_matrix
from drake_quad.plants.quadrotor import PlantConfig, quadrotor_dynamics

# Channel name -> (index of the angle/position state in the 12-vector,
# index of the input in U, label, unit).
CHANNELS = {
    "altitude": (6, 0, "z", "m"),
    "roll": (0, 1, "phi", "rad"),
    "pitch": (2, 2, "theta", "rad"),
    "yaw": (4, 3, "psi", "rad"),
}

# [(rad/s)^2] smoothing of max(W^2, 0) inside Omega_r (see smooth_omega_r).
_OMEGA_SMOOTHING = 100.0


def _sqrt(v):
    return v ** 0.5 if isinstance(v, float) else np.sqrt(v)


def smooth_omega_r(U, k_f: float, k_m: float):
    """Omega_r = -W1 + W2 - W3 + W4 (Eq 3.2) from U through Eq 3.7 inverted.

    Each squared speed W_i^2 = (M^-1 U)_i is passed through the smooth
    max(s, 0) ~= (s + sqrt(s^2 + e^2)) / 2, e = 100 (rad/s)^2, before the
    square root, so the value matches the plant within 5e-3 rad/s at the
    hover speed (s ~ 1.3e5) and stays differentiable where a rotor stops.
    """
    Minv = np.linalg.inv(mixer_matrix(k_f, k_m))
    total = 0.0
    for i, sign in enumerate((-1.0, 1.0, -1.0, 1.0)):
        s = sum(Minv[i, j] * U[j] for j in range(4))
        s_pos = 0.5 * (s + _sqrt(s * s + _OMEGA_SMOOTHING ** 2))
        total = total + sign * _sqrt(s_pos)
    return total


def plant_a_dynamics(x, U, config: PlantConfig, *, gyroscopic: bool = True,
                     drag: float = 0.0):
    """Plant A (Eq 4.1) right-hand side, no ground contact, any scalar type.
    ``drag`` [1/s]: a translational drag -k (z', x', y') on the linear
    accelerations (Eq 3.18, Plant B's k = 0.3729), for a plan flown by
    Plant B; 0: Plant A as the thesis writes it."""
    p = config.parameter_vector()
    Omega_r = (smooth_omega_r(U, config.quad.k_f, config.quad.k_m)
               if gyroscopic else 0.0)
    f = quadrotor_dynamics(list(x), list(U), p, model_b=False,
                           ground_contact=False, Omega_r=Omega_r)
    if drag:
        f = list(f)
        for i in (7, 9, 11):
            f[i] = f[i] - drag * x[i]
    return f


def channel_dynamics(channel: str, x, u, config: PlantConfig):
    """One channel's [q, q'] derivative from Plant A's rows, every other state
    at rest and every other input at its hover value (U1 = m g for the
    attitude channels, 0 for U2..U4)."""
    i_state, i_input, _, _ = CHANNELS[channel]
    p = config.parameter_vector()
    zero = 0.0 * u[0]
    x12 = [zero] * 12
    x12[i_state], x12[i_state + 1] = x[0], x[1]
    U = [config.hover_thrust() + zero, zero, zero, zero]
    U[i_input] = u[0]
    xdot = quadrotor_dynamics(x12, U, p, model_b=False, ground_contact=False,
                              Omega_r=zero)
    return [xdot[i_state], xdot[i_state + 1]]


@TemplateSystem.define("ChannelPlant_")
def ChannelPlant_(T):

    class Impl(LeafSystem_[T]):
        """One channel (altitude, roll, pitch or yaw) of Plant A.

        .. pydrake_system::

            name: ChannelPlant
            input_ports:
            - u
            output_ports:
            - state

        - ``u``: the channel's input (U1 [N] altitude, U2 [N] roll, U3 [N]
          pitch, U4 [N m] yaw).
        - ``state``: [q, q'] (z [m] or the angle [rad], and its rate).
        """

        def _construct(self, channel: str = "altitude",
                       config: PlantConfig | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if channel not in CHANNELS:
                raise ValueError(
                    f"ChannelPlant: channel = {channel!r}; allowed values: "
                    f"{sorted(CHANNELS)}")
            self._channel = channel
            self._config = (PlantConfig(model="A", ground_contact=False)
                            if config is None else config)
            self._u = self.DeclareVectorInputPort("u", 1)
            self._x_index = self.DeclareContinuousState(2)
            self.DeclareStateOutputPort("state", self._x_index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._channel, other._config,
                            converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            u = self._u.Eval(context)
            derivatives.get_mutable_vector().SetFromVector(
                channel_dynamics(self._channel, x, u, self._config))

    return Impl


ChannelPlant = ChannelPlant_[None]


def MakeSymbolicPlantA(config: PlantConfig, *, gyroscopic: bool = True,
                       drag: float = 0.0):
    """Plant A as a SymbolicVectorSystem (state 12, input U 4), C++-evaluated
    on double and AutoDiffXd; the expressions come from quadrotor_dynamics
    (``drag``: :func:`plant_a_dynamics`'s)."""
    x = MakeVectorContinuousVariable(12, "x")
    u = MakeVectorContinuousVariable(4, "u")
    f = plant_a_dynamics(x, u, config, gyroscopic=gyroscopic, drag=drag)
    return SymbolicVectorSystem(state=x, input=u, dynamics=np.array(f))
