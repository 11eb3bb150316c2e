"""Optimised transit legs in the mission (thesis Section 7.3): the
``transit`` section is checked strictly, the planned legs clear every
keep-out cylinder (closed-form distance to the axis) and meet their
accuracy tolerance, the supervisor selects the TV-LQR in the transit modes
and it tracks a short leg within the re-plan bound under the mission's
wind and noise, and a gust forces a re-plan from the current state."""

import math

import numpy as np
import pytest
from pydrake.geometry import Role

from drake_quad.cli import main
from drake_quad.mission.diagram import MakeMissionDiagram
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.resolve import resolve_mission, resolved_as_dict
from drake_quad.mission.run import mission_report, simulate_mission
from drake_quad.mission.scenario import (FaultSection, GustSection,
                                         MissionScenario, load_mission,
                                         short_scenario)
from drake_quad.mission.transit.controller import plan_transit_legs
from drake_quad.mission.transit.section import TransitSection
from drake_quad.planning.obstacle_scene import OBSTACLE_RGB
from drake_quad.planning.transit_settings import ObstacleSpec

# A 6.4 m leg (base -> (5, 4) at 3 m) with a cylinder on its straight line.
POINT = [5.0, 4.0]
OBSTACLE = ObstacleSpec(center=[2.5, 2.0], radius=0.4, height=4.0)
OX, OY = OBSTACLE.center


def _scenario(*, enabled=True, faults=None, duration=14.0, deploy=True,
              retrieve=False, **transit):
    return short_scenario(
        duration=duration, deploy=deploy, retrieve=retrieve,
        survey_points=[POINT],
        # 20 initial segments: on this short hop they reach a better
        # optimum than the default 30 (transit_settings.num_segments).
        transit=TransitSection(enabled=enabled, obstacles=[OBSTACLE],
                               keep_out_margin=0.6, num_segments=20,
                               **transit),
        faults=faults or FaultSection())


@pytest.mark.parametrize("text, match", [
    ("{transit: {obstacles: [{center: [1, 1], radius: -1}]}}",
     r"mission\.transit\.obstacles\[0\]\.radius = -1\.0 is outside "
     r"\(0\.0, 100\.0\] m"),
    ("{transit: {obstacles: [{center: [1, 1], height: 0}]}}",
     r"mission\.transit\.obstacles\[0\]\.height = 0\.0 is outside"),
    # Over the survey point (15, 20) of the default mission.
    ("{transit: {obstacles: [{center: [15.5, 20], radius: 0.2}]}}",
     r"mission\.transit\.obstacles\[0\] .* covers "
     r"mission\.survey_points\[0\] \(15\.00, 20\.00\), 0\.50 m from its "
     r"axis; allowed: more than 1\.20 m"),
    ("{transit: {obstacles: [{center: [0.5, 0], radius: 0.2}]}}",
     r"covers mission\.base \(0\.00, 0\.00\)"),
    ("{transit: {obstacles: [{center: [1, 1, 1]}]}}",
     r"mission\.transit\.obstacles\[0\]\.center has 3 entries; need 2"),
    # The stored point (15 - 0.6, 20 + 0.4) is where the retrieval flies.
    ("{transit: {keep_out_margin: 0.1, obstacles: [{center: [14.4, 20.7], "
     "radius: 0.3}]}}", r"covers the stored point of "
     r"mission\.survey_points\[0\]"),
    ("{transit: {duration_bounds: [5, 2]}}",
     r"mission\.transit\.duration_bounds\[1\] = 2\.0 is outside \(5\.0, "),
    ("{transit: {max_tilt: 2.0}}", r"mission\.transit\.max_tilt = 2\.0 is "
     r"outside \(0\.0, 1\.5707963267948966\) rad"),
    ("{transit: {replan_error: 0}}", r"mission\.transit\.replan_error"),
    ("{transit: {num_segments: 2}}",
     r"mission\.transit\.num_segments = 2 is outside "
     r"\[4, 200\]"),
    ("{transit: {enabled: 1}}", r"mission\.transit\.enabled must be"),
])
def test_the_transit_section_is_checked_naming_the_field(text, match):
    with pytest.raises(ValueError, match=match):
        load_mission(overrides=text)


