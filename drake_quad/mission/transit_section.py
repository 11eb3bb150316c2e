"""The mission's ``transit`` section (thesis Section 7.3): optimised transit
legs around keep-out cylinders, tracked by TV-LQR, and its resolved form.

``transit.obstacles`` (vertical cylinders on the ground) are part of the
scene whether or not ``transit.enabled``: they are rendered (camera and
Meshcat) and reported (closest approach), so the same scenario flies the
set-point legs (enabled: false, straight through them) or the optimised
legs (enabled: true) for the comparison of
:mod:`drake_quad.mission.transit_report`.

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import math

from drake_quad.planning.transit import Obstacle
from drake_quad.scenario.checks import (check_bool, check_int, check_range,
                                        check_xy)


@dc.dataclass(kw_only=True)
class ObstacleSection:
    """A vertical cylinder standing on the ground."""
    # [m] world x, y of its axis.
    x: float = 0.0
    y: float = 0.0
    # [m] physical radius (the plan keeps radius + keep_out_margin).
    radius: float = 1.0
    # [m] height (rendered; the plan's keep-out is of infinite height).
    height: float = 8.0


@dc.dataclass(kw_only=True)
class TransitSection:
    """Optimised transit legs (off by default: the quintic set-point legs
    of the flight controller fly)."""
    # Plan each transit leg by collocation and track it by TV-LQR.
    enabled: bool = False
    # Keep-out cylinders (also rendered and reported when not enabled).
    obstacles: list[ObstacleSection] = dc.field(default_factory=list)
    # [m] added to each radius in the plan (vehicle half-size + tracking).
    keep_out_margin: float = 1.0
    # [-] initial collocation segments per leg (mesh refinement adds).
    num_segments: int = 20
    # [s] bounds on each leg's (free) duration.
    duration_bounds: list[float] = dc.field(
        default_factory=lambda: [1.0, 60.0])
    # [rad] bound on |phi| and on |theta| at every knot of the plan (a
    # constraint per axis: the tilt acos(cos phi cos theta) of a diagonal
    # leg reaches acos(cos^2 max_tilt), 34.9 deg for 25 deg).
    max_tilt: float = 0.4363323
    # [m], [rad] per-segment accuracy of the plan (mesh refinement).
    position_tolerance: float = 1e-3
    attitude_tolerance: float = 1e-3
    # [m] horizontal tracking error that re-plans from the current state.
    replan_error: float = 0.5
    # [s] between tracking-error checks.
    check_interval: float = 0.1
    # [-] re-plans per leg at most.
    max_replans: int = 3
    # [s] no re-plan with less than this left on the leg.
    min_replan_horizon: float = 1.0
    # [m] a transfer flies a planned leg when it starts this close to the
    # leg's start (and ends at its goal); otherwise it is planned on entry
    # from the current state.
    match_radius: float = 1.5


def check_transit(t: TransitSection, path: str, *, base, sites) -> None:
    """Raises ValueError naming the first bad field under ``path``.
    ``sites``: (name, (x, y)) of the survey and stored points; no keep-out
    (radius + margin) may contain the base or a site."""
    check_bool(f"{path}.enabled", t.enabled)
    if len(t.obstacles) > 32:
        raise ValueError(f"{path}.obstacles has {len(t.obstacles)} entries;"
                         " allowed: at most 32")
    check_range(f"{path}.keep_out_margin", t.keep_out_margin, 0.0, 10.0)
    for i, o in enumerate(t.obstacles):
        p = f"{path}.obstacles[{i}]"
        check_xy(p, [o.x, o.y])
        check_range(f"{p}.radius", o.radius, 0.0, 100.0, lo_open=True)
        check_range(f"{p}.height", o.height, 0.0, 100.0, lo_open=True)
        keep = o.radius + t.keep_out_margin
        for name, (x, y) in (("base", tuple(base)), *sites):
            d = math.hypot(x - o.x, y - o.y)
            if d <= keep:
                raise ValueError(
                    f"{p} (x = {o.x}, y = {o.y}, radius {o.radius} + "
                    f"keep_out_margin {t.keep_out_margin}) covers {name} "
                    f"({x:.2f}, {y:.2f}), {d:.2f} m from its axis; allowed:"
                    f" more than {keep:.2f} m")
    check_int(f"{path}.num_segments", t.num_segments, 4, 200)
    b = t.duration_bounds
    if len(b) != 2 or not all(isinstance(v, (int, float)) for v in b) or \
            not 0.0 < b[0] < b[1] <= 1000.0:
        raise ValueError(f"{path}.duration_bounds = {b!r}; allowed: [lo, hi]"
                         " with 0 < lo < hi <= 1000 s")
    check_range(f"{path}.max_tilt", t.max_tilt, 0.0, math.pi / 2,
                lo_open=True, hi_open=True)
    check_range(f"{path}.position_tolerance", t.position_tolerance, 1e-9,
                1.0)
    check_range(f"{path}.attitude_tolerance", t.attitude_tolerance, 1e-9,
                1.0)
    check_range(f"{path}.replan_error", t.replan_error, 0.0, 100.0,
                lo_open=True)
    check_range(f"{path}.check_interval", t.check_interval, 1e-3, 10.0)
    check_int(f"{path}.max_replans", t.max_replans, 0, 20)
    check_range(f"{path}.min_replan_horizon", t.min_replan_horizon, 0.0,
                100.0)
    check_range(f"{path}.match_radius", t.match_radius, 0.0, 100.0)


@dc.dataclass(frozen=True, kw_only=True)
class TransitLeg:
    """A leg planned before the flight."""
    name: str
    start: tuple                     # [m] (x, y)
    goal: tuple                      # [m] (x, y)
    with_capsule: bool               # capsule on board (mass, inertia)
    phase: str                       # "deploy" | "retrieve"


@dc.dataclass(frozen=True, kw_only=True)
class ResolvedTransit:
    """The transit section as it flies (names as planning.transit's
    TransitSettings where they mean the same, so its ``leg_problem``
    builds the problems). Built by :func:`resolve_transit` only: the
    defaults live in :class:`TransitSection`."""
    enabled: bool
    obstacles: tuple                 # planning.transit.Obstacle
    cruise_altitude: float           # [m] (the mission's)
    keep_out_margin: float
    num_segments: int
    duration_bounds: tuple
    max_tilt: float
    position_tolerance: float
    attitude_tolerance: float
    replan_error: float
    check_interval: float
    max_replans: int
    min_replan_horizon: float
    match_radius: float
    # The legs planned before the flight (empty when not enabled).
    legs: tuple


def resolve_transit(t: TransitSection, *, plan) -> ResolvedTransit:
    """The resolved section; ``plan`` (MissionPlan) gives the legs: one
    sortie per capsule, so base -> point -> base for every deployment
    (capsule on board out, not back) and every retrieval (the reverse)."""
    legs = []
    if t.enabled:
        base = tuple(plan.base_xy)
        for k, p in enumerate(plan.deploy_points):
            legs += [TransitLeg(name=f"base -> survey point {k}", start=base,
                                goal=tuple(p), with_capsule=True,
                                phase="deploy"),
                     TransitLeg(name=f"survey point {k} -> base",
                                start=tuple(p), goal=base,
                                with_capsule=False, phase="deploy")]
        for k, p in enumerate(plan.retrieve_points):
            legs += [TransitLeg(name=f"base -> stored point {k}", start=base,
                                goal=tuple(p), with_capsule=False,
                                phase="retrieve"),
                     TransitLeg(name=f"stored point {k} -> base",
                                start=tuple(p), goal=base,
                                with_capsule=True, phase="retrieve")]
    return ResolvedTransit(
        enabled=t.enabled,
        obstacles=tuple(Obstacle(center=(float(o.x), float(o.y)),
                                 radius=float(o.radius),
                                 height=float(o.height))
                        for o in t.obstacles),
        cruise_altitude=plan.cruise_altitude,
        keep_out_margin=t.keep_out_margin, num_segments=t.num_segments,
        duration_bounds=tuple(float(v) for v in t.duration_bounds),
        max_tilt=t.max_tilt, position_tolerance=t.position_tolerance,
        attitude_tolerance=t.attitude_tolerance,
        replan_error=t.replan_error, check_interval=t.check_interval,
        max_replans=t.max_replans, min_replan_horizon=t.min_replan_horizon,
        match_radius=t.match_radius, legs=tuple(legs))


__all__ = ["ObstacleSection", "ResolvedTransit", "TransitLeg",
           "TransitSection", "check_transit", "resolve_transit"]
