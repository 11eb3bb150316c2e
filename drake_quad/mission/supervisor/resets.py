"""Reset maps of the mission automaton (Figs 5.2, 5.3) and the in-mode
updates: pure maps ``(state, inputs, context, t) -> (state, reason)`` (the new
segment or landing profile, counters and events, and the reason that goes into
the transition log) and ``(state, inputs, context, t) -> state``."""

from __future__ import annotations

import math

from drake_quad.mission.supervisor.guards import impact_miss
from drake_quad.mission.supervisor.logic_state import (
    Context, LogicInputs, MissionState, event, points, replace, segment,
    start_landing)

S, In, C = MissionState, LogicInputs, Context


# ------------------------------------------------------------ in-mode updates
def refine_alignment(s: S, inp: In, c: C, t: float) -> S:
    """5.4.5: a fresh fix moves the end of the transfer (a jump beyond
    ``align_jump`` restarts it from the current set-point)."""
    if not inp.cap_valid:
        return s
    cx, cy, _ = s.cap
    if math.hypot(cx - s.p1[0], cy - s.p1[1]) > c.params.align_jump:
        return segment(s, inp, c.params, t, (cx, cy, s.p1[2]))
    return replace(s, p1=(cx, cy, s.p1[2]))


def refine_descent(s: S, inp: In, c: C, t: float) -> S:
    """Fresh fixes above ``refine_min_altitude`` refine the descent point."""
    p = c.params
    if inp.cap_valid and inp.position[2] > p.refine_min_altitude:
        dx, dy = p.descent_offset
        hold = (s.cap[0] + dx, s.cap[1] + dy, s.p1[2])
        return replace(s, p0=hold, p1=hold)
    return s


