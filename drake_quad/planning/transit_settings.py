"""The transit plan settings (thesis Section 7.3), declared once.

:class:`TransitPlanSettings` is the one declaration of how a transit leg
is planned around keep-out cylinders, tracked and re-planned: its fields,
their defaults, units and sources, and their allowed ranges
(:meth:`TransitPlanSettings.check`). Both transit schemas extend it, so
its keys stand flat in both YAML files:

- the mission's ``transit`` section
  (:class:`drake_quad.mission.transit.section.TransitSection`,
  ``mission.transit.max_tilt`` in the shipped mission_transit.yaml);
- the trajopt transit scenario
  (:class:`drake_quad.planning.transit_scenario.TransitScenario`,
  ``transit.max_tilt``: ``max_tilt`` at the top of
  the shipped trajopt_transit.yaml).

The forms that run extend :class:`TransitPlan` (frozen, no defaults, the
same field names; lists become tuples, obstacles :class:`Obstacle`), built
from the loaded schema by :meth:`TransitPlanSettings.plan_fields` only.

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints.)
"""

import dataclasses as dc
import math

from drake_quad.checks.ranges import (check_bool, check_choice, check_int,
                                      check_range, check_vector, check_xy,
                                      outside)

#: [-] keep-out cylinders per scenario at most (each is a constraint per
#: knot of every leg).
MAX_OBSTACLES = 32


@dc.dataclass(frozen=True, kw_only=True)
class Obstacle:
    """A vertical cylinder standing on the ground (resolved)."""
    center: tuple                    # [m] (x, y) of the axis
    radius: float                    # [m] physical radius
    height: float                    # [m]


@dc.dataclass(kw_only=True)
class ObstacleSpec:
    """A vertical cylinder standing on the ground, as written in YAML:
    ``{center: [x, y], radius: r, height: h}``."""
    # [m] world (x, y) of its axis. Scenario input (no default place).
    center: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    # [m] physical radius (the plan keeps radius + keep_out_margin).
    # Scenario input; 1 m when not given.
    radius: float = 1.0
    # [m] height (rendered; the plan's keep-out is of infinite height).
    # Scenario input; 8 m (above the 5 m default cruise altitude).
    height: float = 8.0


