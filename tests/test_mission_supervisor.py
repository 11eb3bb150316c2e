"""Every supervisor transition with fixed inputs (FixValue + a short
simulation of the Supervisor diagram alone), its guard's dwell, and its log.
The parameters are the ones the default mission flies."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.control.landing_profile import LandingProfileParams, landing_profile
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.supervisor.logic_state import MissionState
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.params import (
    MissionPlan, SupervisorParams, landing_gamma, quintic)
from drake_quad.mission.supervisor.system import Supervisor

PLAN = MissionPlan(base_xy=(0.0, 0.0), deploy_points=((4.0, 3.0),),
                   retrieve_points=((3.5, 3.5),), cruise_altitude=5.0,
                   release_height=3.0)
P = resolve_mission(MissionScenario()).supervisor


def state(x=0.0, y=0.0, z=0.15, vz=0.0):
    s = np.zeros(12)
    s[6], s[7], s[8], s[10] = z, vz, x, y
    return s


def run(s0: MissionState, *, x, T, U1=None, cap=None, arm=None, holding=None,
        plan=PLAN, params=P):
    sup = Supervisor(plan=plan, params=params)
    ctx = sup.CreateDefaultContext()
    sup.GetInputPort("state").FixValue(ctx, x)
    if U1 is not None:
        sup.GetInputPort("U").FixValue(ctx, [U1, 0, 0, 0])
    if cap is not None:
        p, valid, age = cap
        sup.GetInputPort("capsule_position_W").FixValue(ctx, p)
        sup.GetInputPort("capsule_valid").FixValue(ctx, [valid])
        sup.GetInputPort("capsule_age").FixValue(ctx, [age])
    if arm is not None:
        sup.GetInputPort("arm_state").FixValue(ctx, arm)
    if holding is not None:
        sup.GetInputPort("holding").FixValue(ctx, [holding])
    sup.set_supervisor_state(ctx, s0)
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(T)
    return sup, sim.get_context()


def S(mode, **kw):
    kw.setdefault("p0", (0.0, 0.0, 0.15))
    kw.setdefault("p1", kw["p0"])
    return MissionState(mode=mode, **kw)


def last(sup, ctx):
    return sup.transition_log(ctx)[-1]


def test_idle_to_takeoff_after_start_delay():
    sup, ctx = run(S(Mode.IDLE), x=state(), T=P.start_delay - 0.05)
    assert sup.get_mode(ctx) == Mode.IDLE
    sup, ctx = run(S(Mode.IDLE), x=state(), T=P.start_delay + 0.05)
    assert sup.get_mode(ctx) == Mode.TAKEOFF
    e = last(sup, ctx)
    assert e["from"] == "IDLE" and e["reason"] == "start"
    assert sup.GetOutputPort("controller_mode").Eval(ctx)[0] == \
        ControllerMode.FLIGHT


@pytest.mark.parametrize("mode,xyz,phase,expected", [
    (Mode.TAKEOFF, (0, 0, 5), "deploy", Mode.FLY_TO_SURVEY),
    (Mode.TAKEOFF, (0, 0, 5), "retrieve", Mode.FLY_TO_STORED),
    (Mode.FLY_TO_SURVEY, (4, 3, 5), "deploy", Mode.ALTITUDE_ADJUST),
    (Mode.ALTITUDE_ADJUST, (4, 3, 3), "deploy", Mode.HOVER_RELEASE),
    (Mode.CLIMB, (4, 3, 5), "deploy", Mode.RETURN_TO_BASE),
    (Mode.RETURN_TO_BASE, (0, 0, 5), "deploy", Mode.LAND),
    (Mode.FLY_TO_STORED, (3.5, 3.5, 5), "retrieve", Mode.HOVER_CAMERA),
])
def test_arrival_guards_need_the_dwell(mode, xyz, phase, expected):
    s0 = S(mode, p0=xyz, p1=xyz, phase=phase)
    x = state(*xyz)
    sup, ctx = run(s0, x=x, T=P.arrive_dwell - 0.1)
    assert sup.get_mode(ctx) == mode, "switched before the dwell"
    sup, ctx = run(s0, x=x, T=P.arrive_dwell + 0.1)
    assert sup.get_mode(ctx) == expected
    e = last(sup, ctx)
    assert e["from"] == mode.name and e["to"] == expected.name and e["reason"]
    assert 0.0 < e["t"] <= P.arrive_dwell + 0.1


def test_no_arrival_when_off_target():
    s0 = S(Mode.FLY_TO_SURVEY, p0=(4, 3, 5), p1=(4, 3, 5))
    sup, ctx = run(s0, x=state(4.0 + 2 * P.survey_xy_tolerance, 3, 5), T=3.0)
    assert sup.get_mode(ctx) == Mode.FLY_TO_SURVEY


def test_release_sequence_and_outputs():
    s0 = S(Mode.HOVER_RELEASE, p0=(4, 3, 3))
    sup, ctx = run(s0, x=state(4, 3, 3), T=P.hover_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.RELEASE
    assert sup.GetOutputPort("release").Eval(ctx)[0] == 1.0
    assert sup.GetOutputPort("gripper_command").Eval(ctx)[0] == 0.0
    assert sup.events(ctx)[-1]["kind"] == "release"
    s1 = S(Mode.RELEASE, p0=(4, 3, 3))
    sup, ctx = run(s1, x=state(4, 3, 3), T=P.release_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.CLIMB
    assert sup.GetOutputPort("release").Eval(ctx)[0] == 0.0
    # The climb's reference ends at the cruise altitude.
    assert sup.supervisor_state(ctx).p1[2] == PLAN.cruise_altitude


def _moving(x, y, z, vx, vy):
    s = state(x, y, z)
    s[9], s[11] = vx, vy
    return s


def test_release_gate_waits_for_a_predicted_impact_on_the_point():
    # Drag-free fall from z = 3 m takes sqrt(2 z / g) = 0.782 s: drifting at
    # 0.2 m/s over the point the capsule would land 0.156 m off -> no release.
    t_fall = math.sqrt(2 * 3.0 / 9.81)
    s0 = S(Mode.HOVER_RELEASE, p0=(4, 3, 3))
    sup, ctx = run(s0, x=_moving(4, 3, 3, 0.2, 0.0), T=P.hover_dwell + 1.0)
    assert sup.get_mode(ctx) == Mode.HOVER_RELEASE
    # 0.1 m short of the point but moving towards it: lands on it.
    x0 = 4.0 - 0.1
    sup, ctx = run(s0, x=_moving(x0, 3, 3, 0.1 / t_fall, 0.0),
                   T=P.hover_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.RELEASE
    ev = sup.events(ctx)[-1]
    assert ev["kind"] == "release" and ev["predicted_impact_error"] < 1e-3


def test_release_gate_times_out_into_an_abort_with_the_capsule():
    params = dataclasses.replace(P, release_timeout=1.0)
    s0 = S(Mode.HOVER_RELEASE, p0=(4, 3, 3))
    sup, ctx = run(s0, x=state(4.2, 3, 3), T=P.hover_dwell + 1.2,
                   params=params)
    assert sup.get_mode(ctx) == Mode.RETURN_TO_BASE
    assert "no release window" in last(sup, ctx)["reason"]
    assert not any(e["kind"] == "release" for e in sup.events(ctx))


SPREAD = dataclasses.replace(PLAN, deploy_points=((4, 3), (8, 3)),
                             retrieve_points=((3.5, 3.5), (7.5, 3.5)))


def test_spread_flies_one_sortie_per_capsule():
    # After the release at point 0 the vehicle climbs and goes home (the hand
    # holds one capsule), not on to point 1.
    s0 = S(Mode.CLIMB, p0=(4, 3, 5))
    sup, ctx = run(s0, x=state(4, 3, 5), T=P.arrive_dwell + 0.1, plan=SPREAD)
    assert sup.get_mode(ctx) == Mode.RETURN_TO_BASE
    s = sup.supervisor_state(ctx)
    assert s.index == 1 and s.p1[:2] == (0.0, 0.0)
    assert "sortie 1 of 2" in last(sup, ctx)["reason"]


@pytest.mark.parametrize("phase,index,after_land,reload,unload,next_xy", [
    # deploy sortie 1 done: load capsule 1, then fly to survey point 1.
    ("deploy", 1, Mode.ON_GROUND, 1.0, 0.0, (8, 3)),
    # deploy phase done: no reload; the retrieval starts at stored point 0.
    ("deploy", 2, Mode.ON_GROUND, 0.0, 0.0, (3.5, 3.5)),
    # retrieve sortie 1 done: unload capsule 0, then fly to stored point 1.
    ("retrieve", 1, Mode.ON_GROUND, 0.0, 1.0, (7.5, 3.5)),
    # last retrieval: done (unload stays high).
    ("retrieve", 2, Mode.DONE, 0.0, 1.0, None),
])
def test_spread_base_turnaround(phase, index, after_land, reload, unload,
                                next_xy):
    L = _landing_state()
    s0 = S(Mode.LAND, landing=L, phase=phase, index=index)
    sup, ctx = run(s0, x=state(0, 0, 0.15), U1=1.0,
                   T=P.touchdown_dwell + 0.1, plan=SPREAD)
    assert sup.get_mode(ctx) == after_land
    assert sup.GetOutputPort("reload").Eval(ctx)[0] == reload
    assert sup.GetOutputPort("unload").Eval(ctx)[0] == unload
    assert sup.GetOutputPort("gripper_command").Eval(ctx)[0] == 1.0
    if next_xy is None:
        return
    s1 = dataclasses.replace(sup.supervisor_state(ctx), t_enter=0.0,
                             timers=())
    # Rest for the ground dwell, take off, reach the cruise altitude.
    sup, ctx = run(s1, x=state(0, 0, 0.15), T=P.ground_dwell + 0.05,
                   plan=SPREAD)
    assert sup.get_mode(ctx) == Mode.TAKEOFF
    assert sup.GetOutputPort("reload").Eval(ctx)[0] == 0.0
    s2 = dataclasses.replace(sup.supervisor_state(ctx), t0=0.0, T=0.0,
                             t_enter=0.0, timers=())
    sup, ctx = run(s2, x=state(0, 0, 5.0), T=P.arrive_dwell + 0.1,
                   plan=SPREAD)
    assert sup.get_mode(ctx) in (Mode.FLY_TO_SURVEY, Mode.FLY_TO_STORED)
    assert sup.supervisor_state(ctx).p1[:2] == pytest.approx(next_xy)


def _landing_state(alpha=5.0):
    L = LandingProfileParams(alpha=alpha, beta=P.landing_beta, c=P.landing_c,
                             gamma=landing_gamma(alpha, P.landing_final_height))
    return L


def test_land_reference_is_eq_4_85_and_uses_landing_adrc():
    sup = Supervisor(plan=PLAN, params=P)
    ctx = sup.CreateDefaultContext()
    L = _landing_state()
    sup.set_supervisor_state(ctx, S(Mode.LAND, landing=L))
    assert sup.GetOutputPort("controller_mode").Eval(ctx)[0] == \
        ControllerMode.LANDING_ADRC
    for t in (0.0, 3.0, 5.0, 40.0):
        ctx.SetTime(t)
        ref = sup.GetOutputPort("reference").Eval(ctx)
        z, zd, zdd = landing_profile(t, L)
        assert ref[9:12] == pytest.approx([z, zd, zdd], abs=1e-12)
    # Eq 4.85 tends to alpha gamma / (1 + gamma) = the final height.
    assert ref[9] == pytest.approx(P.landing_final_height, abs=1e-9)


def test_touchdown_needs_thrust_evidence():
    L = _landing_state()
    s0 = S(Mode.LAND, landing=L)
    x = state(0, 0, 0.15)
    hover = 2.0 * 9.81
    sup, ctx = run(s0, x=x, U1=hover, T=2.0)
    assert sup.get_mode(ctx) == Mode.LAND, "hover thrust is no touchdown"
    sup, ctx = run(s0, x=x, U1=0.3 * hover, T=P.touchdown_dwell - 0.1)
    assert sup.get_mode(ctx) == Mode.LAND
    sup, ctx = run(s0, x=x, U1=0.3 * hover, T=P.touchdown_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.ON_GROUND
    assert sup.GetOutputPort("controller_mode").Eval(ctx)[0] == \
        ControllerMode.MOTORS_OFF
    # Fast vertical speed is no touchdown either.
    sup, ctx = run(s0, x=state(0, 0, 0.15, vz=-0.5), U1=0.0, T=2.0)
    assert sup.get_mode(ctx) == Mode.LAND


def test_land_after_retrieval_is_done_and_aborting_is_aborted():
    L = _landing_state()
    for aborting, expected in ((False, Mode.DONE), (True, Mode.ABORTED)):
        s0 = S(Mode.LAND, landing=L, phase="retrieve", aborting=aborting,
               abort_reason="x", index=1)
        sup, ctx = run(s0, x=state(0, 0, 0.15), U1=1.0, T=1.0)
        assert sup.get_mode(ctx) == expected


def test_on_ground_starts_retrieval():
    # index 1 = the (single) deployment is done.
    sup, ctx = run(S(Mode.ON_GROUND, index=1), x=state(),
                   T=P.ground_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.TAKEOFF
    assert sup.supervisor_state(ctx).phase == "retrieve"


CAP = (3.9, 3.1, 0.0)


def test_hover_camera_found_and_not_found():
    s0 = S(Mode.HOVER_CAMERA, phase="retrieve", p0=(3.5, 3.5, 5))
    x = state(3.5, 3.5, 5)
    sup, ctx = run(s0, x=x, cap=(CAP, 1.0, 0.05), T=P.detection_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.ALIGN
    assert sup.GetOutputPort("camera_enabled").Eval(ctx)[0] == 1.0
    assert sup.supervisor_state(ctx).p1[:2] == pytest.approx(CAP[:2])
    sup, ctx = run(s0, x=x, cap=(CAP, 0.0, math.inf),
                   T=P.camera_timeout + 0.1)
    assert sup.get_mode(ctx) == Mode.SEARCH_CLIMB
    assert sup.supervisor_state(ctx).p1[2] == pytest.approx(5 + P.search_climb)
    # A stale detection does not count.
    sup, ctx = run(s0, x=x, cap=(CAP, 1.0, 5.0), T=P.camera_timeout - 0.2)
    assert sup.get_mode(ctx) == Mode.HOVER_CAMERA


def test_search_pattern_then_abort_when_retries_used_up():
    params = dataclasses.replace(P, max_retries=0, search_points=2)
    s0 = S(Mode.SEARCH_CLIMB, phase="retrieve", p0=(3.5, 3.5, 7))
    x = state(3.5, 3.5, 7)
    sup, ctx = run(s0, x=x, cap=(CAP, 0.0, math.inf),
                   T=P.search_look_dwell + 0.1, params=params)
    assert sup.get_mode(ctx) == Mode.SEARCH_PATTERN
    wp = sup.supervisor_state(ctx).p1
    assert math.hypot(wp[0] - 3.5, wp[1] - 3.5) == pytest.approx(
        params.search_radius)
    # Waypoints never reached in this fixed-input run: each one times out
    # after its segment + look dwell; after the last: abort to base.
    sup, ctx = run(s0, x=x, cap=(CAP, 0.0, math.inf), T=30.0, params=params)
    assert sup.get_mode(ctx) == Mode.RETURN_TO_BASE
    st = sup.supervisor_state(ctx)
    assert st.aborting and "not found" in st.abort_reason


def test_align_lock_descend():
    s0 = S(Mode.ALIGN, phase="retrieve", p0=(*CAP[:2], 5), cap=(*CAP[:2], 0.0),
           approach_start=0.0)
    x = state(CAP[0], CAP[1], 5)
    sup, ctx = run(s0, x=x, cap=(CAP, 1.0, 0.05), T=P.align_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.ATTITUDE_LOCK
    assert sup.events(ctx)[-1]["kind"] == "aligned"
    s1 = S(Mode.ATTITUDE_LOCK, phase="retrieve", p0=(*CAP[:2], 5))
    sup, ctx = run(s1, x=x, T=P.lock_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.DESCEND
    st = sup.supervisor_state(ctx)
    assert st.landing is not None and st.landing.alpha == pytest.approx(5.0)
    assert sup.GetOutputPort("controller_mode").Eval(ctx)[0] == \
        ControllerMode.LANDING_ADRC


def test_align_target_lost_goes_searching():
    s0 = S(Mode.ALIGN, phase="retrieve", p0=(*CAP[:2], 5), cap=(*CAP[:2], 0.0))
    sup, ctx = run(s0, x=state(3.5, 3.5, 5), cap=(CAP, 0.0, math.inf),
                   T=P.lost_age + 0.1)
    assert sup.get_mode(ctx) == Mode.SEARCH_CLIMB
    assert "lost" in last(sup, ctx)["reason"]


def test_descend_touchdown_settle_extend():
    L = _landing_state()
    s0 = S(Mode.DESCEND, phase="retrieve", landing=L, p0=(*CAP[:2], 0.1))
    x = state(CAP[0], CAP[1], 0.15)
    sup, ctx = run(s0, x=x, U1=2.0, T=P.touchdown_dwell + 0.1)
    assert sup.get_mode(ctx) == Mode.TOUCHDOWN
    sup, ctx = run(S(Mode.TOUCHDOWN), x=x, T=P.settle_time + 0.05)
    assert sup.get_mode(ctx) == Mode.EXTEND_ARM
    assert sup.GetOutputPort("arm_command").Eval(ctx)[0] == P.arm_extend_stroke
    assert sup.GetOutputPort("gripper_command").Eval(ctx)[0] == 0.0


@pytest.mark.parametrize("offset,age,retries,expected,word", [
    (0.05, 3.0, 0, Mode.GRASP, "zone of reach"),
    (0.13, 3.0, 0, Mode.RETRACT, "outside"),     # Eq 5.1: |x| > 0.12 m
    (0.05, 20.0, 0, Mode.RETRACT, "stale"),
    (0.13, 3.0, P.max_retries, Mode.RETRACT, "abort"),
])
def test_zone_of_reach_check(offset, age, retries, expected, word):
    t_fix = -age
    s0 = S(Mode.EXTEND_ARM, phase="retrieve", retries=retries,
           cap=(CAP[0] + offset, CAP[1], t_fix), approach_start=-30.0)
    x = state(CAP[0], CAP[1], 0.15)
    sup, ctx = run(s0, x=x, arm=[P.arm_extend_stroke, 0.0],
                   T=P.arm_dwell + 0.05)
    assert sup.get_mode(ctx) == expected
    assert word in last(sup, ctx)["reason"]
    zor = [e for e in sup.events(ctx) if e["kind"] == "zor_check"][-1]
    assert zor["distance"] == pytest.approx(offset)
    if word == "abort":
        assert sup.supervisor_state(ctx).aborting


def test_grasp_holding_or_not():
    s0 = S(Mode.GRASP, phase="retrieve", p0=(*CAP[:2], 0.1))
    x = state(CAP[0], CAP[1], 0.15)
    sup, ctx = run(s0, x=x, holding=1.0, T=P.grasp_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.LIFT_OFF
    assert sup.GetOutputPort("gripper_command").Eval(ctx)[0] == 1.0
    sup, ctx = run(s0, x=x, holding=0.0, T=P.grasp_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.RETRACT


def test_retract_then_takeoff():
    s0 = S(Mode.RETRACT, phase="retrieve", p0=(*CAP[:2], 0.1))
    sup, ctx = run(s0, x=state(CAP[0], CAP[1], 0.15), arm=[0.0, 0.0],
                   T=P.arm_dwell + 0.05)
    assert sup.get_mode(ctx) == Mode.TAKEOFF


def test_lift_off_climb_or_abort():
    s0 = S(Mode.LIFT_OFF, phase="retrieve", p0=(*CAP[:2], 1.15))
    sup, ctx = run(s0, x=state(CAP[0], CAP[1], 1.0), holding=1.0, T=0.4)
    assert sup.get_mode(ctx) == Mode.CLIMB
    sup, ctx = run(s0, x=state(CAP[0], CAP[1], 0.3), holding=0.0, T=0.1)
    assert sup.get_mode(ctx) == Mode.RETURN_TO_BASE
    assert "lost" in sup.supervisor_state(ctx).abort_reason
    # Stuck on the ground (coupling not broken): timeout -> abort.
    sup, ctx = run(s0, x=state(CAP[0], CAP[1], 0.15), holding=1.0,
                   T=P.liftoff_timeout + 0.1)
    assert sup.supervisor_state(ctx).aborting


def test_quintic_is_a_smooth_transfer():
    p, v, a = quintic([0.0], [3.0], 0.0, 2.0)
    assert p[0] == 0 and v[0] == 0 and a[0] == 0
    p, v, a = quintic([0.0], [3.0], 1.0, 2.0)
    assert p[0] == pytest.approx(1.5) and v[0] == pytest.approx(1.875 * 3 / 2)
    assert a[0] == pytest.approx(0.0, abs=1e-12)
    p, v, a = quintic([0.0], [3.0], 2.0, 2.0)
    assert p[0] == 3.0 and v[0] == 0.0


def test_bad_params_raise_naming_the_field():
    with pytest.raises(ValueError, match="reach_radius"):
        SupervisorParams(reach_radius=-0.1)
    with pytest.raises(ValueError, match="max_retries"):
        SupervisorParams(max_retries=1.5)
    with pytest.raises(ValueError, match="deploy_points"):
        MissionPlan(deploy_points=((1.0,),))
    with pytest.raises(ValueError, match="release_height_xy_tolerance"):
        SupervisorParams(release_height_xy_tolerance=0.0)
    with pytest.raises(ValueError, match="arrival_retries"):
        SupervisorParams(arrival_retries=-1)


def test_flare_ramps_the_thrust_ceiling_down_then_releases_it():
    L = _landing_state()
    # Above the flare altitude: no ceiling.
    sup, ctx = run(S(Mode.DESCEND, landing=L, phase="retrieve"),
                   x=state(0, 0, 0.6), U1=15.0, T=0.5)
    assert sup.GetOutputPort("thrust_limit").Eval(ctx)[0] == math.inf
    # Below it (and slower than flare_max_speed): from the applied U1
    # (15 N) down to flare_floor over flare_time, linear in between.
    z = P.flare_altitude - 0.03
    vz = -0.5 * min(P.flare_max_speed, 1.0)
    sup = Supervisor(plan=PLAN, params=P)
    ctx = sup.CreateDefaultContext()
    sup.GetInputPort("state").FixValue(ctx, state(0, 0, z, vz=vz))
    sup.GetInputPort("U").FixValue(ctx, [15.0, 0, 0, 0])
    sup.set_supervisor_state(ctx, S(Mode.DESCEND, landing=L,
                                    phase="retrieve"))
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.001)
    t0 = sup.supervisor_state(sim.get_context()).flare[0]
    for frac in (0.25, 0.5, 1.0, 2.0):
        sim.AdvanceTo(t0 + frac * P.flare_time)
        lim = sup.GetOutputPort("thrust_limit").Eval(sim.get_context())[0]
        expected = 15.0 + min(frac, 1.0) * (P.flare_floor - 15.0)
        assert lim == pytest.approx(expected, abs=1e-9), frac
    assert sup.events(sim.get_context())[0]["kind"] == "flare"
    # The lift-off releases the ceiling.
    s = dataclasses.replace(sup.supervisor_state(sim.get_context()),
                            mode=Mode.LIFT_OFF)
    assert sup.thrust_limit(s, t0 + 5.0) == math.inf


def test_selector_caps_only_the_landing_adrc_thrust():
    from drake_quad.mission.supervisor.controller_selector import ControllerSelector
    sel = ControllerSelector()
    ctx = sel.CreateDefaultContext()
    sel.GetInputPort("U_flight").FixValue(ctx, [20.0, 1, 2, 3])
    sel.GetInputPort("U_landing").FixValue(ctx, [18.0, 4, 5, 6])
    sel.GetInputPort("thrust_limit").FixValue(ctx, [7.0])
    out = sel.GetOutputPort("U_command")
    for mode, expected in ((ControllerMode.FLIGHT, [20, 1, 2, 3]),
                           (ControllerMode.MOTORS_OFF, [0, 0, 0, 0])):
        sel.GetInputPort("controller_mode").FixValue(ctx, [float(mode)])
        assert list(out.Eval(ctx)) == expected, mode
    # Capped: U1 = 7 and the moments scaled (same direction) until every
    # rotor's thrust is >= 0, so the attitude-priority mixer makes exactly
    # that U instead of raising the collective back above the cap.
    from drake_quad.plants.mixer import rotor_speeds_from_U
    from drake_quad.plants.parameters import QuadrotorParams
    sel.GetInputPort("controller_mode").FixValue(
        ctx, [float(ControllerMode.LANDING_ADRC)])
    U = out.Eval(ctx)
    assert U[0] == 7.0
    assert np.allclose(U[1:] / np.linalg.norm(U[1:]),
                       np.array([4, 5, 6]) / np.linalg.norm([4, 5, 6]))
    _, achieved, saturated = rotor_speeds_from_U(U, QuadrotorParams())
    assert np.allclose(achieved, U, atol=1e-9)
    # Small moments pass unscaled; below the cap the moments still have to
    # fit the (smaller) collective.
    sel.GetInputPort("U_landing").FixValue(ctx, [18.0, 0.5, -0.4, 0.0])
    assert list(out.Eval(ctx)) == [7.0, 0.5, -0.4, 0.0]
    sel.GetInputPort("U_landing").FixValue(ctx, [4.0, 4.0, -2.0, 0.0])
    assert np.allclose(out.Eval(ctx), [4.0, 2.0, -1.0, 0.0])
    sel.GetInputPort("thrust_limit").FixValue(ctx, [math.inf])
    assert list(out.Eval(ctx)) == [4.0, 4.0, -2.0, 0.0]
