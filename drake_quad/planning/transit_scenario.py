"""Transit scenarios (diagrams/trajopt_transit.yaml): optimised legs around
obstacles against the mission's set-point legs, strictly loaded
(:func:`drake_quad.scenario.loading.load_typed`: a misspelt key fails
naming the field) and range-checked by :func:`to_settings` (ValueError
naming ``transit.<field>`` and its allowed range). The plan settings
(obstacles, keep_out_margin, num_segments, ... max_replans) are
:class:`drake_quad.planning.transit_settings.TransitPlanSettings`, shared
with the mission's ``transit`` section; this schema adds the two legs'
ends, the set-point legs and the disturbances (the shared wind and noise
sections of :mod:`drake_quad.scenario.sections`, written as in a mission
file: ``noise: {sigma: {z: 0.14}}``).

Units: SI, angles in radians.

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints.)
"""

import math
import typing
from dataclasses import dataclass, field

from drake_quad.checks.ranges import check_range, check_xy
from drake_quad.planning.transit import TransitSettings
from drake_quad.planning.transit_settings import TransitPlanSettings
from drake_quad.plants.state import STATE_NAMES
from drake_quad.scenario.deprecated import warn_deprecated
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import NoiseSection, WindSection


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
    # The mission's wind (Eq 3.26, Section 6.4.2) and sensor noise (Table
    # 6.1's sigma_z by state name), the sections every scenario shares.
    wind: WindSection = field(default_factory=WindSection)
    noise: NoiseSection = field(default_factory=NoiseSection)
    # [-] noise seed.
    seed: int = 0


def _migrate(data, path: str):
    """The deprecated 12-entry ``noise.sigma`` list (thesis state order)
    as the shared section's mapping by state name."""
    noise = data.get("noise") if isinstance(data, dict) else None
    sigma = noise.get("sigma") if isinstance(noise, dict) else None
    if not isinstance(sigma, list):
        return data
    warn_deprecated(f"{path}.noise.sigma as a list",
                    f"{path}.noise.sigma by state name",
                    how="e.g. {z: 0.14}; the names are "
                    + ", ".join(STATE_NAMES))
    if len(sigma) != len(STATE_NAMES):
        raise ValueError(f"{path}.noise.sigma has {len(sigma)} entries; "
                         f"need {len(STATE_NAMES)} ({', '.join(STATE_NAMES)})")
    # Every state named (zeros too): the mapping replaces the default's z.
    return dict(data, noise=dict(noise, sigma=dict(zip(STATE_NAMES, sigma))))


def load_transit(filename, overrides: str | None = None) -> TransitScenario:
    """Strict load of a transit scenario file, then range checks."""
    s = load_typed(TransitScenario, filename=filename, overrides=overrides,
                   root="transit", migrate=_migrate)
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
    wind = s.wind.params("transit.wind")
    noise = s.noise.params("transit.noise")
    return TransitSettings(
        **s.plan_fields(), base=tuple(s.base),
        survey_point=tuple(s.survey_point),
        cruise_altitude=s.cruise_altitude, cruise_speed=s.cruise_speed,
        min_segment_time=s.min_segment_time,
        max_acceleration=s.max_acceleration, wind=wind, noise=noise,
        seed=s.seed)


__all__ = ["TransitScenario", "load_transit", "to_settings"]