def test_unknown_transit_keys_are_errors():
    with pytest.raises(ValueError, match=r"mission\.transit\.obstacles\[0\]"
                                         r"\.radiuss: unknown field; known "
                                         r"fields: center, radius, height"):
        load_mission(overrides="{transit: {obstacles: [{center: [1, 1], "
                               "radiuss: 1}]}}")
    # The old x, y keys of an obstacle are unknown too.
    with pytest.raises(ValueError, match=r"obstacles\[0\]\.x: unknown"):
        load_mission(overrides="{transit: {obstacles: [{x: 1, y: 1}]}}")


def test_transit_is_off_by_default_and_resolved_into_mission_json():
    assert resolve_mission(MissionScenario()).transit.enabled is False
    r = resolve_mission(load_mission("mission_transit"))
    t = r.transit
    assert t.enabled and len(t.obstacles) == 2
    # One sortie per capsule: base -> point -> base, deploy and retrieve.
    assert [(leg.start, leg.goal, leg.with_capsule) for leg in t.legs] == [
        ((0.0, 0.0), (15.0, 20.0), True), ((15.0, 20.0), (0.0, 0.0), False),
        ((0.0, 0.0), (14.4, 20.4), False), ((14.4, 20.4), (0.0, 0.0), True)]
    d = resolved_as_dict(r)["transit"]
    assert d["obstacles"][1] == {"center": [11.0, 14.9], "radius": 1.0,
                                 "height": 6.0}
    assert d["replan_error"] == 0.5


def test_obstacles_are_in_the_mission_scene_for_camera_and_meshcat():
    # Retrieval only: a capsule in the hand would fill the camera's view.
    d = MakeMissionDiagram(_scenario(
        enabled=False, deploy=False, retrieve=True,
        faults=FaultSection(ground_capsules=[POINT])))
    sg = d.GetSubsystemByName("scene_graph")
    inspector = sg.model_inspector()
    ids = [g for g in inspector.GetAllGeometryIds()
           if inspector.GetName(g).startswith("transit_obstacles")]
    assert len(ids) == 1
    g = ids[0]
    assert inspector.GetPerceptionProperties(g) is not None
    assert inspector.GetIllustrationProperties(g) is not None
    shape = inspector.GetShape(g)
    assert (shape.radius(), shape.length()) == (0.4, 4.0)
    # Standing on the ground at its (x, y).
    np.testing.assert_allclose(
        inspector.GetPoseInFrame(g).translation(), [2.5, 2.0, 2.0])
    assert inspector.NumGeometriesWithRole(Role.kPerception) > 1
    # The eye-in-hand camera, 2 m above its top, sees it (magenta).
    ctx = d.CreateDefaultContext()
    x = np.zeros(12)
    x[6], x[8], x[10] = 6.0, OX, OY
    d.GetSubsystemByName("plant").GetMyMutableContextFromRoot(
        ctx).SetContinuousState(x)
    rgb = d.GetOutputPort("camera.color_image").Eval(ctx).data[:, :, :3]
    magenta = np.all(np.abs(rgb.astype(float) - 255.0 * np.array(
        OBSTACLE_RGB)) < 40.0, axis=2)
    assert magenta.mean() > 0.05


@pytest.mark.slow
def test_planned_legs_clear_every_obstacle_and_meet_the_tolerance():
    r = resolve_mission(_scenario())
    t = r.transit
    keep = OBSTACLE.radius + t.keep_out_margin
    # The straight line base -> point passes 0.0 m from the axis: the
    # obstacle is in the way.
    assert abs(2.5 * 4.0 - 2.0 * 5.0) / math.hypot(*POINT) < keep
    for pl in plan_transit_legs(t):
        res = pl.result
        X = res.knot_states
        d_knots = np.hypot(X[8] - OX, X[10] - OY)
        assert d_knots.min() >= keep - 1e-6
        dense = np.linspace(0.0, res.final_time, 2000)
        P = np.array([res.state_trajectory.value(s).ravel()[[8, 10]]
                      for s in dense])
        d = np.hypot(P[:, 0] - OX, P[:, 1] - OY)
        # Between the knots the cubic may cut the inflated circle by a
        # few cm (the constraint holds at the knots), never the obstacle.
        assert d.min() >= keep - 0.05
        acc = res.accuracy
        assert acc.met
        assert acc.position_error.max() <= t.position_tolerance
        assert acc.attitude_error.max() <= t.attitude_tolerance
        # The tilt bound is a constraint of the plan, per axis; the tilt of
        # the body axis then stays below acos(cos^2 max_tilt).
        assert np.abs(X[[0, 2]]).max() <= t.max_tilt + 1e-6
        tilt = np.arccos(np.cos(X[0]) * np.cos(X[2]))
        assert tilt.max() <= math.acos(math.cos(t.max_tilt) ** 2) + 1e-6
        # Rest to rest at the cruise altitude between the leg's ends.
        np.testing.assert_allclose(X[[8, 10, 6], 0],
                                   [*pl.leg.start, t.cruise_altitude],
                                   atol=1e-6)
        np.testing.assert_allclose(X[[8, 10, 6], -1],
                                   [*pl.leg.goal, t.cruise_altitude],
                                   atol=1e-6)


