"""Scenario sections shared by every schema: wind, noise, IMU, Dryden.

Each section is a plain dataclass that *is* its YAML format (loaded by
:func:`drake_quad.scenario.loading.load_typed`), with ``check(path)``
raising ValueError that names the field's full path and a ``params()``
that builds the plant-side parameters. The closed-loop ``Scenario``, the
``MissionScenario`` (and so the Monte Carlo files, whose base is one) and
the trajopt transit scenario all use these classes, so the wind, the
noise, the accelerometer and the Dryden turbulence are each written one
way. The allowed ranges are the plant parameters' own (``WindParams``,
``NoiseParams``, ``ImuParams``, ``DrydenParams``).

YAML::

    wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [...], frequency: 2}
    noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
    imu: {sigma: [0.1, 0.1, 0.1], bias: [0, 0, 0]}
    faults: {turbulence: {wind_speed_20ft: 7.72, altitude: 5.0}}  # Dryden

``noise.sigma`` is by state name (``plants.quadrotor.STATE_NAMES``);
missing states are noise-free. Maps merge with their defaults
(pydrake's ``retain_map_defaults``): to silence z, write ``{z: 0.0}``.

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints at run time.)
"""

import dataclasses as dc
import typing

from drake_quad.checks.ranges import (check_int, check_names,
                                     check_range, check_vector)
from drake_quad.plants.disturbances import NoiseParams, WindParams
from drake_quad.plants.imu import ImuParams
from drake_quad.plants.quadrotor import STATE_NAMES

#: The six velocity rows Eq 3.26 acts on, in the plant's ``wind`` order.
WIND_ROWS = ("phi", "theta", "psi", "z", "x", "y")


@dc.dataclass(kw_only=True)
class WindSection:
    """Eq 3.26 on the six velocity rows: w_i = alpha_i + beta_i sin(n t)
    (Section 6.4.2: alpha = 0.1, beta = 0.25, n = 2)."""
    # [m/s^2 | rad/s^2] constant part alpha_i, per (phi, theta, psi, z, x, y).
    alpha: list[float] = dc.field(default_factory=lambda: [0.1] * 6)
    # [m/s^2 | rad/s^2] sinusoid amplitude beta_i.
    beta: list[float] = dc.field(default_factory=lambda: [0.25] * 6)
    # [rad/s] frequency n.
    frequency: float = 2.0

    def check(self, path: str = "wind") -> None:
        for name in ("alpha", "beta"):
            check_vector(f"{path}.{name}", getattr(self, name), 6, -100.0,
                         100.0, names=WIND_ROWS)
        check_range(f"{path}.frequency", self.frequency, 0.0, 1000.0,
                    unit="rad/s")

    def params(self, path: str = "wind") -> WindParams:
        self.check(path)
        return WindParams(alpha=tuple(self.alpha), beta=tuple(self.beta),
                          frequency=self.frequency)


@dc.dataclass(kw_only=True)
class NoiseSection:
    """Zero-mean Gaussian measurement noise (Section 3.5.4), sample and
    hold; seeded by the scenario's seed."""
    # [state units] standard deviation by state name (Table 6.1: z 0.14 m);
    # states not named are noise-free.
    sigma: dict[str, float] = dc.field(default_factory=lambda: {"z": 0.14})
    # [s] each sample is held for this long (the sensor period).
    sampling_interval: float = 0.01

    def check(self, path: str = "noise") -> None:
        check_names(f"{path}.sigma", self.sigma, STATE_NAMES)
        for name, value in self.sigma.items():
            check_range(f"{path}.sigma.{name}", value, 0.0, 100.0)
        check_range(f"{path}.sampling_interval", self.sampling_interval,
                    1e-5, 10.0, unit="s")

    def sigma_vector(self) -> tuple:
        """[state units] sigma per state x1..x12 (thesis order)."""
        return tuple(float(self.sigma.get(n, 0.0)) for n in STATE_NAMES)

    def params(self, path: str = "noise") -> NoiseParams:
        self.check(path)
        return NoiseParams(sigma=self.sigma_vector(),
                           sampling_interval=self.sampling_interval)


@dc.dataclass(kw_only=True)
class ImuSection:
    """The accelerometer (``plants.imu``), world frame x, y, z; read by the
    ``imu_aided`` landing controller."""
    # [m/s^2] white-noise sigma per sample, per axis.
    sigma: list[float] = dc.field(default_factory=lambda: [0.1, 0.1, 0.1])
    # [m/s^2] constant bias per axis.
    bias: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])

    def check(self, path: str = "imu") -> None:
        check_vector(f"{path}.sigma", self.sigma, 3, 0.0, 10.0,
                     names=("x", "y", "z"), unit="m/s^2")
        check_vector(f"{path}.bias", self.bias, 3, -5.0, 5.0,
                     names=("x", "y", "z"), unit="m/s^2")

    def params(self, period: float, path: str = "imu") -> ImuParams:
        """``period`` [s]: the IMU tick (the controllers' period)."""
        self.check(path)
        return ImuParams(sigma=tuple(self.sigma), bias=tuple(self.bias),
                         period=period)


@dc.dataclass(kw_only=True)
class DrydenSection:
    """Dryden turbulence (MIL-F-8785C low altitude, ``plants.turbulence``)
    on top of the wind; its white noise is seeded by the scenario's seed."""
    # [m/s] wind speed at 20 ft (light: 15 kt = 7.72 m/s).
    wind_speed_20ft: float = 7.716666
    # [m] reference altitude of the scale lengths.
    altitude: float = 5.0
    # [m/s] minimum advection speed; null: the mean wind at altitude.
    min_advection_speed: typing.Optional[float] = None
    # [rad] heading of the mean wind (direction of the u gust) in x-y.
    heading: float = 0.0
    # Seed of the filters' stationary initial state.
    state_seed: int = 0

    def check(self, path: str = "dryden") -> None:
        check_range(f"{path}.wind_speed_20ft", self.wind_speed_20ft, 0.0,
                    30.0, unit="m/s")
        check_range(f"{path}.altitude", self.altitude, 0.0, 300.0,
                    lo_open=True, unit="m")
        if self.min_advection_speed is not None:
            check_range(f"{path}.min_advection_speed",
                        self.min_advection_speed, 0.0, 100.0, lo_open=True,
                        unit="m/s")
        check_range(f"{path}.heading", self.heading, -10.0, 10.0, unit="rad")
        check_int(f"{path}.state_seed", self.state_seed, 0, 2**31 - 1)


__all__ = ["DrydenSection", "ImuSection", "NoiseSection", "WIND_ROWS",
           "WindSection"]
