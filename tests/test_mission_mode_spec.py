"""The mission automaton's table (MODE_SPEC) walked as a graph, its thesis
properties, and every guard as a pure function of (state, inputs, params,
t), with the parameters the default mission flies."""

import dataclasses
import math

import pytest

from drake_quad.mission.supervisor import guards as g
from drake_quad.mission.supervisor import resets as r
from drake_quad.mission.supervisor.automaton import automaton_dot, draw_automaton
from drake_quad.mission.supervisor.logic import transition
from drake_quad.mission.supervisor.logic_state import (
    Context, LogicInputs, MissionState, predicted_impact)
from drake_quad.mission.supervisor.mode_spec import (
    CAMERA_MODES, FLARE_MODES, MODE_SPEC, ON_GROUND_MODES, TERMINAL_MODES,
    Exit, Guard, ModeSpec, check_table)
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.params import MissionPlan

P = resolve_mission(MissionScenario()).supervisor
PLAN = MissionPlan(base_xy=(0.0, 0.0), deploy_points=((4.0, 3.0),),
                   retrieve_points=((3.5, 3.5),), cruise_altitude=5.0,
                   release_height=3.0)
C = Context(params=P, plan=PLAN)
H = 1.0 / P.rate_hz


def targets(mode):
    return {ex.target for gd in MODE_SPEC[mode].guards for ex in gd.exits}


def reachable(start):
    seen, todo = {start}, [start]
    while todo:
        for m in targets(todo.pop()) - seen:
            seen.add(m)
            todo.append(m)
    return seen


def x12(x=0.0, y=0.0, z=0.15, vx=0.0, vy=0.0, vz=0.0):
    s = [0.0] * 12
    s[6], s[7], s[8], s[9], s[10], s[11] = z, vz, x, vx, y, vy
    return tuple(s)


def inputs(**kw):
    kw.setdefault("xf", x12())
    return LogicInputs(**kw)


# ------------------------------------------------------------ the table
def test_every_mode_has_a_spec_and_the_table_is_consistent():
    assert set(MODE_SPEC) == set(Mode)
    check_table(MODE_SPEC, P)


def test_every_target_is_reachable_from_takeoff_and_every_mode_from_idle():
    from_takeoff = reachable(Mode.TAKEOFF)
    for mode in Mode:
        assert targets(mode) <= from_takeoff, mode.name
    assert reachable(Mode.IDLE) == set(Mode)


def test_terminal_modes_have_no_exits_and_every_mode_can_end():
    assert TERMINAL_MODES == {Mode.DONE, Mode.ABORTED}
    for m in TERMINAL_MODES:
        assert MODE_SPEC[m].guards == ()
    for m in set(Mode) - TERMINAL_MODES:
        assert reachable(m) & TERMINAL_MODES, f"{m.name} can never end"


def test_on_ground_means_motors_off_and_no_flare_ceiling():
    for m in ON_GROUND_MODES:
        assert MODE_SPEC[m].controller == ControllerMode.MOTORS_OFF, m.name
    # The drift the table removed: the flare ceiling listed motors-off modes.
    assert FLARE_MODES == {Mode.LAND, Mode.DESCEND}
    assert not FLARE_MODES & ON_GROUND_MODES


def test_thesis_mode_properties():
    # 5.2.2: camera on from the hover over the stored point through the
    # alignment, search and descent.
    assert CAMERA_MODES == {Mode.HOVER_CAMERA, Mode.ALIGN, Mode.ATTITUDE_LOCK,
                            Mode.DESCEND, Mode.SEARCH_CLIMB,
                            Mode.SEARCH_PATTERN}
    # Eq 4.85 descents under the landing ADRC (Section 4.3.3).
    for m in (Mode.LAND, Mode.DESCEND):
        assert MODE_SPEC[m].controller == ControllerMode.LANDING_ADRC
    # 5.2.1: the capsule leaves only in RELEASE; the fingers open there and
    # around the grasp only.
    assert {m for m in Mode if MODE_SPEC[m].release} == {Mode.RELEASE}
    assert {m for m in Mode if MODE_SPEC[m].gripper_open} == {
        Mode.RELEASE, Mode.EXTEND_ARM, Mode.RETRACT}


