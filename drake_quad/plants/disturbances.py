"""Disturbance sources: the sinusoidal wind of Eq 3.26 and seeded sensor noise
(Section 3.5.4). The wind is a diagram of Drake's C++ systems (Sine,
constant, Adder); the noise adds Drake's Gain and Adder to the seeded
Gaussian streams of drake_quad.plants.noise, one sample per sampling
interval. Both have a batch width ``n`` (drake_quad.plants.width: ports
component-major, entry i of sample j at i n + j).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Gain, Sine

from drake_quad.checks.ranges import check_range, check_vector
from drake_quad.plants.noise import STREAMS, SeededGaussianNoise, check_seeds
from drake_quad.plants.quadrotor import WIND_NAMES
from drake_quad.plants.width import check_width

N_WIND = len(WIND_NAMES)


@dataclass(frozen=True, kw_only=True)
class WindParams:
    """Eq 3.26 per velocity row (phi, theta, psi, z, x, y):
    w_i(t) = alpha_i + beta_i sin(n t). Section 6.4.2: alpha = 0.1,
    beta = 0.25, n = 2 on every channel."""
    # [m/s^2 or rad/s^2] constant part alpha_i, one per channel.
    alpha: tuple = (0.1,) * N_WIND
    # [m/s^2 or rad/s^2] sinusoid amplitude beta_i, one per channel.
    beta: tuple = (0.25,) * N_WIND
    # [rad/s] sinusoid frequency n.
    frequency: float = 2.0

    def __post_init__(self):
        for name in ("alpha", "beta"):
            check_vector(f"WindParams.{name}", getattr(self, name), N_WIND,
                         -100.0, 100.0, names=WIND_NAMES)
        check_range("WindParams.frequency", self.frequency, 0.0, 1000.0,
                    unit="rad/s")

    def value(self, t: float) -> np.ndarray:
        """Eq 3.26 evaluated at time t (for tests and plots)."""
        return (np.asarray(self.alpha)
                + np.asarray(self.beta) * np.sin(self.frequency * t))


class SinusoidalWind(Diagram):
    """Eq 3.26 on the six velocity rows of Plant B.

    .. pydrake_system::

        name: SinusoidalWind
        output_ports:
        - wind

    ``wind``: alpha + beta sin(n t), 6 channels in the order of the plant's
    ``wind`` port (phi, theta, psi, z, x, y); at width ``n`` (6 n) every
    sample gets the same ``params`` (component-major).
    """

    def __init__(self, *, params: WindParams | None = None, n: int = 1):
        super().__init__()
        n = check_width(n, "SinusoidalWind")
        params = WindParams() if params is None else params
        self.params = params
        b = DiagramBuilder()
        sine = b.AddNamedSystem("sine", Sine(
            amplitudes=np.repeat(np.asarray(params.beta, dtype=float), n),
            frequencies=np.full(N_WIND * n, params.frequency),
            phases=np.zeros(N_WIND * n)))
        alpha = b.AddNamedSystem("alpha", ConstantVectorSource(
            np.repeat(np.asarray(params.alpha, float), n)))
        adder = b.AddNamedSystem("sum", Adder(2, N_WIND * n))
        b.Connect(sine.get_output_port(0), adder.get_input_port(0))
        b.Connect(alpha.get_output_port(), adder.get_input_port(1))
        b.ExportOutput(adder.get_output_port(), "wind")
        b.BuildInto(self)


@dataclass(frozen=True, kw_only=True)
class NoiseParams:
    """Zero-mean Gaussian measurement noise n_i with variance sigma_i^2
    (Section 3.5.4), one sigma per state in thesis order; Table 6.1 gives
    sigma_z = 0.14 m (state x7)."""
    # [state units] standard deviation per state x1..x12.
    sigma: tuple = (0.0,) * 6 + (0.14,) + (0.0,) * 5
    # [s] each sample is held for this long (the sensor's period).
    sampling_interval: float = 0.01

    def __post_init__(self):
        check_vector("NoiseParams.sigma", self.sigma, 12, 0.0, 100.0,
                     names=("one per state",))
        check_range("NoiseParams.sampling_interval", self.sampling_interval,
                    1e-5, 10.0, unit="s")


class SensorNoise(Diagram):
    """Adds seeded Gaussian noise to the state (Section 3.5.4).

    .. pydrake_system::

        name: SensorNoise
        input_ports:
        - state
        output_ports:
        - measured_state

    ``measured_state = state + sigma * n``, n ~ N(0, I) held piecewise
    constant for ``sampling_interval``: the ``"sensor"`` stream of ``seed``
    (drake_quad.plants.noise; the same seed gives the same noise, alone and
    in a batch). At width ``n`` both ports are 12 n (component-major),
    ``seed`` is one int per sample and ``params`` is shared.
    """

    def __init__(self, *, params: NoiseParams | None = None, seed=0,
                 n: int = 1):
        super().__init__()
        n = check_width(n, "SensorNoise")
        seed = check_seeds(seed, n, "SensorNoise")
        params = NoiseParams() if params is None else params
        self.params = params
        b = DiagramBuilder()
        source = b.AddNamedSystem("gaussian", SeededGaussianNoise(
            size=12, interval=params.sampling_interval, seed=seed,
            stream=STREAMS["sensor"], n=n))
        gain = b.AddNamedSystem("sigma", Gain(np.repeat(
            np.asarray(params.sigma, float), n)))
        adder = b.AddNamedSystem("sum", Adder(2, 12 * n))
        b.Connect(source.get_output_port(0), gain.get_input_port())
        b.Connect(gain.get_output_port(), adder.get_input_port(1))
        b.ExportInput(adder.get_input_port(0), "state")
        b.ExportOutput(adder.get_output_port(), "measured_state")
        b.BuildInto(self)
