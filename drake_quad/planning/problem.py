"""The trajectory optimisation problem as data (thesis Section 4.4, Eq 4.89-4.90).

Every field has a unit and is validated on construction; a bad value raises a
ValueError naming the field and its allowed range before any work starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    if len(value) != n or not all(math.isfinite(float(v)) for v in value):
        raise ValueError(
            f"{owner}.{name} = {value!r}; allowed: {n} finite numbers")


@dataclass(frozen=True, kw_only=True)
class CylinderObstacle:
    """A vertical keep-out cylinder of infinite height."""
    # [m] world x, y of the axis.
    center: tuple[float, float] = (0.0, 0.0)
    # [m] radius (the vehicle's own size belongs in here as a margin).
    radius: float = 1.0

    def __post_init__(self):
        _finite_vector("CylinderObstacle", "center", self.center, 2)
        if not 0.0 < self.radius < 1e3:
            raise ValueError(f"CylinderObstacle.radius = {self.radius!r}; "
                             f"allowed range: (0, 1000) m")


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
        if self.model not in MODELS:
            raise ValueError(f"TrajectoryProblem.model = {self.model!r}; "
                             f"allowed values: {list(MODELS)}")
        n = self.num_states
        _finite_vector("TrajectoryProblem", "start", self.start, n)
        _finite_vector("TrajectoryProblem", "goal", self.goal, n)
        if not (isinstance(self.num_segments, int)
                and 2 <= self.num_segments <= 500):
            raise ValueError(f"TrajectoryProblem.num_segments = "
                             f"{self.num_segments!r}; allowed range: 2..500")
        lo, hi = self.duration_bounds
        if not 0.0 < lo < hi <= 1e3:
            raise ValueError(f"TrajectoryProblem.duration_bounds = "
                             f"{self.duration_bounds!r}; allowed: "
                             f"0 < lo < hi <= 1000 s")
        if self.duration is not None and not 0.0 < self.duration <= 1e3:
            raise ValueError(f"TrajectoryProblem.duration = {self.duration!r}"
                             f"; allowed range: (0, 1000] s or null")
        if not 0.0 < self.max_tilt < math.pi / 2:
            raise ValueError(f"TrajectoryProblem.max_tilt = {self.max_tilt!r}"
                             f"; allowed range: (0, pi/2) rad")
        if not (isinstance(self.drag, (int, float)) and
                0.0 <= self.drag <= 10.0) or (self.drag and
                                              self.model != "plant_a"):
            raise ValueError(f"TrajectoryProblem.drag = {self.drag!r}; "
                             f"allowed range: [0, 10] 1/s, plant_a only")
        if self.tilt_bound not in TILT_BOUNDS:
            raise ValueError(f"TrajectoryProblem.tilt_bound = "
                             f"{self.tilt_bound!r}; allowed values: "
                             f"{list(TILT_BOUNDS)}")
        if not 0.0 < self.rotor_limit_fraction <= 1.0:
            raise ValueError(f"TrajectoryProblem.rotor_limit_fraction = "
                             f"{self.rotor_limit_fraction!r}; allowed range: "
                             f"(0, 1]")
        if not -10.0 <= self.min_altitude <= 1e3:
            raise ValueError(f"TrajectoryProblem.min_altitude = "
                             f"{self.min_altitude!r}; allowed range: "
                             f"[-10, 1000] m")
        for name in ("position_tolerance", "attitude_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 1e-9 <= v <= 1.0):
                raise ValueError(f"TrajectoryProblem.{name} = {v!r}; "
                                 f"allowed range: [1e-9, 1] "
                                 f"{'m' if name[0] == 'p' else 'rad'}")
        if not (isinstance(self.max_refinements, int)
                and 0 <= self.max_refinements <= 20):
            raise ValueError(f"TrajectoryProblem.max_refinements = "
                             f"{self.max_refinements!r}; allowed range: "
                             f"0..20")
        if (self.waypoints or self.cylinders or self.boxes) \
                and self.model != "plant_a":
            raise ValueError("TrajectoryProblem.waypoints/cylinders/boxes "
                             "need model = 'plant_a'")
        for w in self.waypoints:
            if not 0 < w.knot < self.num_segments:
                raise ValueError(f"Waypoint.knot = {w.knot!r}; allowed "
                                 f"range: 1..{self.num_segments - 1}")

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