def test_aborts_go_home_from_the_air_and_retract_first_on_the_ground():
    n = 0
    for m, spec in MODE_SPEC.items():
        for gd in spec.guards:
            for ex in gd.exits:
                if not ex.aborts:
                    continue
                want = Mode.RETRACT if spec.on_ground else Mode.RETURN_TO_BASE
                assert ex.target == want, (m.name, gd.name)
                n += 1
    # Every transfer, the release, the descent, the lift-off, the search,
    # the alignment, the arm and the grasp can abort.
    assert n >= 14


def test_check_table_names_the_broken_entry():
    broken = dict(MODE_SPEC)
    broken[Mode.CLIMB] = dataclasses.replace(
        MODE_SPEC[Mode.CLIMB], controller=ControllerMode.FLIGHT,
        on_ground=True)
    with pytest.raises(ValueError, match=r"MODE_SPEC\[CLIMB\]: on_ground"):
        check_table(broken, P)
    broken = dict(MODE_SPEC)
    broken[Mode.RELEASE] = ModeSpec(ControllerMode.LANDING_ADRC, guards=(
        Guard("x", g.elapsed("release_dwell"), dwell="no_such_field",
              exits=(Exit(Mode.CLIMB, r.climb("")),)),))
    with pytest.raises(ValueError, match=r"RELEASE\].guards\['x'\].dwell"):
        check_table(broken, P)
    broken[Mode.RELEASE] = ModeSpec(ControllerMode.LANDING_ADRC, guards=(
        Guard("x", g.elapsed("release_dwell"), exits=(
            Exit(Mode.CLIMB, r.climb(""), when=g.aborting),)),))
    with pytest.raises(ValueError, match="last exit must be unconditional"):
        check_table(broken, P)
    del broken[Mode.RELEASE]
    with pytest.raises(ValueError, match=r"MODE_SPEC\[RELEASE\]: missing"):
        check_table(broken, P)


def test_no_mode_hangs_when_nothing_goes_right():
    # The vehicle frozen 2 m off every target, never a capsule in view, the
    # arm stuck half way, the hand empty: every non-terminal mode is still
    # left within its timeouts (none waits forever).
    stuck = inputs(xf=x12(9.0, 9.0, 2.0), U1=20.0, arm=(0.05, 0.0),
                   holding=False)
    for mode in set(Mode) - TERMINAL_MODES:
        s = MissionState(mode=mode, p0=(0, 0, 5), p1=(0, 0, 5),
                         phase="retrieve", cap=(9.0, 9.0, -100.0),
                         landing=_landing(5.0))
        t, tr = 0.0, None
        while tr is None and t < 200.0:
            t += H
            s, tr = transition(s, stuck, P, t, plan=PLAN)
        assert tr is not None, f"{mode.name} never left"


def _landing(alpha):
    from drake_quad.control.landing_profile import LandingProfileParams
    from drake_quad.mission.supervisor.params import landing_gamma
    return LandingProfileParams(
        alpha=alpha, beta=P.landing_beta, c=P.landing_c,
        gamma=landing_gamma(alpha, P.landing_final_height))


# ------------------------------------------------------------ the drawing
def test_draw_automaton_writes_an_svg_with_every_mode(tmp_path):
    path = draw_automaton(tmp_path / "automaton.svg")
    svg = path.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    for m in Mode:
        assert m.name in svg, m.name
    n_exits = sum(len(gd.exits) for s in MODE_SPEC.values()
                  for gd in s.guards)
    assert automaton_dot().count(" -> ") == n_exits
    assert svg.count('class="edge"') == n_exits