@dc.dataclass(kw_only=True)
class TransitPlanSettings:
    """How a transit leg is planned (Hermite-Simpson collocation with mesh
    refinement, Section 4.4), tracked by TV-LQR and re-planned."""
    # Keep-out cylinders (in the mission also rendered and reported when
    # transit is not enabled). Scenario input.
    obstacles: list[ObstacleSpec] = dc.field(default_factory=list)
    # [m] added to each radius in the plan. Project choice: the vehicle's
    # 0.3 m half-size plus a tracking margin; the trajopt_transit legs fly
    # at most 0.49 m off their plan (`drake-quad trajopt trajopt_transit
    # --transit`).
    keep_out_margin: float = 1.0
    # [-] initial collocation segments per leg (mesh refinement adds
    # segments until the tolerances below are met). The thesis gives 50 for
    # the manoeuvres of Figs 6.60-6.67, nothing for transit legs. Project
    # choice, 30, measured with solve_trajectory of leg_problem at 20 / 30
    # / 40 initial segments (one run each): the initial mesh picks the
    # local optimum. On the legs of the default mission and of the shipped
    # trajopt_transit scenario (base -> (15, 20) of Fig 5.22 around
    # its two cylinders) 30 is best: outbound cost 2767 (5.64 s leg, 81
    # segments after 3 refinements, 2.5 s solve) against 3326 (6.75 s, 88,
    # 3.7 s) at 20 and 2543 but 189 segments and 48 s at 40; return 1787
    # (1.5 s solve) against 1786 (1.8 s) at 20 and 2265 at 40. On the
    # tests' 6.4 m hops 20 is better (cost 1238 against 2492 at 30), so
    # those tests set 20.
    num_segments: int = 30
    # [s] bounds [lo, hi] on each leg's free duration. Project choice; the
    # planned legs measured above last 2.5-6.8 s, the set-point legs of
    # trajopt_transit 15.6 s.
    duration_bounds: list[float] = dc.field(
        default_factory=lambda: [1.0, 60.0])
    # [rad] bound on the tilt at every knot of the plan. Project choice,
    # 25 deg (a per-axis 17.8 deg made IPOPT report the first mission leg
    # infeasible).
    max_tilt: float = 0.4363323
    # How max_tilt bounds it: "body_axis" (cos(phi) cos(theta) >=
    # cos(max_tilt) at every knot, the tilt of the body z axis) or
    # "per_axis" (|phi|, |theta| <= max_tilt, Eq 4.90's box bounds: a
    # diagonal leg then tilts the body axis to acos(cos^2 max_tilt), 34.9
    # deg for 25 deg). Project choice: the body axis (docs/
    # online_planner.md, the flown tilt of both).
    tilt_bound: str = "body_axis"
    # Plan on Plant A with Plant B's translational drag (Eq 3.18, k =
    # 0.3729 1/s), the vehicle that flies the legs. Project choice
    # (docs/online_planner.md): without it, at the legs' 8.75 m/s, Plant B
    # needs 36 deg of tilt for a path the plan flies at 25.
    plan_drag: bool = True
    # [rad] the plan keeps this much of max_tilt in reserve for the
    # tracking (its bound is max_tilt - tilt_reserve). Project choice, 2
    # deg (docs/online_planner.md): with the drag in the plan, the TV-LQR
    # flies a 25 deg plan at 26.5-26.7 deg in calm air and 29.5-29.7 deg
    # under the Eq 3.26 wind and sigma_z = 0.14 m noise it is not told of.
    tilt_reserve: float = 0.0349066
    # [m], [rad] per-segment accuracy of the plan (mesh refinement). Project
    # choice: 1 mm and 1 mrad per segment.
    position_tolerance: float = 1e-3
    attitude_tolerance: float = 1e-3
    # [m] tracking error from the plan that re-plans from the current state
    # (the mission measures it horizontally, its measured altitude carrying
    # the 0.14 m noise; planning.transit.track on x, y, z of the true
    # state). Project choice, below keep_out_margin: an error
    # that re-plans nothing leaves the vehicle outside the obstacle.
    replan_error: float = 0.5
    # [s] between tracking-error checks. Project choice: 10 Hz,
    # a tenth of the mission controllers' 100 Hz.
    check_interval: float = 0.1
    # [-] re-plans per leg at most. Project choice.
    max_replans: int = 3
    # [s] no re-plan with less than this left on the leg. Project
    # choice.
    min_replan_horizon: float = 1.0

    def check(self, path: str, *, sites=()) -> None:
        """Raises ValueError naming the first bad field under ``path``
        (e.g. ``mission.transit``) and its allowed range. ``sites``: (name,
        (x, y)) of the points the legs fly to or from; no keep-out (radius
        + keep_out_margin) may contain one."""
        if len(self.obstacles) > MAX_OBSTACLES:
            raise ValueError(f"{path}.obstacles has {len(self.obstacles)} "
                             f"entries; allowed: at most {MAX_OBSTACLES}")
        check_range(f"{path}.keep_out_margin", self.keep_out_margin, 0.0,
                    10.0, unit="m")
        for i, o in enumerate(self.obstacles):
            p = f"{path}.obstacles[{i}]"
            check_xy(f"{p}.center", o.center)
            check_range(f"{p}.radius", o.radius, 0.0, 100.0, lo_open=True,
                        unit="m")
            check_range(f"{p}.height", o.height, 0.0, 100.0, lo_open=True,
                        unit="m")
            keep = o.radius + self.keep_out_margin
            for name, (x, y) in sites:
                d = math.hypot(x - o.center[0], y - o.center[1])
                if d <= keep:
                    raise ValueError(
                        f"{p} (center = {list(o.center)}, radius {o.radius}"
                        f" + keep_out_margin {self.keep_out_margin}) covers "
                        f"{name} ({x:.2f}, {y:.2f}), {d:.2f} m from its "
                        f"axis; allowed: more than {keep:.2f} m")
        check_int(f"{path}.num_segments", self.num_segments, 4, 200)
        b = self.duration_bounds
        check_vector(f"{path}.duration_bounds", b, 2, 0.0, 1000.0,
                     names=("lo", "hi"), lo_open=True)
        if not b[1] > b[0]:
            raise outside(f"{path}.duration_bounds[1]", b[1], b[0], 1000.0,
                          lo_open=True, unit="s",
                          note="the upper bound must exceed the lower")
        check_range(f"{path}.max_tilt", self.max_tilt, 0.0, math.pi / 2,
                    lo_open=True, hi_open=True, unit="rad")
        check_choice(f"{path}.tilt_bound", self.tilt_bound,
                     ("body_axis", "per_axis"))
        check_bool(f"{path}.plan_drag", self.plan_drag)
        check_range(f"{path}.tilt_reserve", self.tilt_reserve, 0.0,
                    0.5 * self.max_tilt, unit="rad")
        check_range(f"{path}.position_tolerance", self.position_tolerance,
                    1e-9, 1.0, unit="m")
        check_range(f"{path}.attitude_tolerance", self.attitude_tolerance,
                    1e-9, 1.0, unit="rad")
        check_range(f"{path}.replan_error", self.replan_error, 0.0, 100.0,
                    lo_open=True, unit="m")
        check_range(f"{path}.check_interval", self.check_interval, 1e-3,
                    10.0, unit="s")
        check_int(f"{path}.max_replans", self.max_replans, 0, 20)
        check_range(f"{path}.min_replan_horizon", self.min_replan_horizon,
                    0.0, 100.0, unit="s")

    def plan_fields(self) -> dict:
        """The :class:`TransitPlan` fields of these settings (obstacles as
        :class:`Obstacle`, lists as tuples), for the frozen forms that
        extend it. Call after :meth:`check`."""
        fields = {f.name: getattr(self, f.name) for f in dc.fields(TransitPlan)}
        fields["obstacles"] = tuple(
            Obstacle(center=(float(o.center[0]), float(o.center[1])),
                     radius=float(o.radius), height=float(o.height))
            for o in self.obstacles)
        fields["duration_bounds"] = tuple(float(v)
                                          for v in self.duration_bounds)
        return fields


