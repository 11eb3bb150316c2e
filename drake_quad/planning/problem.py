"""The trajectory optimisation problem as data (thesis Section 4.4, Eq 4.89-4.90).

Every field has a unit and is validated on construction; a bad value raises a
ValueError naming the field and its allowed range before any work starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_quad.checks.ranges import (check_choice, check_int, check_range,
                                     check_vector, outside)
from drake_quad.planning.dynamics import CHANNELS

MODELS = ("plant_a",) + tuple(CHANNELS)
# "casadi_ipopt" (default): IPOPT with the exact Hessian through CasADi;
# "drake_ipopt" / "drake_snopt": Drake's solvers on DirectCollocation.
SOLVERS = ("casadi_ipopt", "drake_ipopt", "drake_snopt")
# "first_order_hold": Drake's DirectCollocation NLP (input linear between
# knots, trapezoidal cost); "thesis": Eq 4.94 midpoint controls as decision
# variables and Eq 4.92 Simpson quadrature of the cost (casadi_ipopt only).
TRANSCRIPTIONS = ("first_order_hold", "thesis")
GUESSES = ("flat", "straight_line")
# How max_tilt bounds the attitude (plant_a): "per_axis" |phi|, |theta| <=
# max_tilt (Eq 4.90's box bounds); "body_axis" the tilt of the body z axis
# from the vertical, cos(phi) cos(theta) >= cos(max_tilt) (a nonlinear
# constraint per knot; the box bounds stay, implied by it).
TILT_BOUNDS = ("per_axis", "body_axis")


def _finite_vector(owner, name, value, n):
    check_vector(f"{owner}.{name}", value, n, -math.inf, math.inf)


@dataclass(frozen=True, kw_only=True)
class CylinderObstacle:
    """A vertical keep-out cylinder of infinite height."""
    # [m] world x, y of the axis.
    center: tuple[float, float] = (0.0, 0.0)
    # [m] radius (the vehicle's own size belongs in here as a margin).
    radius: float = 1.0

    def __post_init__(self):
        _finite_vector("CylinderObstacle", "center", self.center, 2)
        check_range("CylinderObstacle.radius", self.radius, 0.0, 1e3,
                    lo_open=True, hi_open=True, unit="m")


@dataclass(frozen=True, kw_only=True)
class BoxObstacle:
    """An axis-aligned keep-out box."""
    # [m] world (x, y, z) of the low corner.
    lower: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # [m] world (x, y, z) of the high corner.
    upper: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self):
        _finite_vector("BoxObstacle", "lower", self.lower, 3)
        _finite_vector("BoxObstacle", "upper", self.upper, 3)
        if any(lo >= hi for lo, hi in zip(self.lower, self.upper)):
            raise ValueError(f"BoxObstacle.upper = {self.upper!r} must exceed "
                             f"lower = {self.lower!r} on every axis")


@dataclass(frozen=True, kw_only=True)
class Waypoint:
    """A position the vehicle must pass at a given knot."""
    # [-] knot index, 0 < knot < num_segments.
    knot: int = 25
    # [m] world (x, y, z).
    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    # [-] also require zero velocity (a hover stop) at the waypoint.
    at_rest: bool = False

    def __post_init__(self):
        _finite_vector("Waypoint", "position", self.position, 3)


@dataclass(frozen=True, kw_only=True)
class TrajectoryProblem:
    """Minimise the integral of (u'u + 1) dt (Eq 4.96) subject to Eq 4.90."""
    # "plant_a" (12 states, U 4) or a channel: altitude, roll, pitch, yaw
    # (2 states [q, q'], one input).
    model: str = "plant_a"
    # Initial state (thesis order; 12 for plant_a, 2 for a channel).
    start: tuple[float, ...] = ()
    # Final state (same length as start).
    goal: tuple[float, ...] = ()
    # [-] Hermite-Simpson segments (thesis: 50, i.e. 51 knots).
    num_segments: int = 50
    # [s] fixed final time, or None for a free final time.
    duration: float | None = None
    # [s] bounds on a free final time.
    duration_bounds: tuple[float, float] = (0.5, 20.0)
    # [m] altitude lower bound (the skid height of Table/Fig 3.2).
    min_altitude: float = 0.15
    # [rad] |roll|, |pitch| upper bound (and with tilt_bound "body_axis"
    # the body axis's tilt from the vertical).
    max_tilt: float = math.radians(45.0)
    # "per_axis" or "body_axis" (TILT_BOUNDS).
    tilt_bound: str = "per_axis"
    # [1/s] translational drag of the model (plant_a only; Eq 3.18, Plant
    # B's k = 0.3729 for a plan Plant B flies; 0: Plant A as Eq 4.1).
    drag: float = 0.0
    # [-] fraction of the maximum rotor speed squared available (mixer
    # limits 0 <= W_i^2 <= fraction * W_max^2).
    rotor_limit_fraction: float = 1.0
    # [m] per-segment position error allowed by mesh refinement (the
    # input integrated through the plant from a knot against the next).
    position_tolerance: float = 1e-3
    # [rad] the same for roll, pitch and yaw.
    attitude_tolerance: float = 1e-3
    # [-] mesh refinements (segment splits + warm-started re-solves).
    max_refinements: int = 8
    waypoints: tuple[Waypoint, ...] = ()
    cylinders: tuple[CylinderObstacle, ...] = ()
    boxes: tuple[BoxObstacle, ...] = ()

    def __post_init__(self):
        o = "TrajectoryProblem"
        check_choice(f"{o}.model", self.model, MODELS)
        n = self.num_states
        _finite_vector(o, "start", self.start, n)
        _finite_vector(o, "goal", self.goal, n)
        check_int(f"{o}.num_segments", self.num_segments, 2, 500)
        check_vector(f"{o}.duration_bounds", self.duration_bounds, 2, 0.0,
                     1e3, names=("lo", "hi"), lo_open=True, unit="s")
        lo, hi = self.duration_bounds
        if not lo < hi:
            raise outside(f"{o}.duration_bounds[1]", hi, lo, 1e3,
                          lo_open=True, unit="s",
                          note="the upper bound must exceed the lower")
        if self.duration is not None:
            check_range(f"{o}.duration", self.duration, 0.0, 1e3,
                        lo_open=True, unit="s", note="or null: free")
        check_range(f"{o}.max_tilt", self.max_tilt, 0.0, math.pi / 2,
                    lo_open=True, hi_open=True, unit="rad")
        check_range(f"{o}.drag", self.drag, 0.0, 10.0, unit="1/s")
        if self.drag and self.model != "plant_a":
            raise ValueError(f"{o}.drag = {self.drag!r}; only plant_a "
                             f"plans with the drag (allowed for model = "
                             f"{self.model!r}: 0)")
        check_choice(f"{o}.tilt_bound", self.tilt_bound, TILT_BOUNDS)
        check_range(f"{o}.rotor_limit_fraction", self.rotor_limit_fraction,
                    0.0, 1.0, lo_open=True)
        check_range(f"{o}.min_altitude", self.min_altitude, -10.0, 1e3,
                    unit="m")
        check_range(f"{o}.position_tolerance", self.position_tolerance,
                    1e-9, 1.0, unit="m")
        check_range(f"{o}.attitude_tolerance", self.attitude_tolerance,
                    1e-9, 1.0, unit="rad")
        check_int(f"{o}.max_refinements", self.max_refinements, 0, 20)
        if (self.waypoints or self.cylinders or self.boxes) \
                and self.model != "plant_a":
            raise ValueError("TrajectoryProblem.waypoints/cylinders/boxes "
                             "need model = 'plant_a'")
        for i, w in enumerate(self.waypoints):
            check_int(f"{o}.waypoints[{i}].knot", w.knot, 1,
                      self.num_segments - 1)

    @property
    def num_states(self) -> int:
        return 12 if self.model == "plant_a" else 2

    @property
    def num_inputs(self) -> int:
        return 4 if self.model == "plant_a" else 1

    @property
    def num_knots(self) -> int:
        return self.num_segments + 1

    def with_start(self, start, **changes) -> "TrajectoryProblem":
        """A copy from another initial state (re-planning)."""
        import dataclasses
        return dataclasses.replace(
            self, start=tuple(float(v) for v in np.asarray(start).ravel()),
            **changes)
