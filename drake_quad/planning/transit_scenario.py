"""Transit scenarios (diagrams/trajopt_transit.yaml): optimised legs around
obstacles against the mission's set-point legs, strictly loaded
(:func:`drake_quad.scenario.loading.load_typed`: a misspelt key fails
naming the field) and range-checked by :func:`to_settings` (ValueError
naming ``transit.<field>`` and its allowed range).

Units: SI, angles in radians.
"""

import math
import typing
from dataclasses import dataclass, field

from drake_quad.planning.transit import Obstacle, TransitSettings
from drake_quad.plants.disturbances import NoiseParams, WindParams
from drake_quad.scenario.loading import load_typed


@dataclass
class ObstacleSpec:
    # [m] world (x, y) of the axis of a vertical cylinder on the ground.
    center: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    # [m] its physical radius.
    radius: float = 1.0
    # [m] its height (rendered; the keep-out is of infinite height).
    height: float = 8.0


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


@dataclass
class TransitScenario:
    description: str = "Transit legs around obstacles"
    # [m] (x, y) of the base and of the survey point (thesis Fig 5.22).
    base: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    survey_point: typing.List[float] = field(
        default_factory=lambda: [15.0, 20.0])
    # [m] altitude of both legs.
    cruise_altitude: float = 5.0
    obstacles: typing.List[ObstacleSpec] = field(default_factory=list)
    # [m] added to each obstacle's radius for the keep-out cylinder (the
    # vehicle's half-size 0.3 m plus a tracking margin).
    keep_out_margin: float = 1.0
    # [-] initial Hermite-Simpson segments per leg (refined to tolerance).
    num_segments: int = 30
    # [s] bounds on each optimised leg's free final time.
    duration_bounds: typing.List[float] = field(
        default_factory=lambda: [1.0, 60.0])
    # [rad] |roll|, |pitch| bound of the plan.
    max_tilt: float = 0.4363323
    # [m], [rad] per-segment accuracy tolerances of the plan.
    position_tolerance: float = 1e-3
    attitude_tolerance: float = 1e-3
    # [m] position error from the plan that triggers a re-plan.
    replan_error: float = 0.5
    # [s] period of the tracking-error check.
    check_interval: float = 0.1
    # [-] re-plans allowed per leg.
    max_replans: int = 3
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


def _range(name, v, lo, hi, unit, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or \
            not math.isfinite(v) or (v <= lo if lo_open else v < lo) or v > hi:
        raise ValueError(f"transit.{name} = {v!r}; allowed range: "
                         f"{'(' if lo_open else '['}{lo}, {hi}] {unit}")


def to_settings(s: TransitScenario) -> TransitSettings:
    """The validated settings of a scenario; ValueError names the field."""
    for name in ("base", "survey_point"):
        v = getattr(s, name)
        if len(v) != 2 or not all(math.isfinite(float(a)) for a in v):
            raise ValueError(f"transit.{name} = {v!r}; allowed: [x, y] in m")
    if math.hypot(s.survey_point[0] - s.base[0],
                  s.survey_point[1] - s.base[1]) < 0.5:
        raise ValueError("transit.survey_point must be at least 0.5 m from "
                         "transit.base")
    _range("cruise_altitude", s.cruise_altitude, 0.5, 100.0, "m")
    _range("keep_out_margin", s.keep_out_margin, 0.0, 10.0, "m")
    for i, o in enumerate(s.obstacles):
        if len(o.center) != 2:
            raise ValueError(f"transit.obstacles[{i}].center = {o.center!r};"
                             f" allowed: [x, y] in m")
        _range(f"obstacles[{i}].radius", o.radius, 0.0, 100.0, "m", True)
        _range(f"obstacles[{i}].height", o.height, 0.0, 100.0, "m", True)
        for name in ("base", "survey_point"):
            p = getattr(s, name)
            if math.hypot(p[0] - o.center[0], p[1] - o.center[1]) <= \
                    o.radius + s.keep_out_margin:
                raise ValueError(f"transit.{name} lies inside the keep-out "
                                 f"of transit.obstacles[{i}]")
    if not (isinstance(s.num_segments, int) and 4 <= s.num_segments <= 200):
        raise ValueError(f"transit.num_segments = {s.num_segments!r}; "
                         f"allowed range: 4..200")
    if len(s.duration_bounds) != 2 or not \
            0.0 < s.duration_bounds[0] < s.duration_bounds[1] <= 1e3:
        raise ValueError(f"transit.duration_bounds = {s.duration_bounds!r}; "
                         f"allowed: [lo, hi] with 0 < lo < hi <= 1000 s")
    _range("max_tilt", s.max_tilt, 0.0, math.pi / 2, "rad", True)
    _range("position_tolerance", s.position_tolerance, 1e-9, 1.0, "m")
    _range("attitude_tolerance", s.attitude_tolerance, 1e-9, 1.0, "rad")
    _range("replan_error", s.replan_error, 0.0, 100.0, "m", True)
    _range("check_interval", s.check_interval, 1e-3, 10.0, "s")
    if not (isinstance(s.max_replans, int) and 0 <= s.max_replans <= 20):
        raise ValueError(f"transit.max_replans = {s.max_replans!r}; allowed "
                         f"range: 0..20")
    _range("cruise_speed", s.cruise_speed, 0.0, 50.0, "m/s", True)
    _range("min_segment_time", s.min_segment_time, 0.0, 1e3, "s", True)
    _range("max_acceleration", s.max_acceleration, 0.0, 50.0, "m/s^2", True)
    try:
        wind = WindParams(alpha=tuple(s.wind.alpha), beta=tuple(s.wind.beta),
                          frequency=s.wind.frequency)
        noise = NoiseParams(sigma=tuple(s.noise.sigma),
                            sampling_interval=s.noise.sampling_interval)
    except ValueError as e:
        raise ValueError(f"transit: {e}") from None
    return TransitSettings(
        base=tuple(s.base), survey_point=tuple(s.survey_point),
        cruise_altitude=s.cruise_altitude,
        obstacles=tuple(Obstacle(center=tuple(o.center), radius=o.radius,
                                 height=o.height) for o in s.obstacles),
        keep_out_margin=s.keep_out_margin, num_segments=s.num_segments,
        duration_bounds=tuple(s.duration_bounds), max_tilt=s.max_tilt,
        position_tolerance=s.position_tolerance,
        attitude_tolerance=s.attitude_tolerance,
        replan_error=s.replan_error, check_interval=s.check_interval,
        max_replans=s.max_replans, cruise_speed=s.cruise_speed,
        min_segment_time=s.min_segment_time,
        max_acceleration=s.max_acceleration, wind=wind, noise=noise,
        seed=s.seed)


__all__ = ["TransitScenario", "load_transit", "to_settings"]