def _leg(run, mode=Mode.FLY_TO_SURVEY):
    rep = mission_report(run)["transit"]
    legs = [g for g in rep["legs"] if g["mode"] == mode.name]
    return rep, legs[0]


def test_a_short_leg_is_tracked_by_tv_lqr_within_the_bound():
    run = simulate_mission(_scenario(duration=10.0))
    rep, leg = _leg(run)
    ts, cm = run.logs["logger_controller_mode"]
    _, mode = run.logs["logger_mode"]
    in_leg = mode[:, 0] == Mode.FLY_TO_SURVEY
    # The supervisor selects the TV-LQR in the transit mode (MODE_SPEC).
    assert np.all(cm[in_leg, 0] == ControllerMode.TRANSIT_LQR)
    assert np.all(cm[mode[:, 0] == Mode.TAKEOFF, 0] == ControllerMode.FLIGHT)
    starts = [e for e in rep["events"] if e["kind"] == "leg_start"]
    assert starts[0]["source"] == "planned"
    assert starts[0]["leg"] == "base -> survey point 0"
    assert leg["replans"] == 0
    assert leg["max_tracking_error_m"] < run.resolved.transit.replan_error
    # Around the obstacle (the straight line goes through it), arrived.
    assert leg["min_clearance_m"] > 0.2
    assert leg["end"] < run.final_time
    # The plan's own duration times the supervisor's transfer.
    planned = rep["planned"][0]["duration_s"]
    assert leg["flight_time_s"] > planned
    assert leg["flight_time_s"] < planned + 3.0


def test_a_gust_forces_a_replan_from_the_current_state():
    # 16 m/s: the legs, planned with Plant B's drag, are tracked to a few
    # cm, and a 12 m/s gust no longer takes them 0.5 m off.
    gust = GustSection(start_mode="FLY_TO_SURVEY", delay=0.3, length=1.5,
                       peak_speed=16.0, direction=[1.0, -1.0, 0.0])
    run = simulate_mission(_scenario(faults=FaultSection(gust=gust)))
    rep, leg = _leg(run)
    replans = [e for e in rep["events"] if e["kind"] == "replan"]
    assert len(replans) >= 1 and leg["replans"] == len(replans)
    bound = run.resolved.transit.replan_error
    assert replans[0]["error"] > bound
    # Checked every check_interval from the gust's start on.
    t_gust = leg["start"] + 0.3
    assert t_gust < replans[0]["t"] < t_gust + 1.5
    # Still around the obstacle and at the survey point afterwards.
    assert leg["min_clearance_m"] > 0.0
    assert any(e["from"] == "FLY_TO_SURVEY" and e["to"] == "ALTITUDE_ADJUST"
               for e in mission_report(run)["transitions"])


def test_the_cli_takes_the_scenario_as_its_argument(capsys):
    assert main(["mission", "mission_transit",
                 "--print-config"]) == 0
    text = capsys.readouterr().out
    loaded = load_mission(overrides=text)
    assert loaded.transit.enabled and len(loaded.transit.obstacles) == 2
    assert main(["mission", "mission_transit", "--scenario",
                 "mission", "--print-config"]) == 2
    assert "give the mission scenario once" in capsys.readouterr().err
