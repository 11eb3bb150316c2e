"""What the mission logic is told before the mission: :class:`SupervisorParams`
(guards, dwell times, timeouts, profile settings) and :class:`MissionPlan`
(base, survey and stored points), plus the two reference shapes the logic
plans with (:func:`quintic`, :func:`landing_gamma` for Eq 4.85).

Why a number has the value it has, when the answer is a past failure, is told
in ``docs/decisions.md`` (the comment next to the number names the section).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drake_quad.checks.ranges import (check_int, check_range,
                                     check_vector, outside)


def landing_gamma(alpha: float, final_height: float) -> float:
    """gamma of Eq 4.85 that makes the profile end at ``final_height``:
    alpha gamma / (1 + gamma) = h_f."""
    if not 0.0 < final_height < alpha:
        raise ValueError(
            f"landing final_height = {final_height!r} must lie in (0, alpha = "
            f"{alpha!r}) m")
    return final_height / (alpha - final_height)


def quintic_lists(p0, p1, t: float, T: float) -> tuple:
    """:func:`quintic` as three lists of floats (the set-point generator's
    per-tick path: the same operations, without numpy on 3 entries)."""
    p0 = [float(v) for v in p0]
    p1 = [float(v) for v in p1]
    if T <= 0.0 or t >= T:
        return p1, [0.0] * len(p1), [0.0] * len(p1)
    s = max(t, 0.0) / T
    a = 10 * s**3 - 15 * s**4 + 6 * s**5
    ad = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    add = (60 * s - 180 * s**2 + 120 * s**3) / (T * T)
    d = [q - p for p, q in zip(p0, p1)]
    return ([p + a * e for p, e in zip(p0, d)], [ad * e for e in d],
            [add * e for e in d])


def quintic(p0, p1, t: float, T: float):
    """Minimum-jerk transfer p0 -> p1 over [0, T]: (value, rate, acceleration)."""
    return tuple(np.array(v) for v in quintic_lists(p0, p1, t, T))


# Fields that are integers, with their smallest allowed value.
_INTEGER_FIELDS = {"search_points": 1, "max_retries": 0, "arrival_retries": 0}
# Fields that must be strictly positive.
_POSITIVE_FIELDS = (
    "rate_hz", "monitor_time_constant", "cruise_speed", "climb_speed",
    "min_segment_time", "landing_beta", "max_acceleration", "reach_radius",
    "skid_height", "fresh_age", "release_tolerance", "position_tolerance",
    "altitude_tolerance", "speed_tolerance", "survey_xy_tolerance",
    "release_height_xy_tolerance", "stored_xy_tolerance",
    "arrival_retry_time")


@dataclass(frozen=True, kw_only=True)
class SupervisorParams:
    """Guards, dwell times, timeouts and profile settings (project choices
    unless a thesis number is cited)."""
    # [Hz] rate of the decision block (periodic unrestricted update).
    rate_hz: float = 50.0
    # [s] time constant of the state monitor's low-pass filter.
    monitor_time_constant: float = 0.15
    # [m/s] peak horizontal speed of a quintic transfer (1.875 d / T).
    cruise_speed: float = 2.0
    # [m/s] peak vertical speed of a climb or altitude change.
    climb_speed: float = 1.5
    # [s] shortest transfer.
    min_segment_time: float = 2.0
    # [m/s^2] peak horizontal acceleration of a transfer (5.77 d / T^2):
    # keeps the tilt the position loop asks for small (~6 deg at 1 m/s^2).
    max_acceleration: float = 1.0
    # [m] horizontal / vertical arrival tolerances; [m/s] speed tolerance.
    position_tolerance: float = 0.15
    altitude_tolerance: float = 0.15
    speed_tolerance: float = 0.2
    # [s] an arrival guard must hold this long (dwell time, 5.2).
    arrive_dwell: float = 1.0
    # [s] a transfer that has not arrived this long after its planned end
    # aborts the mission (after ``arrival_retries`` holds, see below).
    segment_timeout_margin: float = 15.0
    # [m] horizontal tolerance of the arrival guards that hand over to a
    # precision mode of their own: at the survey point (FLY_TO_SURVEY ->
    # ALTITUDE_ADJUST), at the release height (ALTITUDE_ADJUST ->
    # HOVER_RELEASE: the landing ADRC holds the hover and the release gate
    # checks the predicted impact to release_tolerance) and over the stored
    # point (FLY_TO_STORED -> HOVER_CAMERA: the camera looks meters wide).
    # Wider than position_tolerance (the base arrival's) because the flight
    # controller's position loop holds a gust offset of up to 0.34 m in
    # light Dryden (docs/decisions.md: "Arrival guards in gusts").
    survey_xy_tolerance: float = 0.5
    release_height_xy_tolerance: float = 0.5
    stored_xy_tolerance: float = 0.5
    # [-] recovery of a transfer's arrival guard that timed out: hold the
    # target for ``arrival_retry_time`` [s] more and try again, this many
    # times, before the abort to base (docs/decisions.md: "Arrival guards in
    # gusts").
    arrival_retries: int = 2
    arrival_retry_time: float = 10.0
    # [s] IDLE -> TAKEOFF delay; rest on the ground between the two phases.
    start_delay: float = 0.5
    ground_dwell: float = 2.0
    # [s] hover at the release height before opening the fingers (5.2.1).
    hover_dwell: float = 2.0
    # [s] fingers open (5.2.1).
    release_dwell: float = 1.0
    # [m] release gate (beyond 5.2.1): after the dwell the fingers open only
    # when the predicted drag-free impact point p + v sqrt(2 z/g) is within
    # this distance of the survey point (docs/decisions.md: "Release gate").
    release_tolerance: float = 0.02
    # [s] no release window this long after the dwell: abort (the capsule
    # stays on board).
    release_timeout: float = 20.0
    # [s] hover with the camera on before searching (5.2.2, 5.4.5).
    camera_timeout: float = 3.0
    # [s] a detection younger than this is fresh (alignment set-points).
    fresh_age: float = 0.5
    # [s] fresh detections must persist this long to count as "found".
    detection_dwell: float = 0.3
    # [s] older than this while aligning: the target is lost.
    lost_age: float = 2.0
    # [m] horizontal error to the capsule that counts as aligned (5.2.2).
    align_tolerance: float = 0.05
    # [m/s] horizontal speed below which the vehicle counts as steady.
    align_speed: float = 0.1
    # [s] alignment must hold this long; alignment gives up after the timeout.
    align_dwell: float = 1.0
    align_timeout: float = 25.0
    # [m] a new estimate this far from the set-point restarts the transfer.
    align_jump: float = 0.5
    # [s] attitude lock before the descent (5.2.2).
    lock_dwell: float = 1.0
    # [m] above this altitude fresh detections still refine the set-point
    # during the descent.
    refine_min_altitude: float = 0.5
    # [m] climb per search step; ceiling of the search (camera far clip 10 m).
    search_climb: float = 2.0
    search_max_altitude: float = 8.0
    # [m] radius of the search pattern around the stored point; points on it.
    search_radius: float = 1.5
    search_points: int = 4
    # [s] look time at each search position.
    search_look_dwell: float = 1.5
    # [-] bounded retries (search rounds, alignment losses, grasp attempts).
    max_retries: int = 2
    # Eq 4.85 for the descents: beta [1/s], c [-], final height [m] (gamma is
    # computed from it; below the 0.15 m skid height so the skids press on
    # the ground and the thrust drops: the touchdown evidence).
    landing_beta: float = 1.0
    landing_c: float = 5.0
    # [m] docs/decisions.md: "Landing final height 0.05 m".
    landing_final_height: float = 0.05
    # [s] a descent that has not touched down this long after the profile's
    # knee (c / beta) aborts.
    descend_timeout_margin: float = 12.0
    # Touchdown: filtered altitude [m] below, filtered vertical speed [m/s]
    # below, applied thrust U1 [N] below (ground carries weight), for a dwell.
    touchdown_altitude: float = 0.20
    touchdown_speed: float = 0.15
    touchdown_thrust: float = 14.0
    touchdown_dwell: float = 0.5
    # Flare (the end of a descent): below flare_altitude [m] (filtered) the
    # thrust ceiling falls from the applied U1 to flare_floor [N] over
    # flare_time [s] and stays there until the vehicle leaves the descent;
    # flare_time 0 disables it (docs/decisions.md: "Flare").
    flare_altitude: float = 0.25
    flare_time: float = 1.0
    flare_floor: float = 5.0
    # [m/s] the flare starts only below this filtered vertical speed (1e4:
    # on altitude alone; docs/decisions.md: "Spool-down on contact").
    flare_max_speed: float = 1e4
    # [s] settle on the ground before extending the arm.
    settle_time: float = 0.5
    # [m] arm stroke for the grasp (Section 6.4.4 extends 0.10 m), tolerance;
    # [s] arm dwell and timeout.
    arm_extend_stroke: float = 0.10
    arm_tolerance: float = 0.01
    arm_dwell: float = 0.3
    arm_timeout: float = 5.0
    # [m/s] the arm counts as still below this stroke rate.
    arm_rest_speed: float = 0.05
    # [m] zone of reach radius zeta (Eq 5.1, 0.12 m).
    reach_radius: float = 0.12
    # [s] the ZOR check accepts a capsule estimate this old at most, and only
    # one taken during the current approach (the camera, below the hand, is
    # blind once landed: the last fix comes from the final descent).
    grasp_max_age: float = 15.0
    # [s] fingers closing.
    grasp_dwell: float = 0.5
    # [m] lift-off target above the skid height; altitude above the skid height
    # at which the capsule counts as lifted; [s] lift-off timeout.
    liftoff_height: float = 1.0
    liftoff_clear: float = 0.5
    liftoff_timeout: float = 10.0
    # [s] the lift-off clearance must hold this long.
    liftoff_dwell: float = 0.2
    # [m] skid height (Fig 4.2, 0.15 m): body altitude when landed.
    skid_height: float = 0.15
    # [m] fault injection: (dx, dy) added to the descent set-point over the
    # capsule (0, 0 = no fault).
    descent_offset: tuple = (0.0, 0.0)

    def __post_init__(self):
        owner = "SupervisorParams"
        check_vector(f"{owner}.descent_offset", self.descent_offset, 2,
                     -100.0, 100.0, names=("dx", "dy"), unit="m")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "descent_offset":
                continue
            if f.name in _INTEGER_FIELDS:
                lo = _INTEGER_FIELDS[f.name]
                if isinstance(v, float) and v.is_integer():
                    # YAML overrides arrive as floats (mission.supervisor).
                    v = int(v)
                    object.__setattr__(self, f.name, v)
                check_int(f"{owner}.{f.name}", v, lo, 32)
                continue
            check_range(f"{owner}.{f.name}", v, 0.0, 1e4)
        for name in _POSITIVE_FIELDS:
            check_range(f"{owner}.{name}", getattr(self, name), 0.0, 1e4,
                        lo_open=True)
        if self.landing_final_height >= self.skid_height + 0.1:
            raise outside(f"{owner}.landing_final_height",
                          self.landing_final_height, 0.0,
                          round(self.skid_height + 0.1, 6), hi_open=True,
                          unit="m", note="below skid_height + 0.1")


@dataclass(frozen=True, kw_only=True)
class MissionPlan:
    """What the state monitor stores before the mission: the base, the survey
    points in visiting order (deployment) and the stored points the vehicle
    believes the capsules are at (retrieval; the true positions differ by the
    position error epsilon of 5.2.2 and by the capsule's fall)."""
    # [m] base (take-off and landing) position (x, y).
    base_xy: tuple = (0.0, 0.0)
    # [m] survey points (x, y) to deploy at, in visiting order.
    deploy_points: tuple = ((5.0, 5.0),)
    # [m] stored points (x*, y*) to retrieve from, in visiting order.
    retrieve_points: tuple = ((5.0, 5.0),)
    # [m] cruise (and camera search) altitude (Section 6.2: z = 5 m).
    cruise_altitude: float = 5.0
    # [m] release height h of 5.2.1.
    release_height: float = 3.0
    # [rad] yaw held through the mission.
    yaw: float = 0.0
    # Optimised transit legs (mission ``transit`` enabled): ((start x, y),
    # (goal x, y), duration [s], phase) each; empty: the quintic set-point
    # legs.
    transit_legs: tuple = ()
    # [m] a transfer flies a planned leg when it starts this close to the
    # leg's start and ends at its goal.
    transit_match_radius: float = 1.5

    def transit_duration(self, start, goal, phase) -> float | None:
        """[s] The duration of the planned leg of ``phase`` that ends at
        ``goal`` and starts nearest ``start`` (x, y), within
        ``transit_match_radius``; None when no planned leg matches."""
        best, T_best = self.transit_match_radius, None
        for s0, g0, T, ph in self.transit_legs:
            d = math.dist(s0, start[:2])
            if ph == phase and math.dist(g0, goal[:2]) < 1e-6 and d <= best:
                best, T_best = d, T
        return T_best

    def __post_init__(self):
        for name in ("deploy_points", "retrieve_points"):
            for i, p in enumerate(getattr(self, name)):
                check_vector(f"MissionPlan.{name}[{i}]", p, 2, -math.inf,
                             math.inf, names=("x", "y"), unit="m")
        check_vector("MissionPlan.base_xy", self.base_xy, 2, -math.inf,
                     math.inf, names=("x", "y"), unit="m")
        check_range("MissionPlan.cruise_altitude", self.cruise_altitude,
                    0.5, 9.0, unit="m")
        check_range("MissionPlan.release_height", self.release_height,
                    0.3, 9.0, unit="m")
        check_range("MissionPlan.yaw", self.yaw, -math.pi, math.pi,
                    unit="rad")


__all__ = ["MissionPlan", "SupervisorParams", "landing_gamma", "quintic"]
