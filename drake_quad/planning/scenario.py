"""Trajectory-optimisation scenarios (drake_quad/scenarios/trajopt_*.yaml), loaded
strictly into typed dataclasses with the project's loader
(:func:`drake_quad.scenario.loading.load_typed`: a misspelt key or a wrong
type fails naming the field; ranges are checked by :func:`to_problem`).

Units: SI, angles in radians (the thesis's 5 degree references are written
as 0.0872665 rad in the files).
"""

import math
import typing
from dataclasses import dataclass, field

from drake_quad.checks.ranges import check_choice, reroot
from drake_quad.planning.problem import (BoxObstacle, CylinderObstacle,
                                         GUESSES, SOLVERS, TRANSCRIPTIONS,
                                         TrajectoryProblem, Waypoint)
from drake_quad.planning.tracking import MODES
from drake_quad.scenario.loading import load_typed


@dataclass
class CylinderSpec:
    # [m] world (x, y) of the axis.
    center: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    # [m] radius including the vehicle's margin.
    radius: float = 1.0


@dataclass
class BoxSpec:
    # [m] world (x, y, z) low corner / high corner.
    lower: typing.List[float] = field(default_factory=lambda: [0.0] * 3)
    upper: typing.List[float] = field(default_factory=lambda: [1.0] * 3)


@dataclass
class WaypointSpec:
    # [-] knot index (0 < knot < num_segments).
    knot: int = 25
    # [m] world (x, y, z).
    position: typing.List[float] = field(default_factory=lambda: [0.0] * 3)
    # zero velocity at the waypoint.
    at_rest: bool = False


@dataclass
class TrajoptScenario:
    # "plant_a" (12 states) or a channel: altitude, roll, pitch, yaw.
    model: str = "plant_a"
    # Initial / final state, thesis order (12 values, or [q, q'] for a
    # channel) [m, m/s, rad, rad/s].
    start: typing.List[float] = field(default_factory=list)
    goal: typing.List[float] = field(default_factory=list)
    # [-] Hermite-Simpson segments (thesis Section 6.5: 50).
    num_segments: int = 50
    # [s] fixed final time; null = free final time within duration_bounds.
    duration: typing.Optional[float] = None
    # [s] bounds on a free final time.
    duration_bounds: typing.List[float] = field(
        default_factory=lambda: [0.5, 20.0])
    # [m] altitude lower bound (landing-skid height).
    min_altitude: float = 0.15
    # [rad] |roll|, |pitch| bound.
    max_tilt: float = math.radians(45.0)
    # "per_axis" (|roll|, |pitch| <= max_tilt) or "body_axis" (the body z
    # axis within max_tilt of the vertical: cos(phi) cos(theta) >=
    # cos(max_tilt)).
    tilt_bound: str = "per_axis"
    # [-] usable fraction of W_max^2 in the mixer limits.
    rotor_limit_fraction: float = 1.0
    # [m] per-segment position error tolerance of mesh refinement (each
    # segment's input integrated through the plant from its start knot).
    position_tolerance: float = 1e-3
    # [rad] the same for roll, pitch and yaw.
    attitude_tolerance: float = 1e-3
    # [-] at most this many refinements (segment splits + re-solves).
    max_refinements: int = 8
    # "casadi_ipopt" (IPOPT, exact Hessian, through CasADi), "drake_ipopt"
    # or "drake_snopt" (Drake's solvers on DirectCollocation).
    solver: str = "casadi_ipopt"
    # "first_order_hold" (Drake's NLP: linear input between knots,
    # trapezoidal cost) or "thesis" (Eq 4.94 midpoint controls, Eq 4.92
    # Simpson cost; casadi_ipopt only).
    transcription: str = "first_order_hold"
    # "flat" (closed-form flat-output manoeuvre) or "straight_line".
    initial_guess: str = "flat"
    # Tracking simulations to run: open_loop, lqr, backstepping.
    tracking: typing.List[str] = field(
        default_factory=lambda: ["open_loop", "lqr"])
    waypoints: typing.List[WaypointSpec] = field(default_factory=list)
    cylinders: typing.List[CylinderSpec] = field(default_factory=list)
    boxes: typing.List[BoxSpec] = field(default_factory=list)


def load_scenario(filename, overrides: str | None = None) -> TrajoptScenario:
    """Strict load of a trajopt scenario file, then range checks."""
    s = load_typed(TrajoptScenario, filename=filename, overrides=overrides,
                   root="trajopt")
    to_problem(s)  # validates
    return s


def to_problem(s: TrajoptScenario) -> TrajectoryProblem:
    """The problem of a scenario; ValueError names the bad field."""
    check_choice("trajopt.solver", s.solver, SOLVERS)
    check_choice("trajopt.transcription", s.transcription, TRANSCRIPTIONS)
    if s.transcription == "thesis" and s.solver != "casadi_ipopt":
        raise ValueError(f"trajopt.transcription = 'thesis' needs "
                         f"trajopt.solver = 'casadi_ipopt' (is "
                         f"{s.solver!r})")
    check_choice("trajopt.initial_guess", s.initial_guess, GUESSES)
    for i, m in enumerate(s.tracking):
        check_choice(f"trajopt.tracking[{i}]", m, MODES)
    for name, items, build in (
            ("waypoints", s.waypoints, lambda w: Waypoint(
                knot=w.knot, position=tuple(w.position), at_rest=w.at_rest)),
            ("cylinders", s.cylinders, lambda c: CylinderObstacle(
                center=tuple(c.center), radius=c.radius)),
            ("boxes", s.boxes, lambda b: BoxObstacle(
                lower=tuple(b.lower), upper=tuple(b.upper)))):
        for i, item in enumerate(items):
            try:
                build(item)
            except ValueError as e:
                owner = str(e).split(".", 1)[0]
                raise reroot(e, owner, f"trajopt.{name}[{i}]") from None
    try:
        return TrajectoryProblem(
            model=s.model, start=tuple(s.start), goal=tuple(s.goal),
            num_segments=s.num_segments, duration=s.duration,
            duration_bounds=tuple(s.duration_bounds),
            min_altitude=s.min_altitude, max_tilt=s.max_tilt,
            tilt_bound=s.tilt_bound, rotor_limit_fraction=s.rotor_limit_fraction,
            position_tolerance=s.position_tolerance,
            attitude_tolerance=s.attitude_tolerance,
            max_refinements=s.max_refinements,
            waypoints=tuple(Waypoint(knot=w.knot, position=tuple(w.position),
                                     at_rest=w.at_rest)
                            for w in s.waypoints),
            cylinders=tuple(CylinderObstacle(center=tuple(c.center),
                                             radius=c.radius)
                            for c in s.cylinders),
            boxes=tuple(BoxObstacle(lower=tuple(b.lower),
                                    upper=tuple(b.upper)) for b in s.boxes))
    except ValueError as e:
        raise reroot(e, "TrajectoryProblem", "trajopt") from None
