"""The online planner's settings (thesis Section 7.3), declared once.

:class:`OnlinePlannerSection` is the YAML form (the mission's
``transit.online_planner``): every field with its unit, default and
source, :meth:`OnlinePlannerSection.check` for the allowed ranges, and
:meth:`OnlinePlannerSection.resolve` for the frozen form that runs,
:class:`PlannerSettings` (the horizon problem's
:class:`~drake_quad.planning.horizon.HorizonSettings` and the route's and
sensing's settings). Fields left null take what the mission gives them
(its cruise and climb speeds); the vehicle's body-sphere radius, drag and
attitude lag are given to :meth:`OnlinePlannerSection.resolve`.

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints.)
"""

import dataclasses as dc
import math
import typing

from drake_quad.planning.horizon_model import GRAVITY, HorizonSettings
from drake_quad.checks.ranges import (check_bool, check_choice,
                                      check_int, check_range)

ROUTE_METHODS = ("visibility_graph", "gcs")


@dc.dataclass(frozen=True, kw_only=True)
class PlannerSettings:
    """The online planner as it runs (units and sources:
    :class:`OnlinePlannerSection`)."""
    horizon: HorizonSettings
    body_radius: float               # [m]
    keep_out_margin: float           # [m]
    route_clearance: float           # [m]
    corridor_reach: float            # [m]
    sensing_range: float             # [m]
    reset_distance: float            # [m]
    route_method: str

    @property
    def inflation(self) -> float:
        """[m] What each obstacle's radius grows by in the plan: the body
        sphere and the margin."""
        return self.body_radius + self.keep_out_margin