# ------------------------------------------------------------ guards, pure
def test_arrival_guard_tolerances():
    s = MissionState(mode=Mode.FLY_TO_SURVEY, p0=(4, 3, 5), p1=(4, 3, 5))
    cond = g.arrived()
    d = P.position_tolerance
    assert cond(s, inputs(xf=x12(4 + 0.9 * d, 3, 5)), C, 0.0)
    assert not cond(s, inputs(xf=x12(4 + 1.1 * d, 3, 5)), C, 0.0)
    assert not cond(s, inputs(xf=x12(4, 3, 5, vx=1.1 * P.speed_tolerance)),
                    C, 0.0)
    assert not cond(s, inputs(xf=x12(4, 3, 5 + 1.1 * P.altitude_tolerance)),
                    C, 0.0)
    # Not before the transfer's planned end.
    assert not cond(dataclasses.replace(s, T=3.0), inputs(xf=x12(4, 3, 5)),
                    C, 2.9)
    # z only: the horizontal offset does not matter.
    assert g.arrived(xy=False)(s, inputs(xf=x12(9, 9, 5)), C, 0.0)
    # The release-height arrival has its own, wider horizontal tolerance.
    wide = g.arrived(xy_tolerance="release_height_xy_tolerance")
    off = 0.9 * P.release_height_xy_tolerance
    assert P.release_height_xy_tolerance > P.position_tolerance
    assert wide(s, inputs(xf=x12(4 + off, 3, 5)), C, 0.0)
    assert not cond(s, inputs(xf=x12(4 + off, 3, 5)), C, 0.0)


def test_each_guard_has_its_own_dwell_timer():
    s = MissionState(mode=Mode.FLY_TO_SURVEY, p0=(4, 3, 5), p1=(4, 3, 5))
    on, off = inputs(xf=x12(4, 3, 5)), inputs(xf=x12(6, 3, 5))
    s, tr = transition(s, on, P, 0.1, plan=PLAN)
    assert tr is None and dict(s.timers) == {"arrived": 0.1}
    s, tr = transition(s, off, P, 0.2, plan=PLAN)   # broken: timer reset
    assert tr is None and s.timers == ()
    t = 0.3
    s, tr = transition(s, on, P, t, plan=PLAN)
    while tr is None:
        t += H
        s, tr = transition(s, on, P, t, plan=PLAN)
    assert t - 0.3 == pytest.approx(P.arrive_dwell, abs=1e-9)
    assert tr.guard == "arrived" and tr.target == Mode.ALTITUDE_ADJUST
    assert s.timers == () and s.mode == Mode.ALTITUDE_ADJUST


def test_touchdown_guard_needs_thrust_evidence():
    s = MissionState(mode=Mode.LAND)
    low = dict(xf=x12(z=P.touchdown_altitude - 0.01))
    assert g.touchdown(s, inputs(**low), C, 0.0)
    assert g.touchdown(s, inputs(U1=0.9 * P.touchdown_thrust, **low), C, 0)
    assert not g.touchdown(s, inputs(U1=1.1 * P.touchdown_thrust, **low),
                           C, 0.0)
    assert not g.touchdown(s, inputs(xf=x12(z=P.touchdown_altitude + 0.01)),
                           C, 0.0)
    assert not g.touchdown(s, inputs(xf=x12(
        z=0.15, vz=-1.1 * P.touchdown_speed)), C, 0.0)


def test_release_window_is_the_predicted_drag_free_impact():
    s = MissionState(mode=Mode.HOVER_RELEASE, index=0)
    z = 3.0
    t_fall = math.sqrt(2 * z / 9.81)
    # 0.1 m short, drifting onto the point: the impact is on it.
    on = inputs(xf=x12(4.0 - 0.1, 3.0, z, vx=0.1 / t_fall))
    assert predicted_impact(on) == pytest.approx((4.0, 3.0))
    assert g.release_window(s, on, C, P.hover_dwell)
    assert not g.release_window(s, on, C, 0.9 * P.hover_dwell)
    miss = inputs(xf=x12(4.0, 3.0, z, vx=2 * P.release_tolerance / t_fall))
    assert not g.release_window(s, miss, C, P.hover_dwell)