@dc.dataclass(frozen=True, kw_only=True)
class TransitPlan:
    """The plan settings as they run (units, sources and defaults:
    :class:`TransitPlanSettings`, whose fields these are, in its order).
    Extended by planning.transit.TransitSettings and the mission's
    ResolvedTransit, so :func:`drake_quad.planning.transit.leg_problem`
    builds the problems of both."""
    obstacles: tuple                 # Obstacle
    keep_out_margin: float
    num_segments: int
    duration_bounds: tuple
    max_tilt: float
    tilt_bound: str
    plan_drag: bool
    tilt_reserve: float
    position_tolerance: float
    attitude_tolerance: float
    replan_error: float
    check_interval: float
    max_replans: int
    min_replan_horizon: float


def map_obstacles(plan) -> tuple:
    """The obstacles of ``plan`` (a TransitPlan) that a plan made before
    the flight knows: those its ``known`` flags mark (the mission's
    ResolvedTransit has them); all when it has none."""
    known = getattr(plan, "known", ())
    if not known:
        return tuple(plan.obstacles)
    return tuple(o for o, k in zip(plan.obstacles, known) if k)


__all__ = ["MAX_OBSTACLES", "Obstacle", "ObstacleSpec", "TransitPlan",
           "TransitPlanSettings", "map_obstacles"]