@dc.dataclass(kw_only=True)
class OnlinePlannerSection:
    """A receding-horizon planner on the double integrator flies the
    transit legs: the flight controller tracks its position, velocity and
    acceleration (thesis Section 7.3)."""
    # Fly the transit legs with the online planner.
    enabled: bool = False
    # [s] re-plan period, which is the horizon's knot spacing. Project
    # choice: 10 Hz, the rate the thesis's future work asks for.
    period: float = 0.1
    # [-] steps over the horizon (2.5 s at 0.1 s). Project choice: more
    # than the 0.9 s the 3 m/s cruise needs to stop at the tilt bound.
    steps: int = 25
    # [rad] body-axis tilt bound of the plan (a cone on the acceleration):
    # the position loop's 20 deg (thesis Section 4.2.4).
    max_tilt: float = 0.3490659
    # [-] bounds on a_z + g as fractions of g. Project choice: 0.6 .. 1.3
    # (the rotors give about 2.4 g at a 90 % rotor limit with the capsule).
    min_thrust: float = 0.6
    max_thrust: float = 1.3
    # [m/s^3] bound on the change of the commanded specific force per
    # second (planning.horizon). Project choice: a tilt command rate of
    # about 2 rad/s, which the attitude lag the plan models smooths.
    max_jerk: float = 20.0
    # [m/s] horizontal / vertical speed bounds; null: the mission's
    # cruise_speed / climb_speed.
    max_speed: typing.Optional[float] = None
    max_climb_speed: typing.Optional[float] = None
    # [m] lowest planned altitude.
    min_altitude: float = 1.0
    # Cost weights (planning.horizon): horizontal and vertical position,
    # acceleration, jerk.
    position_weight: float = 1.0
    vertical_weight: float = 10.0
    acceleration_weight: float = 0.05
    jerk_weight: float = 0.01
    # [m] kept between the body sphere and an obstacle's surface in the
    # plan. Project choice: the flight controller's tracking error under
    # light turbulence stays well inside 0.3 m.
    keep_out_margin: float = 0.3
    # [m] the route keeps this much more than the corridors (room around
    # each waypoint in both corridors that share it).
    route_clearance: float = 0.3
    # [m] each corridor reaches this far beyond its route segment.
    corridor_reach: float = 5.0
    # [m] an obstacle not on the map becomes known when its surface comes
    # this close to the vehicle's centre. Project choice: 8 m, about 2.7 s
    # at 3 m/s, more than the horizon.
    sensing_range: float = 8.0
    # [m] the plan restarts from the measured state when the vehicle is
    # this far (horizontally) from it.
    reset_distance: float = 1.0
    # Route search: "visibility_graph" (planning.corridors: exact on
    # discs, ~0.1 s) or "gcs" (Drake's GcsTrajectoryOptimization over
    # Iris regions, planning.gcs_route; the reference method, slower).
    route_method: str = "visibility_graph"

    def check(self, path: str) -> None:
        """Raises ValueError naming the first bad field under ``path``."""
        check_bool(f"{path}.enabled", self.enabled)
        check_range(f"{path}.period", self.period, 0.01, 0.1, unit="s")
        check_int(f"{path}.steps", self.steps, 5, 100)
        check_range(f"{path}.max_tilt", self.max_tilt, 0.0,
                    math.radians(45.0), lo_open=True, unit="rad")
        check_range(f"{path}.min_thrust", self.min_thrust, 0.0, 1.0,
                    lo_open=True, hi_open=True)
        check_range(f"{path}.max_thrust", self.max_thrust, 1.0, 2.5,
                    lo_open=True)
        check_range(f"{path}.max_jerk", self.max_jerk, 0.0, 1000.0,
                    lo_open=True, unit="m/s^3")
        if self.max_speed is not None:
            check_range(f"{path}.max_speed", self.max_speed, 0.0, 20.0,
                        lo_open=True, unit="m/s")
        if self.max_climb_speed is not None:
            check_range(f"{path}.max_climb_speed", self.max_climb_speed,
                        0.0, 10.0, lo_open=True, unit="m/s")
        check_range(f"{path}.min_altitude", self.min_altitude, 0.0, 50.0,
                    unit="m")
        for name in ("position_weight", "vertical_weight",
                     "acceleration_weight", "jerk_weight"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0, 1e4)
        for name in ("position_weight", "vertical_weight"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{path}.{name} must be > 0")
        check_range(f"{path}.keep_out_margin", self.keep_out_margin, 0.0,
                    5.0, unit="m")
        check_range(f"{path}.route_clearance", self.route_clearance, 0.0,
                    5.0, unit="m")
        check_range(f"{path}.corridor_reach", self.corridor_reach, 0.5,
                    100.0, unit="m")
        check_range(f"{path}.sensing_range", self.sensing_range, 0.0, 100.0,
                    unit="m")
        check_range(f"{path}.reset_distance", self.reset_distance, 0.1,
                    20.0, unit="m")
        check_choice(f"{path}.route_method", self.route_method,
                     ROUTE_METHODS)

    def resolve(self, *, cruise_speed: float, climb_speed: float,
                body_radius: float, drag: float = 0.0,
                lag_x=(0.0, 0.0), lag_y=(0.0, 0.0)) -> PlannerSettings:
        """The frozen settings; null fields take the given values.
        ``body_radius`` [m]: the vehicle's body sphere. ``drag``
        [1/s], ``lag_x``, ``lag_y``: the vehicle's translational drag and
        its flight controller's attitude lag (planning.horizon; e.g.
        :func:`attitude_lag` of the backstepping gains)."""
        horizon = HorizonSettings(
            step=self.period, steps=self.steps, max_tilt=self.max_tilt,
            drag=drag, lag_x=tuple(lag_x), lag_y=tuple(lag_y),
            min_thrust_acceleration=self.min_thrust * GRAVITY,
            max_thrust_acceleration=self.max_thrust * GRAVITY,
            max_jerk=self.max_jerk,
            max_speed=(cruise_speed if self.max_speed is None
                       else self.max_speed),
            max_climb_speed=(climb_speed if self.max_climb_speed is None
                             else self.max_climb_speed),
            min_altitude=self.min_altitude,
            position_weight=self.position_weight,
            vertical_weight=self.vertical_weight,
            acceleration_weight=self.acceleration_weight,
            jerk_weight=self.jerk_weight)
        horizon.check()
        return PlannerSettings(
            horizon=horizon,
            body_radius=body_radius,
            keep_out_margin=self.keep_out_margin,
            route_clearance=self.route_clearance,
            corridor_reach=self.corridor_reach,
            sensing_range=self.sensing_range,
            reset_distance=self.reset_distance,
            route_method=self.route_method)


def attitude_lag(gains) -> tuple:
    """((c1, c0) of world x, (c1, c0) of world y) of the flight
    controller's attitude loop (BacksteppingGains, Table 6.2): the error
    dynamics s^2 + (pa + pb) s + (1 + pa pb) of a set-point tilt with zero
    rate (thesis Eq 4.18-4.22, the position loop's set-points of Eq 4.44),
    pitch (p3, p4) moving the vehicle along x and roll (p1, p2) along y at
    yaw 0."""
    def lag(pa, pb):
        return (pa + pb, 1.0 + pa * pb)
    return lag(gains.p3, gains.p4), lag(gains.p1, gains.p2)


__all__ = ["OnlinePlannerSection", "PlannerSettings", "ROUTE_METHODS",
           "attitude_lag"]
