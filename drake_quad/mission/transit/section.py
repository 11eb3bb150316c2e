"""The mission's ``transit`` section (thesis Section 7.3): optimised transit
legs around keep-out cylinders, tracked by TV-LQR, and its resolved form.

``transit.obstacles`` (vertical cylinders on the ground) are part of the
scene whether or not ``transit.enabled``: they are rendered (camera and
Meshcat) and reported (closest approach), so the same scenario flies the
set-point legs (enabled: false, straight through them) or the optimised
legs (enabled: true) for the comparison of
:mod:`drake_quad.mission.transit.report`.

``transit.online_planner`` flies the transit legs with the online
planner instead (drake_quad.planning.online_planner: a receding-horizon
problem on the double integrator at 10 Hz, its reference tracked by the
flight controller); ``transit.forest`` adds a seeded random field of trunks
(drake_quad.planning.forest) to the obstacles, some of them not on the
map. Whenever there are obstacles, the body sphere's clearance to them and
every contact are recorded (drake_quad.planning.obstacle_monitor);
``end_on_collision`` makes a contact end the run.

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import typing

from drake_quad.planning.forest import ForestSection, make_forest
from drake_quad.planning.online_settings import (OnlinePlannerSection,
                                                 PlannerSettings,
                                                 attitude_lag)
from drake_quad.planning.transit_settings import (TransitPlan,
                                                  TransitPlanSettings)
from drake_quad.checks.ranges import check_bool, check_range
from drake_quad.plants.parameters import QuadrotorParams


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
    # The online planner (planning.online_settings); exclusive with
    # ``enabled``.
    online_planner: OnlinePlannerSection = dc.field(
        default_factory=OnlinePlannerSection)
    # A random field of trunks added to ``obstacles``; null: none.
    forest: typing.Optional[ForestSection] = None
    # [m] radius of the vehicle's body sphere (clearance, collisions, the
    # online planner's keep-out); null: arm length + rotor radius (Table
    # 6.1 l = 0.45 m, Section 3.5.5 r = 0.1905 m: 0.6405 m, the sphere that
    # holds the rotor discs).
    body_radius: typing.Optional[float] = None
    # A contact of the body sphere with an obstacle ends the run (a
    # crash); false: it is recorded and the run goes on.
    end_on_collision: bool = False


def check_transit(t: TransitSection, path: str, *, sites) -> None:
    """Raises ValueError naming the first bad field under ``path``.
    ``sites``: (name, (x, y)) of the base, the survey and the stored
    points; no keep-out (radius + margin) may contain one."""
    check_bool(f"{path}.enabled", t.enabled)
    t.check(path, sites=sites)
    check_range(f"{path}.match_radius", t.match_radius, 0.0, 100.0,
                unit="m")
    t.online_planner.check(f"{path}.online_planner")
    if t.enabled and t.online_planner.enabled:
        raise ValueError(f"{path}.enabled and {path}.online_planner.enabled "
                         "are both true; allowed: at most one (legs "
                         "planned before the flight, or online)")
    if t.forest is not None:
        t.forest.check(f"{path}.forest")
    if t.body_radius is not None:
        check_range(f"{path}.body_radius", t.body_radius, 0.0, 5.0,
                    lo_open=True, unit="m")
    check_bool(f"{path}.end_on_collision", t.end_on_collision)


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
    # Which obstacles are on the map (the forest's pop-ups are not; plans
    # before the flight know only these); empty: all of them.
    known: tuple
    # The online planner's settings; None: it does not fly.
    online: PlannerSettings | None
    # [m] the body sphere's radius.
    body_radius: float
    end_on_collision: bool


def resolve_transit(t: TransitSection, *, plan, seed: int = 0,
                    plant=None, flight=None, speeds=(3.0, 1.5)
                    ) -> ResolvedTransit:
    """The resolved section; ``plan`` (MissionPlan) gives the legs: one
    sortie per capsule, so base -> point -> base for every deployment
    (capsule on board out, not back) and every retrieval (the reverse).
    ``seed``: the mission's (the forest's draw when it names none);
    ``plant`` (PlantConfig: body sphere, drag), ``flight``
    (BacksteppingGains: the attitude lag) and ``speeds`` (the cruise and
    climb speeds) resolve the online planner."""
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
    fields = t.plan_fields()
    q = QuadrotorParams() if plant is None else plant.quad
    body = (t.body_radius if t.body_radius is not None
            else q.arm_length + q.rotor_radius)
    online = None
    if t.online_planner.enabled:
        lag_x, lag_y = ((0.0, 0.0), (0.0, 0.0)) if flight is None \
            else attitude_lag(flight)
        online = t.online_planner.resolve(
            cruise_speed=speeds[0], climb_speed=speeds[1], body_radius=body,
            drag=q.drag_translation, lag_x=lag_x,
            lag_y=lag_y)
    known = ()
    if t.forest is not None:
        sites = [tuple(plan.base_xy), *map(tuple, plan.deploy_points),
                 *map(tuple, plan.retrieve_points)]
        inflation = online.inflation if online is not None \
            else body + t.keep_out_margin
        forest = make_forest(t.forest, sites, seed=seed, inflation=inflation)
        known = (True,) * len(fields["obstacles"]) + forest.known
        fields["obstacles"] = fields["obstacles"] + forest.obstacles
    return ResolvedTransit(
        **fields, known=known, enabled=t.enabled,
        cruise_altitude=plan.cruise_altitude, match_radius=t.match_radius,
        legs=tuple(legs), online=online, body_radius=body,
        end_on_collision=t.end_on_collision)


__all__ = ["ResolvedTransit", "TransitLeg",
           "TransitSection", "check_transit", "resolve_transit"]
