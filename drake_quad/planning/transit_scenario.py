"""Transit scenarios (drake_quad/scenarios/trajopt_transit.yaml): optimised legs around
obstacles against the mission's set-point legs, strictly loaded
(:func:`drake_quad.scenario.loading.load_typed`: a misspelt key fails
naming the field) and range-checked by :func:`to_settings` (ValueError
naming ``transit.<field>`` and its allowed range). The plan settings
(obstacles, keep_out_margin, num_segments, ... max_replans) are
:class:`drake_quad.planning.transit_settings.TransitPlanSettings`, shared
with the mission's ``transit`` section; this schema adds the two legs'
ends, the set-point legs and the disturbances.

Units: SI, angles in radians.

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints.)
"""

import math
import typing
from dataclasses import dataclass, field

from drake_quad.planning.transit import TransitSettings
from drake_quad.planning.transit_settings import TransitPlanSettings
from drake_quad.plants.disturbances import NoiseParams, WindParams
from drake_quad.scenario.checks import check_range, check_xy
from drake_quad.scenario.loading import load_typed


@dataclass
class WindSpec:
    # Eq 3.26 per velocity row (phi, theta, psi, z, x, y), Section 6.4.2:
    # [m/s^2 or rad/s^2] constant part alpha and amplitude beta.
    alpha: typing.List[float] = field(default_factory=lambda: [0.1] * 6)
    beta: typing.List[float] = field(default_factory=lambda: [0.25] * 6)
    # [rad/s] frequency n.
    frequency: float = 2.0


@dataclass
class NoiseSpec:
    # [state units] measurement-noise sigma per state x1..x12 (Table 6.1:
    # sigma_z = 0.14 m).
    sigma: typing.List[float] = field(
        default_factory=lambda: [0.0] * 6 + [0.14] + [0.0] * 5)
    # [s] sample-and-hold period.
    sampling_interval: float = 0.01


@dataclass(kw_only=True)
class TransitScenario(TransitPlanSettings):
    description: str = "Transit legs around obstacles"
    # [m] (x, y) of the base and of the survey point (thesis Fig 5.22).
    base: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    survey_point: typing.List[float] = field(
        default_factory=lambda: [15.0, 20.0])
    # [m] altitude of both legs.
    cruise_altitude: float = 5.0
    # Set-point legs (the mission's supervisor defaults): [m/s] cruise
    # speed, [s] shortest transfer, [m/s^2] peak horizontal acceleration.
    cruise_speed: float = 3.0
    min_segment_time: float = 2.0
    max_acceleration: float = 1.0
    wind: WindSpec = field(default_factory=WindSpec)
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    # [-] noise seed.
    seed: int = 0


def load_transit(filename, overrides: str | None = None) -> TransitScenario:
    """Strict load of a transit scenario file, then range checks."""
    s = load_typed(TransitScenario, filename=filename, overrides=overrides,
                   root="transit")
    to_settings(s)
    return s


def to_settings(s: TransitScenario) -> TransitSettings:
    """The validated settings of a scenario; ValueError names the field."""
    for name in ("base", "survey_point"):
        check_xy(f"transit.{name}", getattr(s, name))
    if math.hypot(s.survey_point[0] - s.base[0],
                  s.survey_point[1] - s.base[1]) < 0.5:
        raise ValueError("transit.survey_point must be at least 0.5 m from "
                         "transit.base")
    check_range("transit.cruise_altitude", s.cruise_altitude, 0.5, 100.0,
                unit="m")
    s.check("transit", sites=(("transit.base", tuple(s.base)),
                              ("transit.survey_point", tuple(s.survey_point))))
    check_range("transit.cruise_speed", s.cruise_speed, 0.0, 50.0,
                lo_open=True, unit="m/s")
    check_range("transit.min_segment_time", s.min_segment_time, 0.0, 1e3,
                lo_open=True, unit="s")
    check_range("transit.max_acceleration", s.max_acceleration, 0.0, 50.0,
                lo_open=True, unit="m/s^2")
    try:
        wind = WindParams(alpha=tuple(s.wind.alpha), beta=tuple(s.wind.beta),
                          frequency=s.wind.frequency)
        noise = NoiseParams(sigma=tuple(s.noise.sigma),
                            sampling_interval=s.noise.sampling_interval)
    except ValueError as e:
        raise ValueError(f"transit: {e}") from None
    return TransitSettings(
        **s.plan_fields(), base=tuple(s.base),
        survey_point=tuple(s.survey_point),
        cruise_altitude=s.cruise_altitude, cruise_speed=s.cruise_speed,
        min_segment_time=s.min_segment_time,
        max_acceleration=s.max_acceleration, wind=wind, noise=noise,
        seed=s.seed)


__all__ = ["TransitScenario", "load_transit", "to_settings"]
