"""The accelerometer of the vehicle's IMU (beyond the thesis's sensor model).

Section 3.3 gives the quadrotor an IMU for its angular rates and Section
3.5.4 notes that accelerometers are noisy too; Table 6.1 models only the
altitude noise sigma_z = 0.14 m. Near the ground that noise is the whole
problem: the landing ADRC has to know the vertical velocity at touchdown to
a few cm/s from a 0.14 m signal, and vertical gusts and the ground effect
change the thrust balance faster than a position-only observer can follow.
The accelerometer gives the observer the acceleration itself.

Model: a strapdown IMU whose navigation filter reports, at every tick t_k of
its period dt, the world-frame (z-up) kinematic acceleration averaged over
the last interval, i.e. its delta-velocity over dt after rotating the
specific force with the (measured) attitude and adding gravity back:

    a_k = (v(t_k) - v(t_{k-1})) / dt + b + sigma n_k,   n_k ~ N(0, I)

with a constant bias b and white noise of standard deviation sigma per axis,
per sample (the ``"imu"`` stream of the sample's seed,
drake_quad.plants.noise). The output has direct feedthrough from the state: at a
tick it is the last interval's mean acceleration, which a controller sampled
at the same period reads before anything moves; between ticks it is the
velocity change since the last tick over dt (not meant to be read there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import (
    BasicVector, Diagram, DiagramBuilder, EventStatus, LeafSystem)
from pydrake.systems.primitives import Adder, ConstantVectorSource, Gain

from drake_quad.checks.ranges import check_range, check_vector
from drake_quad.plants.noise import STREAMS, SeededGaussianNoise, check_seeds
from drake_quad.plants.width import check_width

# Velocity entries x', y', z' of the thesis-order state.
_VELOCITY = [9, 11, 7]


@dataclass(frozen=True, kw_only=True)
class ImuParams:
    """Accelerometer noise and bias, world frame x, y, z (z up)."""
    # [m/s^2] standard deviation of each sample, per axis. 0.1 m/s^2 is
    # several times an MPU-6000's 400 ug/sqrt(Hz) over 50 Hz (0.028 m/s^2),
    # leaving room for propeller vibration.
    sigma: tuple = (0.1, 0.1, 0.1)
    # [m/s^2] constant bias per axis (what is left after calibration).
    bias: tuple = (0.0, 0.0, 0.0)
    # [s] IMU period (the controllers' period).
    period: float = 0.01

    def __post_init__(self):
        check_vector("ImuParams.sigma", self.sigma, 3, 0.0, 10.0,
                     names=("x", "y", "z"), unit="m/s^2")
        check_vector("ImuParams.bias", self.bias, 3, -5.0, 5.0,
                     names=("x", "y", "z"), unit="m/s^2")
        check_range("ImuParams.period", self.period, 1e-4, 1.0, unit="s")


class DeltaVelocity(LeafSystem):
    """Mean world-frame acceleration over the last tick interval.

    .. pydrake_system::

        name: DeltaVelocity
        input_ports:
        - state
        output_ports:
        - acceleration

    ``state`` (12, thesis order, true); ``acceleration`` (3) [m/s^2]
    (v - v_last) / dt for (x, y, z), v_last the velocity latched at the
    last tick (at initialisation: the initial velocity, so the first
    reading is zero acceleration). Width ``n``: ``state`` (12 n) and
    ``acceleration`` (3 n), component-major (entry i of sample j at
    i n + j).
    """

    def __init__(self, *, period: float, n: int = 1):
        super().__init__()
        self.period = float(period)
        n = check_width(n, "DeltaVelocity")
        self._index = np.concatenate([np.arange(r * n, (r + 1) * n)
                                      for r in _VELOCITY])
        self._state = self.DeclareVectorInputPort("state", 12 * n)
        self._latched = self.DeclareDiscreteState(3 * n)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._latch)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._latch)
        self.DeclareVectorOutputPort(
            "acceleration", 3 * n, self._calc,
            prerequisites_of_calc={self._state.ticket(),
                                   self.discrete_state_ticket(self._latched)})

    def _velocity(self, context):
        return self._state.Eval(context)[self._index]

    def _latch(self, context, discrete_state):
        discrete_state.get_mutable_vector(0).SetFromVector(
            self._velocity(context))
        return EventStatus.Succeeded()

    def _calc(self, context, output: BasicVector):
        v_last = context.get_discrete_state(0).get_value()
        output.SetFromVector((self._velocity(context) - v_last) / self.period)


class Accelerometer(Diagram):
    """The IMU accelerometer: DeltaVelocity + bias + seeded white noise.

    .. pydrake_system::

        name: Accelerometer
        input_ports:
        - state
        output_ports:
        - acceleration

    ``acceleration`` (3) [m/s^2]: world frame, z up (module doc). The noise
    is the ``"imu"`` stream of ``seed`` (the same seed, the same noise).

    Width ``n``: ``state`` (12 n) -> ``acceleration`` (3 n),
    component-major; ``seed`` one int per sample; ``biases`` (n, 3)
    [m/s^2] each sample's bias (None: ``params.bias`` for every sample);
    sigma and period shared.
    """

    def __init__(self, *, params: ImuParams | None = None, seed=0,
                 n: int = 1, biases=None):
        super().__init__()
        n = check_width(n, "Accelerometer")
        seed = check_seeds(seed, n, "Accelerometer")
        params = ImuParams() if params is None else params
        if not isinstance(params, ImuParams):
            raise ValueError(f"params must be ImuParams, got "
                             f"{type(params).__name__}")
        if biases is None:
            biases = [params.bias] * n
        if len(biases) != n:
            raise ValueError(f"Accelerometer.biases has {len(biases)} rows; "
                             f"need one (x, y, z) per sample ({n})")
        for j, b_j in enumerate(biases):
            check_vector(f"Accelerometer.biases[{j}]", list(b_j), 3, -5.0,
                         5.0, names=("x", "y", "z"), unit="m/s^2")
        biases = np.asarray(biases, float)
        self.params = params
        b = DiagramBuilder()
        dv = b.AddNamedSystem("delta_velocity",
                              DeltaVelocity(period=params.period, n=n))
        noise = b.AddNamedSystem("gaussian", SeededGaussianNoise(
            size=3, interval=params.period, seed=seed,
            stream=STREAMS["imu"], n=n))
        sigma = b.AddNamedSystem("sigma", Gain(np.repeat(
            np.asarray(params.sigma, float), n)))
        bias = b.AddNamedSystem("bias", ConstantVectorSource(
            biases.T.ravel()))
        add = b.AddNamedSystem("sum", Adder(3, 3 * n))
        b.Connect(noise.get_output_port(0), sigma.get_input_port())
        b.Connect(dv.GetOutputPort("acceleration"), add.get_input_port(0))
        b.Connect(sigma.get_output_port(), add.get_input_port(1))
        b.Connect(bias.get_output_port(), add.get_input_port(2))
        b.ExportInput(dv.GetInputPort("state"), "state")
        b.ExportOutput(add.get_output_port(), "acceleration")
        b.BuildInto(self)


__all__ = ["Accelerometer", "DeltaVelocity", "ImuParams"]