# ------------------------------------------------------------ resets
def takeoff(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        x, y, _ = inp.position
        return segment(s, inp, c.params, t, (x, y, c.plan.cruise_altitude),
                       from_current=True), reason
    return reset


def takeoff_after_retract(s: S, inp: In, c: C, t: float):
    s, _ = takeoff("")(s, inp, c, t)
    if s.aborting:
        return s, "arm retracted; aborting"
    # Back up to the camera altitude over the same point and look again.
    return replace(s, cap=None), "arm retracted; retrying the approach"


def transit_timed(s: S, c: C) -> S:
    """A transfer that flies a planned transit leg takes its planned
    duration (MissionPlan.transit_duration); others keep the quintic's."""
    T = c.plan.transit_duration(s.p0, s.p1, s.phase)
    return s if T is None else replace(s, T=T)


def return_to_base(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        bx, by = c.plan.base_xy
        z = max(c.plan.cruise_altitude, inp.position[2])
        return transit_timed(segment(s, inp, c.params, t, (bx, by, z)),
                             c), reason
    return reset


def _abort_state(s: S, t: float, reason: str) -> S:
    s = replace(s, aborting=True, abort_reason=reason)
    return event(s, t, "abort", reason=reason, phase=s.phase, index=s.index)


def abort_in_flight(reason):
    """Abort to base (``reason``: text or a function of the state)."""
    def reset(s: S, inp: In, c: C, t: float):
        why = reason(s, inp, c, t) if callable(reason) else reason
        s = _abort_state(s, t, why)
        return return_to_base(f"abort: {why}")(s, inp, c, t)
    return reset


def abort_on_ground(reason: str):
    """Abort from the ground: the arm comes back first (RETRACT)."""
    def reset(s: S, inp: In, c: C, t: float):
        return _abort_state(s, t, reason), f"abort: {reason}"
    return reset


def retry(reason: str, then):
    """Counts a retry (logged as an event), then applies the reset ``then``."""
    def reset(s: S, inp: In, c: C, t: float):
        s = replace(s, retries=s.retries + 1)
        s = event(s, t, "retry", reason=reason, retries=s.retries,
                  index=s.index)
        return then(s, inp, c, t)
    return reset


def retries_used_up(reason: str, *, on_ground: bool = False):
    """Counts the retry that exceeds ``max_retries`` and aborts."""
    def reset(s: S, inp: In, c: C, t: float):
        why = f"{reason}; {c.params.max_retries} retries used up"
        then = abort_on_ground(why) if on_ground else abort_in_flight(why)
        return retry(reason, then)(s, inp, c, t)
    return reset


def hold_and_retry(s: S, inp: In, c: C, t: float):
    """Arrival recovery: hold the transfer's end for ``arrival_retry_time``
    and check the arrival again (a counted, bounded retry)."""
    n = s.arrival_retries + 1
    s = event(s, t, "arrival_retry", mode=s.mode.name, retries=n,
              index=s.index)
    hold = s.p1
    s = replace(s, arrival_retries=n, p0=hold, t0=t, T=0.0)
    return s, (f"{s.mode.name.lower()} arrival timeout; holding the target "
               f"(retry {n} of {c.params.arrival_retries})")


def fly_to_survey(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        px, py = c.plan.deploy_points[s.index]
        s = transit_timed(segment(s, inp, c.params, t,
                                  (px, py, c.plan.cruise_altitude)), c)
        return s, (f"{reason}; survey point {s.index} at "
                   f"({px:.2f}, {py:.2f})")
    return reset


def fly_to_stored(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        px, py = c.plan.retrieve_points[s.index]
        s = replace(s, search_index=0, cap=None)
        s = transit_timed(segment(s, inp, c.params, t,
                                  (px, py, c.plan.cruise_altitude)), c)
        return s, (f"{reason}; stored point {s.index} at "
                   f"({px:.2f}, {py:.2f})")
    return reset


def to_release_height(s: S, inp: In, c: C, t: float):
    px, py, _ = s.p1
    return (segment(s, inp, c.params, t, (px, py, c.plan.release_height)),
            "at the survey point (location mode true)")


def at_release_height(s: S, inp: In, c: C, t: float):
    return s, f"at the release height h = {c.plan.release_height}"


def release(s: S, inp: In, c: C, t: float):
    miss = impact_miss(s, inp, c)
    x, y, z = inp.position
    s = event(s, t, "release", index=s.index, x=x, y=y, z=z,
              predicted_impact_error=miss)
    return s, (f"hover dwell elapsed; predicted impact {miss:.3f} m from "
               "the survey point")


def no_release_reason(s: S, inp: In, c: C, t: float) -> str:
    return (f"no release window in {c.params.release_timeout} s "
            f"(predicted impact {impact_miss(s, inp, c):.3f} m off)")


def climb(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        x, y, _ = s.p1
        return segment(s, inp, c.params, t,
                       (x, y, c.plan.cruise_altitude)), reason
    return reset


def sortie_done(s: S, inp: In, c: C, t: float):
    """One capsule per sortie: back to base after every point."""
    s = replace(s, index=s.index + 1, retries=0)
    n = len(points(s, c.plan))
    why = (f"{s.phase} phase complete" if s.index >= n
           else f"{s.phase} sortie {s.index} of {n} complete")
    return return_to_base(why)(s, inp, c, t)


def land(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        return start_landing(s, c.params, t), reason
    return reset


def landed(word: str):
    """Reset of a landing at base (``word``: touchdown / landing timeout)."""
    def reset(s: S, inp: In, c: C, t: float):
        x, y, _ = inp.position
        hold = (x, y, c.params.landing_final_height)
        s = replace(s, p0=hold, p1=hold)
        more = s.index < len(points(s, c.plan))
        if s.aborting:
            why = f"{word} at base; aborted: {s.abort_reason}"
        elif s.phase == "deploy" and more:
            why = f"{word} at base; loading capsule {s.index}"
        elif s.phase == "deploy":
            why = f"{word} at base; deployment complete"
        elif more:
            why = f"{word} at base; unloading capsule {s.index - 1}"
        else:
            why = f"{word} at base; mission complete"
        return s, why
    return reset


def next_sortie(s: S, inp: In, c: C, t: float):
    s = replace(s, landing=None)
    n = len(points(s, c.plan))
    if s.index < n:
        return takeoff(f"{s.phase} sortie {s.index + 1} of {n}")(
            s, inp, c, t)
    s = replace(s, phase="retrieve", index=0, retries=0)
    return takeoff("retrieval phase")(s, inp, c, t)


def at_stored_point(s: S, inp: In, c: C, t: float):
    return s, "at the stored point; camera on"


def start_align(reason: str):
    def reset(s: S, inp: In, c: C, t: float):
        cx, cy, _ = s.cap
        s = replace(s, approach_start=t)
        return segment(s, inp, c.params, t, (cx, cy, s.p1[2])), reason
    return reset


def search_climb(reason: str, *, over_stored_point: bool = False):
    def reset(s: S, inp: In, c: C, t: float):
        p = c.params
        x, y, z = s.p1
        if over_stored_point:
            x, y = c.plan.retrieve_points[s.index]
        z_new = min(max(inp.position[2], z) + p.search_climb,
                    p.search_max_altitude)
        return segment(s, inp, p, t, (x, y, z_new)), reason
    return reset


def search_waypoint(reason: str, *, first: bool):
    def reset(s: S, inp: In, c: C, t: float):
        p = c.params
        k = 0 if first else s.search_index + 1
        cx, cy = c.plan.retrieve_points[s.index]
        ang = 2.0 * math.pi * k / p.search_points
        w = (cx + p.search_radius * math.cos(ang),
             cy + p.search_radius * math.sin(ang), s.p1[2])
        s = segment(replace(s, search_index=k), inp, p, t, w)
        return s, f"{reason} (waypoint {k + 1}/{p.search_points})"
    return reset


def more_waypoints(s: S, c: C) -> bool:
    return s.search_index + 1 < c.params.search_points


def lock(s: S, inp: In, c: C, t: float):
    x, y, _ = inp.position
    err = math.hypot(x - s.cap[0], y - s.cap[1])
    s = event(s, t, "aligned", index=s.index, error=err, x=s.cap[0],
              y=s.cap[1])
    hold = (s.cap[0], s.cap[1], s.p1[2])
    return (replace(s, p0=hold, p1=hold, T=0.0),
            f"aligned over the capsule (error {err:.3f} m)")


def descend(s: S, inp: In, c: C, t: float):
    return (start_landing(s, c.params, t, c.params.descent_offset),
            "attitude locked; descending along Eq 4.85 (ADRC, b0 = G)")


def touched_down(s: S, inp: In, c: C, t: float):
    x, y, z = inp.position
    return (event(s, t, "touchdown", index=s.index, x=x, y=y, z=z),
            "touchdown (altitude, vertical speed and thrust evidence)")


def check_zor(s: S, inp: In, c: C, t: float) -> S:
    """Eq 5.1: x^T Lambda^-1 x <= 1 with Lambda = zeta^2 I (a circle of
    radius zeta), on a fix of the current approach; logged as an event."""
    p = c.params
    x, y, _ = inp.position
    if s.cap is None:
        d, age = math.inf, math.inf
    else:
        d, age = math.hypot(s.cap[0] - x, s.cap[1] - y), t - s.cap[2]
    in_zor = d <= p.reach_radius
    is_fresh = (age <= p.grasp_max_age and s.cap is not None
                and s.cap[2] >= s.approach_start)
    return event(s, t, "zor_check", index=s.index, distance=d,
                 detection_age=age, in_zone=in_zor, fresh=is_fresh,
                 radius=p.reach_radius)


def zor_refusal(s: S) -> str:
    e = s.events[-1][2]
    if not e["in_zone"]:
        return (f"capsule outside the zone of reach (d = {e['distance']:.3f}"
                f" m > {e['radius']} m)")
    return f"detection stale ({e['detection_age']:.1f} s)"


def grasp(s: S, inp: In, c: C, t: float):
    d = s.events[-1][2]["distance"]
    return s, (f"capsule in the zone of reach (d = {d:.3f} m <= "
               f"{c.params.reach_radius} m); closing")


def refuse_grasp_and_retry(s: S, inp: In, c: C, t: float):
    why = zor_refusal(s)
    s = event(s, t, "grasp_refused", index=s.index, reason=why)
    return retry(why, lambda s, inp, c, t: (s, why + "; retrying"))(
        s, inp, c, t)


def refuse_grasp_and_abort(s: S, inp: In, c: C, t: float):
    why = zor_refusal(s)
    s = event(s, t, "grasp_refused", index=s.index, reason=why)
    return retries_used_up(why, on_ground=True)(s, inp, c, t)


def record_grasp(s: S, inp: In, c: C, t: float) -> S:
    """The hand's proximity sensor after closing (disconnected: a grasp that
    passed the ZOR check counts as successful)."""
    ok = inp.holding is None or inp.holding
    return event(s, t, "grasp", index=s.index, success=bool(ok))


def lift_off(s: S, inp: In, c: C, t: float):
    p = c.params
    x, y, z = inp.position
    s = replace(s, p1=(x, y, z))
    s = segment(s, inp, p, t, (x, y, p.skid_height + p.liftoff_height),
                from_current=True)
    return s, "capsule grasped; lifting off"


def lifted_reset(s: S, inp: In, c: C, t: float):
    s, why = climb("lifted off with the capsule")(s, inp, c, t)
    return event(s, t, "lifted", index=s.index), why


def lost_in_lift(s: S, inp: In, c: C, t: float):
    s = event(s, t, "capsule_lost", index=s.index)
    return abort_in_flight("capsule lost during lift-off")(s, inp, c, t)
