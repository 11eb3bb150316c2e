"""Guard conditions and reset maps of the mission automaton (Figs 5.2, 5.3).

A *condition* is a pure predicate ``(state, inputs, context, t) -> bool``;
the table (:mod:`drake_quad.mission.supervisor.mode_spec`) says how long it must hold
(its dwell) and where it leads. A *branch* is a predicate ``(state, context)
-> bool`` on the discrete state only, choosing among the exits of a guard
that fired. The reset maps are in :mod:`drake_quad.mission.supervisor.resets`.
"""

from __future__ import annotations

import math

from drake_quad.mission.supervisor.logic_state import (
    Context, LogicInputs, MissionState, points, predicted_impact)

S, In, C = MissionState, LogicInputs, Context


# ------------------------------------------------------------ conditions
def elapsed(field: str):
    """Time in the mode >= the parameter ``field`` [s]."""
    def cond(s: S, inp: In, c: C, t: float) -> bool:
        return t - s.t_enter >= getattr(c.params, field)
    cond.__doc__ = f"t in mode >= {field}"
    cond.parameter = field
    return cond


def exceeded(field: str):
    """Time in the mode > the parameter ``field`` [s] (a timeout)."""
    def cond(s: S, inp: In, c: C, t: float) -> bool:
        return t - s.t_enter > getattr(c.params, field)
    cond.__doc__ = f"t in mode > {field}"
    cond.parameter = field
    return cond


def arrived(*, xy: bool = True, z: bool = True,
            xy_tolerance: str = "position_tolerance",
            speed_tolerance: str = "speed_tolerance"):
    """The transfer has ended and the filtered position is at its end within
    the named tolerances (horizontal ``xy_tolerance`` [m] and speed
    ``speed_tolerance`` [m/s]; vertical ``altitude_tolerance`` [m] and
    ``speed_tolerance``)."""
    def cond(s: S, inp: In, c: C, t: float) -> bool:
        p = c.params
        if t - s.t0 < s.T:
            return False
        x, y, zz = inp.position
        vx, vy, vz = inp.velocity
        if xy and not (
                math.hypot(x - s.p1[0], y - s.p1[1])
                < getattr(p, xy_tolerance)
                and math.hypot(vx, vy) < getattr(p, speed_tolerance)):
            return False
        if z and not (abs(zz - s.p1[2]) < p.altitude_tolerance
                      and abs(vz) < p.speed_tolerance):
            return False
        return True
    cond.__doc__ = "arrived" + (f" |xy| < {xy_tolerance}" if xy else "") + \
        (" |z| < altitude_tolerance" if z else "")
    return cond


def segment_timed_out(s: S, inp: In, c: C, t: float) -> bool:
    """The transfer has not arrived ``segment_timeout_margin`` after its
    planned end (``arrival_retry_time`` after a hold)."""
    p = c.params
    margin = (p.segment_timeout_margin if s.arrival_retries == 0
              else p.arrival_retry_time)
    return t - s.t0 > s.T + margin


def touchdown(s: S, inp: In, c: C, t: float) -> bool:
    """Filtered altitude and vertical speed low and, when the applied thrust
    is known, U1 below the touchdown evidence (the ground carries weight)."""
    p = c.params
    ok = (inp.position[2] < p.touchdown_altitude
          and abs(inp.velocity[2]) < p.touchdown_speed)
    if inp.U1 is not None:
        ok = ok and inp.U1 < p.touchdown_thrust
    return ok


def landing_timed_out(s: S, inp: In, c: C, t: float) -> bool:
    """No touchdown ``descend_timeout_margin`` after Eq 4.85's knee c/beta."""
    p = c.params
    return (t - s.landing.start_time
            > p.landing_c / p.landing_beta + p.descend_timeout_margin)


def release_window(s: S, inp: In, c: C, t: float) -> bool:
    """After the hover dwell, the predicted impact is on the survey point."""
    p = c.params
    if t - s.t_enter < p.hover_dwell:
        return False
    return impact_miss(s, inp, c) <= p.release_tolerance


def impact_miss(s: S, inp: In, c: C) -> float:
    px, py = c.plan.deploy_points[s.index]
    ix, iy = predicted_impact(inp)
    return math.hypot(ix - px, iy - py)


def no_release_window(s: S, inp: In, c: C, t: float) -> bool:
    p = c.params
    return t - s.t_enter >= p.hover_dwell + p.release_timeout


def fresh_fix(s: S, inp: In, c: C, t: float) -> bool:
    """The capsule fix of this update is fresh (see ``transition``)."""
    return inp.cap_valid


def look_done(s: S, inp: In, c: C, t: float) -> bool:
    """The transfer ended ``search_look_dwell`` ago."""
    return t - s.t0 >= s.T + c.params.search_look_dwell


def target_lost(s: S, inp: In, c: C, t: float) -> bool:
    age = t - s.cap[2] if s.cap is not None else math.inf
    return age > c.params.lost_age


def aligned(s: S, inp: In, c: C, t: float) -> bool:
    p = c.params
    if s.cap is None or t - s.t0 < s.T:
        return False
    x, y, _ = inp.position
    vx, vy, _ = inp.velocity
    return (math.hypot(x - s.cap[0], y - s.cap[1]) < p.align_tolerance
            and math.hypot(vx, vy) < p.align_speed)


def arm_extended(s: S, inp: In, c: C, t: float) -> bool:
    p = c.params
    return inp.arm is None or (
        abs(inp.arm[0] - p.arm_extend_stroke) < p.arm_tolerance
        and abs(inp.arm[1]) < p.arm_rest_speed)


def arm_retracted(s: S, inp: In, c: C, t: float) -> bool:
    return inp.arm is None or abs(inp.arm[0]) < c.params.arm_tolerance


def capsule_lost(s: S, inp: In, c: C, t: float) -> bool:
    return inp.holding is False


def lifted(s: S, inp: In, c: C, t: float) -> bool:
    p = c.params
    return inp.position[2] > p.skid_height + p.liftoff_clear


# ------------------------------------------------------------ branches
def aborting(s: S, c: C) -> bool:
    return s.aborting


def deploying(s: S, c: C) -> bool:
    return s.phase == "deploy"


def retries_left(s: S, c: C) -> bool:
    """A retry counted now keeps within ``max_retries``."""
    return s.retries < c.params.max_retries


def arrival_retries_left(s: S, c: C) -> bool:
    return s.arrival_retries < c.params.arrival_retries


def more_sorties(s: S, c: C) -> bool:
    """Not aborting and another sortie follows (this phase or retrieval)."""
    return not s.aborting and (
        s.index < len(points(s, c.plan))
        or (s.phase == "deploy" and bool(c.plan.retrieve_points)))


def zor_ok(s: S, c: C) -> bool:
    """The last ZOR check passed (see :func:`check_zor`)."""
    return bool(s.events and s.events[-1][1] == "zor_check"
                and s.events[-1][2]["in_zone"] and s.events[-1][2]["fresh"])


def holding_or_unknown(s: S, c: C) -> bool:
    return bool(s.events and s.events[-1][1] == "grasp"
                and s.events[-1][2]["success"])
