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

from drake_quad.planning.transit_settings import (TransitPlan,
                                                  TransitPlanSettings)
from drake_quad.checks.ranges import check_bool, check_range


@dc.dataclass(kw_only=True)
class TransitSection(TransitPlanSettings):
    """Optimised transit legs (off by default: the quintic set-point legs
    of the flight controller fly). The plan settings (obstacles,
    keep_out_margin, num_segments, ... min_replan_horizon), their defaults,
    units and sources are :class:`TransitPlanSettings`, shared with the
    trajopt transit scenario; the mission adds these."""
    # Plan each transit leg by collocation and track it by TV-LQR.
    enabled: bool = False
    # [m] a transfer flies a planned leg when it starts this close to the
    # leg's start (and ends at its goal); otherwise it is planned on entry
    # from the current state. Project choice: the retrieval's return leg
    # starts over the capsule, 0.72 m from the stored point.
    match_radius: float = 1.5


def check_transit(t: TransitSection, path: str, *, sites) -> None:
    """Raises ValueError naming the first bad field under ``path``.
    ``sites``: (name, (x, y)) of the base, the survey and the stored
    points; no keep-out (radius + margin) may contain one."""
    check_bool(f"{path}.enabled", t.enabled)
    t.check(path, sites=sites)
    check_range(f"{path}.match_radius", t.match_radius, 0.0, 100.0,
                unit="m")


@dc.dataclass(frozen=True, kw_only=True)
class TransitLeg:
    """A leg planned before the flight."""
    name: str
    start: tuple                     # [m] (x, y)
    goal: tuple                      # [m] (x, y)
    with_capsule: bool               # capsule on board (mass, inertia)
    phase: str                       # "deploy" | "retrieve"


@dc.dataclass(frozen=True, kw_only=True)
class ResolvedTransit(TransitPlan):
    """The transit section as it flies: the plan settings of
    :class:`TransitPlan` (so planning.transit's ``leg_problem`` builds the
    problems) and these. Built by :func:`resolve_transit` only: the
    defaults live in :class:`TransitSection`."""
    enabled: bool
    cruise_altitude: float           # [m] (the mission's)
    match_radius: float              # [m]
    # The legs planned before the flight (empty when not enabled).
    legs: tuple


def resolve_transit(t: TransitSection, *, plan) -> ResolvedTransit:
    """The resolved section; ``plan`` (MissionPlan) gives the legs: one
    sortie per capsule, so base -> point -> base for every deployment
    (capsule on board out, not back) and every retrieval (the reverse)."""
    legs = []
    if t.enabled:
        base = tuple(plan.base_xy)
        # (phase, its points, their name, capsule on board outbound)
        for phase, points, site, out_with in (
                ("deploy", plan.deploy_points, "survey point", True),
                ("retrieve", plan.retrieve_points, "stored point", False)):
            for k, p in enumerate(points):
                p = tuple(p)
                legs += [TransitLeg(name=f"base -> {site} {k}", start=base,
                                    goal=p, with_capsule=out_with,
                                    phase=phase),
                         TransitLeg(name=f"{site} {k} -> base", start=p,
                                    goal=base, with_capsule=not out_with,
                                    phase=phase)]
    return ResolvedTransit(
        **t.plan_fields(), enabled=t.enabled,
        cruise_altitude=plan.cruise_altitude, match_radius=t.match_radius,
        legs=tuple(legs))


__all__ = ["ResolvedTransit", "TransitLeg",
           "TransitSection", "check_transit", "resolve_transit"]