def test_zor_check_is_eq_5_1_on_a_fix_of_this_approach():
    for d, t_fix, ok in ((0.9 * P.reach_radius, 5.0, True),
                         (1.1 * P.reach_radius, 5.0, False),
                         (0.5 * P.reach_radius, -1.0, False)):  # old fix
        s = MissionState(mode=Mode.EXTEND_ARM, approach_start=0.0,
                         cap=(1.0 + d, 2.0, t_fix))
        s = r.check_zor(s, inputs(xf=x12(1.0, 2.0)), C, 6.0)
        assert g.zor_ok(s, C) is ok, (d, t_fix)
        assert s.events[-1][2]["distance"] == pytest.approx(d)


def test_arrival_timeout_holds_and_retries_before_the_abort():
    # Stuck 1 m off the release point: after the segment's margin the
    # guard holds and retries arrival_retries times, then aborts to base.
    s = MissionState(mode=Mode.ALTITUDE_ADJUST, p0=(4, 3, 3), p1=(4, 3, 3))
    off = inputs(xf=x12(5.0, 3.0, 3.0))
    t, log = 0.0, []
    while s.mode == Mode.ALTITUDE_ADJUST:
        t += H
        s, tr = transition(s, off, P, t, plan=PLAN)
        if tr is not None:
            log.append((t, tr))
    holds = [tr for _, tr in log if tr.target == Mode.ALTITUDE_ADJUST]
    assert len(holds) == P.arrival_retries
    assert all("holding the target" in tr.reason for tr in holds)
    t_abort, last = log[-1]
    assert last.target == Mode.RETURN_TO_BASE and s.aborting
    assert "altitude-adjust timeout" in last.reason
    expected = (P.segment_timeout_margin
                + P.arrival_retries * P.arrival_retry_time)
    assert t_abort == pytest.approx(expected, abs=P.arrival_retries * H + H)
    kinds = [e[1] for e in s.events]
    assert kinds.count("arrival_retry") == P.arrival_retries
    assert kinds[-1] == "abort"


def test_a_late_arrival_during_a_hold_continues_the_mission():
    s = MissionState(mode=Mode.ALTITUDE_ADJUST, p0=(4, 3, 3), p1=(4, 3, 3))
    off, on = inputs(xf=x12(5.0, 3.0, 3.0)), inputs(xf=x12(4.0, 3.0, 3.0))
    t = 0.0
    while s.arrival_retries == 0:
        t += H
        s, _ = transition(s, off, P, t, plan=PLAN)
    tr = None
    while tr is None:
        t += H
        s, tr = transition(s, on, P, t, plan=PLAN)
    assert tr.target == Mode.HOVER_RELEASE and not s.aborting
    assert s.arrival_retries == 0       # counted per transfer


def test_transition_is_pure():
    s0 = MissionState(mode=Mode.IDLE)
    inp = inputs()
    a = transition(s0, inp, P, P.start_delay, plan=PLAN)
    b = transition(s0, inp, P, P.start_delay, plan=PLAN)
    assert a == b and s0 == MissionState(mode=Mode.IDLE)
    assert a[1].target == Mode.TAKEOFF and a[1].reason == "start"


def test_reproduce_draws_figs_5_2_and_5_3(tmp_path):
    from drake_quad.reproduce.figures import automaton_figures
    rows = automaton_figures(tmp_path)
    assert [r["figure"] for r in rows] == ["Fig 5.2", "Fig 5.3"]
    svg = (tmp_path / rows[0]["file"]).read_text()
    assert all(m.name in svg for m in Mode)
